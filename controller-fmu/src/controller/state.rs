//! The sampled controller: clock, modes, latched target, integrator, in-position timer.

use core::fmt;

use serde::{Deserialize, Serialize};

use super::clock::SampleClock;
use super::law;
use super::monitor::{Bands, InPositionMonitor};
use super::scheme4::{self, Scheme4};
use model_description::range::FmtValue;

use super::params::{ControllerParams, ParamError, PositionSource, Scheme};
use model_description::{variables, VariableGroup};

/// [`InputError::name`] of the communication point argument.
pub const TIME: &str = "time";
/// [`InputError::name`] of the step size argument.
pub const STEP_SIZE: &str = "stepSize";

/// Most sample instants one `step` call may span. 1e7 is 10^4 s at 1 kHz, far beyond any
/// communication step the plant accepts (<= 1 s); the limit keeps a call's run time
/// bounded whatever the caller passes.
pub const MAX_SAMPLES_PER_STEP: f64 = 1.0e7;

/// Controller mode, reported as the integer output `mode`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Before the first sample: both valves at supply.
    Idle = 0,
    /// Mode 1: time-optimal bang-bang toward the target (section 4.2, 4.3.1).
    TimeOptimal = 1,
    /// Mode 2: relay on the switching function of the chosen scheme (section 4.3.2).
    Feedback = 2,
    /// Mode 3 (only with `hold_on_arrival`): in position, both valves at supply until the
    /// setpoint changes (the lock of section 4.2 j). Scheme 4: within its tolerance,
    /// both chambers vented.
    Holding = 3,
    /// Scheme 4: brake and counter-thrust of the landing.
    Landing = 4,
    /// Scheme 4: a correction pulse pair.
    Correcting = 5,
}

variables! {
    /// Inputs, held (zero-order) over a `step` call. SI: m, m/s, Pa (absolute or gauge:
    /// only p1 - p2 is used). The defaults are the start values of the FMU: the EXP12 move
    /// from 30 mm to 130 mm with the chambers at supply pressure. The ranges are far
    /// beyond any actuator and keep the switching functions finite: with the largest gains
    /// |e| stays below 1e5 m, so a finite input never gives a non-finite output.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct ControllerInputs as inputs {
        pub target_x: f64 = 0.13 => "target.x" .quantity(Position).range(-1e3, 1e3),
            "Desired position x_d (m from the bump stop of chamber 1), in [-1000, 1000] m; a change larger than targetChange.threshold starts a new move (section 4.2)";
        pub x: f64 = 0.03 => "piston.x" .quantity(Position).range(-1e3, 1e3),
            "Measured piston position x (section 3.4.3), in [-1000, 1000] m";
        pub v: f64 = 0.0 => "piston.v" .quantity(Velocity).range(-1e3, 1e3),
            "Measured piston velocity v = dx/dt (section 3.4.3), in [-1000, 1000] m/s (three times the speed of sound in air)";
        pub p1: f64 = 6.5e5 => "chamber1.p" .quantity(Pressure).range(-1e9, 1e9),
            "Pressure p1 in chamber 1 (absolute or gauge), in [-1e9, 1e9] Pa, used by scheme 3 as dp = p1 - p2";
        pub p2: f64 = 6.5e5 => "chamber2.p" .quantity(Pressure).range(-1e9, 1e9),
            "Pressure p2 in chamber 2 (absolute or gauge), in [-1e9, 1e9] Pa, used by scheme 3 as dp = p1 - p2";
    }
}

