//! The delay line of a solenoid valve (section 3.5.1, Table 4.2, section 4.3.1): a
//! command is the wish "chamber to exhaust (true) / to supply (false)", and takes effect
//! after a dead time. The effective time of a change is max(command time + delay, last
//! scheduled change), so a valve never applies its changes out of order. Pending changes
//! live in a fixed ring buffer (no allocation ever). When it is full, the newest command
//! replaces the most recent pending entry; since commands are booleans that entry toggled
//! the valve the other way, so replacing it amounts to cancelling it: the net commanded
//! state is the newest command, and every change already on its way keeps its time. (The
//! other choice, forgetting the oldest change, would apply it before its time.)

use serde::{Deserialize, Serialize};

/// Pending changes each valve can hold.
pub const DELAY_CAPACITY: usize = 32;

/// One scheduled change of a valve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PendingChange {
    /// Absolute time at which the change takes effect, s.
    pub time: f64,
    /// New position: true = chamber to exhaust.
    pub to_exhaust: bool,
}

/// See [`DelayLine::mark`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DelayMark {
    effective: bool,
    head: usize,
    len: usize,
}

/// Delay line of one valve: effective position plus a ring buffer of pending changes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DelayLine {
    effective: bool,
    pending: [PendingChange; DELAY_CAPACITY],
    head: usize,
    len: usize,
}

impl DelayLine {
    /// A valve at rest in the given position.
    #[inline]
    pub fn new(to_exhaust: bool) -> Self {
        DelayLine { effective: to_exhaust, pending: [PendingChange::default(); DELAY_CAPACITY], head: 0, len: 0 }
    }

    /// Position now in effect (true = exhaust).
    #[inline]
    pub fn effective(&self) -> bool {
        self.effective
    }

    /// Number of pending changes.
    #[inline]
    pub fn pending_len(&self) -> usize {
        self.len
    }

    /// Pending change number `i` (0 = next to take effect).
    #[inline]
    pub fn pending(&self, i: usize) -> Option<PendingChange> {
        (i < self.len).then(|| self.pending[(self.head + i) % DELAY_CAPACITY])
    }

    #[inline]
    fn last(&self) -> Option<PendingChange> {
        self.len.checked_sub(1).and_then(|i| self.pending(i))
    }

    /// Latest commanded position: the last pending change, or the effective position.
    #[inline]
    pub fn commanded(&self) -> bool {
        self.last().map_or(self.effective, |c| c.to_exhaust)
    }

    /// Time of the next pending change, if any.
    #[inline]
    pub fn next_time(&self) -> Option<f64> {
        self.pending(0).map(|c| c.time)
    }

    /// Schedule a change to `to_exhaust` requested at `now` with `delay`. A request equal
    /// to the latest commanded position is ignored.
    #[inline]
    pub fn command(&mut self, now: f64, to_exhaust: bool, delay: f64) {
        if to_exhaust == self.commanded() {
            return;
        }
        if self.len == DELAY_CAPACITY {
            // Full: the newest command replaces the most recent entry, which (booleans
            // alternate) cancels it; the commanded position becomes `to_exhaust` again.
            self.len -= 1;
            return;
        }
        let earliest = self.last().map_or(f64::NEG_INFINITY, |c| c.time);
        let time = (now + delay).max(earliest);
        let idx = (self.head + self.len) % DELAY_CAPACITY;
        self.pending[idx] = PendingChange { time, to_exhaust };
        self.len += 1;
    }

    /// Checks a delay line restored from an FMU state against what [`DelayLine::command`]
    /// and [`DelayLine::apply_due`] can leave at time `now` with delays of at most
    /// `max_delay`: ring indices inside the buffer, finite change times in order and no
    /// later than `now + max_delay`, each change to the other position than the one
    /// before it.
    pub fn check_restored(&self, now: f64, max_delay: f64) -> Result<(), String> {
        if self.head >= DELAY_CAPACITY || self.len > DELAY_CAPACITY {
            return Err(format!(
                "its delay line (head {}, length {}) lies outside its {DELAY_CAPACITY} slots",
                self.head, self.len
            ));
        }
        let (mut position, mut previous) = (self.effective, f64::NEG_INFINITY);
        for change in (0..self.len).filter_map(|i| self.pending(i)) {
            if !(change.time >= previous && change.time <= now + max_delay) {
                return Err(format!(
                    "a pending change at t = {} s is not a finite time in order after {previous} s and at most {max_delay} s after the time {now} s",
                    change.time
                ));
            }
            if change.to_exhaust == position {
                return Err(format!("a pending change at t = {} s changes nothing", change.time));
            }
            (position, previous) = (change.to_exhaust, change.time);
        }
        Ok(())
    }

