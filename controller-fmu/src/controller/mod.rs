//! Controller logic, no FMI: the dual-mode on-off position controller of the thesis
//! (chapter 4 design, chapter 5 experiments).
//!
//! # What it does
//!
//! * A move starts at the first sample and whenever `target.x` differs from the latched
//!   target by more than `targetChange.threshold`. If the piston is already inside the position
//!   band (`|x_d - x| <= arrival.xTolerance`) the move goes straight to mode 2;
//!   otherwise it starts in mode 1.
//! * **Mode 1** (section 4.2, 4.3.1): c = sign(x_d - x), fixed for the move, until the
//!   first mode-1 sample at which the trajectory lies on or inside the switching curve
//!   `|x_d - x| <= K_sw v^2` while moving toward the target (eqs 4.3-4.4; K_sw = 0.16
//!   s^2/m in Table 5.1), or the piston has reached or passed the target. At that sample the
//!   mode becomes 2 and the command of that sample is already mode 2's: the thesis makes
//!   the change of mode at the switching point (section 4.2), and it is mode 2's switching
//!   function that decides the valve state from there on. No forced reversal is added.
//! * **Mode 2** (section 4.3.2, 4.4, 5.4-5.6): c = sign(e) with, for scheme 1, 2, 3,
//!   e = x_d - x, e = x_d - (x + tau_c v), e = x_d - (x + tau_c v + K_p (p1 - p2)).
//!   sign(0) = 0 (see [`law::relay`]).
//! * **Mode 3** (only with `holdOnArrival`): once in position, c = 0 until the setpoint
//!   changes. In position is still monitored (and may drop) while holding.
//! * c = +1: chamber 1 to supply, chamber 2 to exhaust; c = -1 the reverse; c = 0 both to
//!   supply, the closed mode of section 3.2 (before the first sample and while holding).
//! * `inPosition`: `|x_d - x| <= xTolerance` at every sample for `holdTime` (section 4.2 j:
//!   0.1 s for a lock) and the position's drift over that window within `vTolerance`
//!   ([`monitor`]: half-window means, so a limit cycle of a few tenths of a millimetre is
//!   in position although its velocity reading is not small); false at once when the band
//!   is left or the setpoint changes (the timer restarts at the sample of the change).
//! * **Scheme 4** ([`scheme4`], beyond the thesis): predicted valve plans instead of modes
//!   1 and 2; it samples at `mode2.rate` throughout, uses all four valve states (both to
//!   exhaust: `command` 2) and ends each move with the valves still.
//! * Position source: the `piston.x` input, or (as the rig, section 3.4.3 and 5.2) the
//!   `piston.x` input latched once at the first sample and then the trapezoidal integral
//!   of `piston.v`. Trapezoid because it is exact for the constant-acceleration motion
//!   that section 4.3.1 assumes; a rectangle rule lags by about v dt / 2, i.e. 1.25 mm
//!   at 0.5 m/s and 200 Hz, more than the whole 1 mm position band.
//! * `error` output: in mode 2 the switching function e (the value whose sign is the
//!   command); in modes 1 and 3 the position error x_d - x; 0 while idle.
//!
//! # Timing (what the binding must document)
//!
//! The controller has its own clock, anchored at the start time: mode 1 samples at
//! `mode1.rate` (200 Hz), modes 2, 3 and idle at `mode2.rate` (1 kHz), section 5.2. Instants
//! are `anchor + k * period`; at a mode change (and at a new move) the grid is re-anchored
//! on the sample where the change happens. `step(t, h, u)` processes every instant with
//! `t <= t_k < t + h` (an instant within 1e-4 of a period of `t + h` counts as `t + h` and
//! is left to the next call), all with the inputs `u` held. So:
//!
//! * a sample at the communication point `t` sees the inputs of time `t`, and its command
//!   becomes visible at `t + h` (after the call). With `h` equal to or a divisor of the
//!   sample period (e.g. 1 ms or 0.25 ms at 1 kHz), every sample lies on a communication
//!   point and the added delay is exactly one communication step `h` (plus the hold of
//!   the command until the next sample, as on the rig);
//! * with `h` longer than the period, the instants inside the call see the inputs of `t`
//!   (held) and only the last command is visible at `t + h`; `StepReport::samples > 1`
//!   says so. The delay is then up to `h` on the inputs plus `h` on the output.
//!
//! The results therefore do not depend on the communication step as long as it divides
//! the sample periods (0.25 ms, 0.5 ms, 1 ms), see the `controller_timing` tests.

mod clock;
pub mod law;
pub mod monitor;
mod params;
pub mod scheme4;
mod state;

pub use clock::REL_TOL;
pub use params::{ControllerParams, ParamError, PositionSource, Scheme, MAX_RATE, MIN_RATE};
pub use scheme4::Scheme4Params;
pub use state::{
    Controller, ControllerInputs, ControllerOutputs, InputError, Mode, StepReport, MAX_SAMPLES_PER_STEP, STEP_SIZE,
    TIME,
};