variables! {
    /// What the last processed sample decided. Outputs change only at samples, inside a
    /// `step` call, so none follows an input within a communication point; before the
    /// first sample they are [`ControllerOutputs::IDLE`] whatever the parameters and inputs.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct ControllerOutputs as outputs {
        pub valve1_to_exhaust: bool => "valve1.toExhaust" .constant_at_start(),
            "Valve 1 command: true connects chamber 1 to exhaust, false to supply (section 3.2)";
        pub valve2_to_exhaust: bool => "valve2.toExhaust" .constant_at_start(),
            "Valve 2 command: true connects chamber 2 to exhaust, false to supply (section 3.2)";
        /// 2 (both to exhaust) only with scheme 4.
        pub command: i32 => "command" .constant_at_start(),
            "Relay command c: +1 chamber 1 to supply and 2 to exhaust, -1 the reverse, 0 both to supply (closed mode), 2 both to exhaust (scheme 4 only)";
        /// See [`Mode`].
        pub mode: i32 => "mode" .constant_at_start(),
            "Controller mode: 0 idle, 1 time-optimal (mode 1; scheme 4: transport), 2 feedback (mode 2; scheme 4: settling), 3 holding, 4 landing and 5 correcting (scheme 4)";
        /// Idle: 0.
        pub error: f64 => "error" .discrete().constant_at_start().quantity(Position),
            "Switching function e of the active law: x_d - x in mode 1; e of scheme 1, 2 or 3 in mode 2 (section 4.4); scheme 4: x_d - x of its position estimate";
        /// See [`super::monitor`].
        pub in_position: bool => "inPosition" .constant_at_start(),
            "True once |x_d - x| has stayed within arrival.xTolerance for arrival.holdTime and the mean velocity over that time is within arrival.vTolerance (section 4.2): a move-done signal";
    }
}

impl ControllerOutputs {
    /// Closed mode, idle: the outputs before the first sample.
    pub const IDLE: ControllerOutputs = ControllerOutputs {
        valve1_to_exhaust: false,
        valve2_to_exhaust: false,
        command: 0,
        mode: Mode::Idle as i32,
        error: 0.0,
        in_position: false,
    };
}

/// What one `step` call did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepReport {
    /// Sample instants processed in this call. More than one means the caller's step is
    /// longer than the controller's sample period: every one of them saw the same (held)
    /// inputs, and only the last one's command is visible.
    pub samples: u32,
}

/// A refused `step` call; the controller state is unchanged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputError {
    /// The FMU name of an input of [`ControllerInputs`] (not finite, or outside its
    /// declared range), [`TIME`] (not finite,
    /// or so large that the sample period is not resolvable), or [`STEP_SIZE`] (negative /
    /// not finite, or spanning more than
    /// [`MAX_SAMPLES_PER_STEP`] sample instants).
    pub name: &'static str,
    /// The refused value.
    pub value: f64,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = FmtValue(self.value);
        match self.name {
            TIME if self.value.is_finite() => {
                write!(f, "{} = {v}: too large for the controller's sample period to be resolved", self.name)
            }
            STEP_SIZE if self.value.is_finite() && self.value >= 0.0 => {
                write!(f, "{} = {v}: spans more than {} controller sample instants", self.name, MAX_SAMPLES_PER_STEP)
            }
            STEP_SIZE => write!(f, "{} = {v}: must be finite and >= 0", self.name),
            _ if self.value.is_finite() => {
                let range = ControllerInputs::SPECS.iter().find(|s| s.name == self.name).map(|s| s.range.text());
                write!(
                    f,
                    "{} = {v}: outside the allowed {}; no valve command issued",
                    self.name,
                    range.unwrap_or_default()
                )
            }
            _ => write!(f, "{} = {v}: must be finite; no valve command issued", self.name),
        }
    }
}

impl std::error::Error for InputError {}

/// The dual-mode on-off position controller of chapters 4 and 5. The whole state is in
/// this value (clone it or serialize it to save an FMU state); everything is deterministic.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Controller {
    params: ControllerParams,
    clock: SampleClock,
    mode: Mode,
    /// At least one sample has been processed.
    started: bool,
    /// Latched x_d of the current move.
    target: f64,
    /// Sign of x_d - x at the start of the move (+1 / -1), used by mode 1.
    direction: f64,
    /// Position used at the last sample (measured, or integrated velocity).
    x_est: f64,
    /// Velocity and instant of the last sample (trapezoidal integration).
    v_prev: f64,
    t_prev: f64,
    /// The in-position monitor.
    monitor: InPositionMonitor,
    /// Scheme 4's planner state (`Some` only for scheme 4).
    scheme4: Option<Box<Scheme4>>,
    outputs: ControllerOutputs,
    samples_processed: u64,
}