    /// The position in effect at `t` given the changes pending now (true = exhaust).
    #[inline]
    pub fn at(&self, t: f64) -> bool {
        let mut position = self.effective;
        for change in (0..self.len).filter_map(|i| self.pending(i)) {
            if change.time > t {
                break;
            }
            position = change.to_exhaust;
        }
        position
    }

    /// Time of the last pending change, if any.
    #[inline]
    pub fn last_time(&self) -> Option<f64> {
        self.last().map(|c| c.time)
    }

    /// The part of the state [`DelayLine::apply_due`] changes (it only consumes pending
    /// changes, never overwrites them), to undo it with [`DelayLine::rewind`].
    #[inline]
    pub fn mark(&self) -> DelayMark {
        DelayMark { effective: self.effective, head: self.head, len: self.len }
    }

    /// Undo the `apply_due` calls made since `mark` was taken (no `command` in between).
    #[inline]
    pub fn rewind(&mut self, mark: DelayMark) {
        (self.effective, self.head, self.len) = (mark.effective, mark.head, mark.len);
    }

    /// Apply every pending change due at or before `now`.
    #[inline]
    pub fn apply_due(&mut self, now: f64) {
        while let Some(c) = self.pending(0) {
            if c.time > now {
                break;
            }
            self.effective = c.to_exhaust;
            self.head = (self.head + 1) % DELAY_CAPACITY;
            self.len -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_buffer_full_keeps_latest_command() {
        let mut l = DelayLine::new(false);
        for i in 0..(3 * DELAY_CAPACITY) {
            l.command(i as f64 * 1e-5, i % 2 == 0, 0.01);
            assert_eq!(l.commanded(), i % 2 == 0);
            assert!(l.pending_len() <= DELAY_CAPACITY);
        }
        l.apply_due(1.0);
        assert_eq!(l.effective(), l.commanded());
    }

    #[test]
    fn a_restored_line_that_commands_cannot_make_is_refused() {
        let mut l = DelayLine::new(false);
        l.command(0.0, true, 0.01);
        l.command(0.005, false, 0.01);
        l.check_restored(0.005, 0.01).expect("a line commands made");
        type Edit = fn(&mut DelayLine);
        let edits: [(Edit, &str); 6] = [
            (|l| l.head = DELAY_CAPACITY, "head 32, length 2) lies outside its 32 slots"),
            (|l| l.len = DELAY_CAPACITY + 1, "length 33) lies outside"),
            (|l| l.pending[0].time = f64::NAN, "change at t = NaN s is not a finite time"),
            (|l| l.pending[1].time = 0.0, "at t = 0 s is not a finite time in order after 0.01 s"),
            (|l| l.pending[1].time = 1.0, "at most 0.01 s after the time 0.005 s"),
            (|l| l.effective = true, "a pending change at t = 0.01 s changes nothing"),
        ];
        for (edit, needle) in edits {
            let mut c = l;
            edit(&mut c);
            let e = c.check_restored(0.005, 0.01).unwrap_err();
            assert!(e.contains(needle), "{needle:?} not in {e}");
        }
    }

    #[test]
    fn future_positions_and_rewind() {
        let mut l = DelayLine::new(false);
        l.command(0.0, true, 0.01);
        l.command(0.005, false, 0.01);
        assert_eq!((l.at(0.0099), l.at(0.01), l.at(0.015)), (false, true, false));
        assert_eq!(l.last_time(), Some(0.015));
        let mark = l.mark();
        l.apply_due(0.012);
        assert!(l.effective() && l.pending_len() == 1);
        l.rewind(mark);
        assert!(!l.effective() && l.pending_len() == 2);
    }
}