impl Controller {
    /// A controller whose first sample is at `start_time` (the FMU's start time). Before
    /// it, outputs are [`ControllerOutputs::IDLE`]. A non-finite `start_time` is refused
    /// with `name = "startTime"`.
    pub fn new(params: ControllerParams, start_time: f64) -> Result<Controller, ParamError> {
        params.validate()?;
        if !start_time.is_finite() {
            return Err(ParamError { name: "startTime", allowed: "range (-inf, inf)".to_string(), value: start_time });
        }
        let period = params.mode2_period();
        let scheme4 = (params.scheme == Scheme::Precision).then(|| Box::new(Scheme4::new(params.scheme4)));
        Ok(Controller {
            params,
            clock: SampleClock::new(start_time, period),
            mode: Mode::Idle,
            started: false,
            target: 0.0,
            direction: 1.0,
            x_est: 0.0,
            v_prev: 0.0,
            t_prev: start_time,
            monitor: InPositionMonitor::default(),
            scheme4,
            outputs: ControllerOutputs::IDLE,
            samples_processed: 0,
        })
    }

    /// New values of the tunable parameters (see [`ControllerParams`]), used from the next
    /// sample on. Refused, with the controller unchanged, if a value is outside its range
    /// or a fixed parameter differs from the one the controller was built with.
    pub fn retune(&mut self, params: ControllerParams) -> Result<(), ParamError> {
        params.validate()?;
        self.params.check_fixed_unchanged(&params)?;
        self.params = params;
        Ok(())
    }

    /// Outputs of the last processed sample ([`ControllerOutputs::IDLE`] before any).
    pub fn outputs(&self) -> ControllerOutputs {
        self.outputs
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Position the controller used at its last sample (the measured one, or the
    /// integrated-velocity estimate); `None` before the first sample.
    pub fn position(&self) -> Option<f64> {
        self.started.then_some(self.x_est)
    }

    /// Latched target of the current move; `None` before the first sample.
    pub fn latched_target(&self) -> Option<f64> {
        self.started.then_some(self.target)
    }

    /// The next sample instant not yet processed.
    pub fn next_sample_time(&self) -> f64 {
        self.clock.next_instant()
    }

    /// Current sample period (1 / `mode1.rate` in mode 1, else 1 / `mode2.rate`).
    pub fn sample_period(&self) -> f64 {
        self.clock.period()
    }

    /// Sample instants processed since construction.
    pub fn samples_processed(&self) -> u64 {
        self.samples_processed
    }

    /// Advance from communication point `t` to `t + h`.
    ///
    /// Processes, in order, every sample instant t_k not yet processed with
    /// t_k < t + h (an instant within the clock tolerance of t + h belongs to the next
    /// call), so normally t <= t_k < t + h. All of them use `inputs` (held over the call).
    /// An instant at t therefore sees the inputs of time t, and its command is visible in
    /// [`outputs`](Self::outputs) after this call, i.e. from t + h on. Instants that a
    /// jump in the caller's time skipped by more than half a sample period are dropped.
    ///
    /// Refuses (state unchanged, no new command) any non-finite input, a non-finite `t`,
    /// a negative or non-finite `h`, or a call spanning more than
    /// [`MAX_SAMPLES_PER_STEP`] instants. `h == 0` processes nothing. No heap allocation.
    pub fn step(&mut self, t: f64, h: f64, inputs: &ControllerInputs) -> Result<StepReport, InputError> {
        if !t.is_finite() {
            return Err(InputError { name: TIME, value: t });
        }
        if !(h.is_finite() && h >= 0.0) {
            return Err(InputError { name: STEP_SIZE, value: h });
        }
        // Non-finite inputs and inputs outside their declared ranges.
        inputs.check_ranges().map_err(|e| InputError { name: e.name, value: e.value })?;
        let end = t + h;
        let min_period = self.params.mode1_period().min(self.params.mode2_period());
        if !end.is_finite() || end.abs().max(t.abs()) * 1e-10 > min_period {
            return Err(InputError { name: TIME, value: t });
        }
        let mut clock = self.clock.clone();
        clock.drop_missed(t);
        // The work of one call is bounded by MAX_SAMPLES_PER_STEP, a constant: the instants
        // are counted with the shortest period the clock can run at during the call (its
        // own and both modes'), so no sampling rate and no restored clock can raise it.
        let shortest = clock.period().min(self.params.mode1_period()).min(self.params.mode2_period());
        let instants = (end - clock.next_instant()) / shortest;
        if instants.is_nan() || instants > MAX_SAMPLES_PER_STEP {
            return Err(InputError { name: STEP_SIZE, value: h });
        }
        self.clock = clock;

        let mut samples: u32 = 0;
        while self.clock.due_before(end) {
            let tk = self.clock.next_instant();
            self.sample(tk, t, end, inputs);
            samples = samples.saturating_add(1);
            // No float progress, or more instants than counted above: neither can happen
            // after the check, but the loop must end whatever the state says.
            if self.clock.next_instant() <= tk || f64::from(samples) > MAX_SAMPLES_PER_STEP + 1.0 {
                break;
            }
        }
        if let Some(s4) = self.scheme4.as_deref_mut() {
            // the valves see the command from the end of this call on
            s4.commit(end, h);
        }
        Ok(StepReport { samples })
    }

    /// Checks a controller restored from an FMU state (untrusted bytes) against what
    /// [`Controller::new`] and [`Controller::step`] can produce, at `time`, the end of the
    /// last call: parameters through [`ControllerParams::validate`], the sample clock at
    /// the period of the current mode (so a restored clock cannot make a call sample more
    /// often than the rates allow), finite numbers, mode, command, valves and timers
    /// consistent with each other, and scheme 4's planner exactly when scheme 4 is chosen
    /// (checked by [`Scheme4::check_restored`]). The error names the first field that is
    /// not.
    pub fn check_restored(&self, time: f64) -> Result<(), String> {
        let p = &self.params;
        p.validate().map_err(|e| format!("parameter {e}"))?;
        let s4 = self.scheme4.as_deref();
        if s4.is_some() != (p.scheme == Scheme::Precision) {
            return Err(format!(
                "it has {} scheme 4 planner with scheme {:?}",
                if s4.is_some() { "a" } else { "no" },
                p.scheme
            ));
        }
        // Scheme 4 samples at mode2.rate throughout.
        let period = match (s4, self.mode) {
            (None, Mode::TimeOptimal) => p.mode1_period(),
            _ => p.mode2_period(),
        };
        self.clock.check_restored(period, time)?;
        for (what, x) in [
            ("latched target", self.target),
            ("position estimate", self.x_est),
            ("last sampled velocity", self.v_prev),
            ("last sample instant", self.t_prev),
            ("error output", self.outputs.error),
        ] {
            if !x.is_finite() {
                return Err(format!("its {what} {x} is not a finite number"));
            }
        }
        if self.direction != 1.0 && self.direction != -1.0 {
            return Err(format!("its move direction {} is neither +1 nor -1", self.direction));
        }
        if self.t_prev > time {
            return Err(format!("its last sample instant {} s is after the time {time} s", self.t_prev));
        }
        self.monitor.check_restored(self.t_prev)?;
        let o = &self.outputs;
        let valves = (o.valve1_to_exhaust, o.valve2_to_exhaust);
        let consistent = if !self.started {
            self.mode == Mode::Idle && *o == ControllerOutputs::IDLE && !self.monitor.inside()
        } else {
            self.mode != Mode::Idle
                && o.mode == self.mode as i32
                && (!o.in_position || self.monitor.inside())
                && match s4 {
                    Some(_) => o.command == law::command_of(valves),
                    None => {
                        (-1..=1).contains(&o.command)
                            && law::valves(o.command) == valves
                            && !matches!(self.mode, Mode::Landing | Mode::Correcting)
                            && (self.mode != Mode::TimeOptimal || f64::from(o.command) == self.direction)
                            && (self.mode != Mode::Holding || (p.hold_on_arrival && o.command == 0))
                    }
                }
        };
        if !consistent {
            return Err(format!(
                "its mode {:?} (started: {}) does not fit its outputs {o:?} and timers",
                self.mode, self.started
            ));
        }
        if let Some(s4) = s4 {
            s4.check_restored(&p.scheme4, self.mode as i32, period, time)
                .map_err(|e| format!("its scheme 4 planner: {e}"))?;
        }
        Ok(())
    }

    /// One sample instant `tk` of the call from `start` to `end`.
    fn sample(&mut self, tk: f64, start: f64, end: f64, u: &ControllerInputs) {
        let p = &self.params;
        self.samples_processed = self.samples_processed.saturating_add(1);

        // Position: measured, or the integrated tachometer of section 3.4.3 / 5.2. The
        // start is latched from the position input at the first sample; afterwards the
        // trapezoidal rule over the actual interval t_k - t_{k-1} (which changes with the
        // mode, as the thesis programme accounted for in section 5.2).
        let x = match p.position_source {
            PositionSource::Measured => u.x,
            PositionSource::IntegratedVelocity if self.started => {
                self.x_est + (0.5 * self.v_prev + 0.5 * u.v) * (tk - self.t_prev)
            }
            PositionSource::IntegratedVelocity => u.x,
        };
        self.x_est = x;
        self.v_prev = u.v;
        self.t_prev = tk;

        let prev_mode = self.mode;
        let tol = self.clock.tolerance(tk);

        // A move starts at the first sample and on every setpoint change beyond the
        // tolerance, against the latched target.
        let new_move = !self.started || (u.target_x - self.target).abs() > p.target_tolerance;
        self.started = true;
        if new_move {
            self.target = u.target_x;
            self.monitor.restart();
        }
        if let Some(s4) = self.scheme4.as_deref_mut() {
            let period = p.mode2_period();
            let d = s4.sample(tk, start, end, period, self.target, x, u.v, u.p1, u.p2, new_move);
            self.mode = match d.phase {
                scheme4::Phase::Transport => Mode::TimeOptimal,
                scheme4::Phase::Settling => Mode::Feedback,
                scheme4::Phase::Holding => Mode::Holding,
                scheme4::Phase::Landing => Mode::Landing,
                scheme4::Phase::Correcting => Mode::Correcting,
            };
            let bands = Bands { x_tolerance: p.x_tolerance, v_tolerance: p.v_tolerance, hold_time: p.hold_time };
            let in_position = self.monitor.update(tk, x, self.target - x, u.v, &bands, tol);
            if new_move || self.mode != prev_mode {
                self.clock.reanchor(tk, period);
            } else {
                self.clock.advance();
            }
            self.outputs = ControllerOutputs {
                valve1_to_exhaust: d.valves.0,
                valve2_to_exhaust: d.valves.1,
                command: law::command_of(d.valves),
                mode: self.mode as i32,
                error: d.error,
                in_position,
            };
            return;
        }
        if new_move {
            let d = self.target - x;
            if d.abs() <= p.x_tolerance {
                // Already inside the position band: no time-optimal phase, straight to
                // the regulating mode 2.
                self.mode = Mode::Feedback;
            } else {
                self.mode = Mode::TimeOptimal;
                self.direction = if d > 0.0 { 1.0 } else { -1.0 };
            }
        }
        let x_d = self.target;
        let remaining = x_d - x;

        let mut command = 0;
        let mut error = remaining;
        if self.mode == Mode::TimeOptimal {
            if law::reached_target(remaining, self.direction)
                || law::on_switching_curve(p.k_sw, remaining, u.v, self.direction)
            {
                self.mode = Mode::Feedback; // decided by mode 2 at this same sample
            } else {
                command = self.direction as i32;
            }
        }
        if self.mode == Mode::Feedback {
            let e = law::switching_function(p.scheme, p.tau_c, p.k_p, x_d, x, u.v, u.p1, u.p2);
            command = law::relay(e);
            error = e;
        }

        // In-position monitor (section 4.2 j, see [`InPositionMonitor`]).
        let bands = Bands { x_tolerance: p.x_tolerance, v_tolerance: p.v_tolerance, hold_time: p.hold_time };
        let in_position = self.monitor.update(tk, x, remaining, u.v, &bands, tol);

        if p.hold_on_arrival && in_position && self.mode != Mode::Holding {
            self.mode = Mode::Holding;
        }
        if self.mode == Mode::Holding {
            command = 0;
            error = remaining;
        }

        if new_move || self.mode != prev_mode {
            let period = match self.mode {
                Mode::TimeOptimal => p.mode1_period(),
                _ => p.mode2_period(),
            };
            self.clock.reanchor(tk, period);
        } else {
            self.clock.advance();
        }

        let (valve1_to_exhaust, valve2_to_exhaust) = law::valves(command);
        self.outputs = ControllerOutputs {
            valve1_to_exhaust,
            valve2_to_exhaust,
            command,
            mode: self.mode as i32,
            error,
            in_position,
        };
    }
}
