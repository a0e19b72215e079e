//! Plant physics of the on-off valve pneumatic actuator (thesis chapter 3), no FMI.
//!
//! * [`params`]: parameters, defaults (Table 4.2) and validation.
//! * [`valve`]: the valve parameters and the delay rule of the pair.
//! * [`chamber`]: the gas parameters.
//! * the equations themselves (orifice flow, chamber pressure rates, friction and
//!   break-away, the supply line of section 3.5.1, the delay line) are written once, in the
//!   `pneumatics` crate, for the plant and scheme 4's model.
//! * [`friction`]: sliding friction (eqs 13, 16, C_FV switch of 3.6.1), stick state.
//! * [`brake`]: the friction brake of section 5.7 (static force growing at rest, Stribeck
//!   curve, viscous part, pre-sliding deflection of the blocks), all scaled by its force.
//! * [`load`]: driving force and end stops.
//! * [`sensor`]: quantisation of Table 3.1.
//! * [`supply_draw`]: the air drawn from the supply, from the integrated valve masses.
//! * [`integrator`]: adaptive embedded Runge-Kutta (Bogacki-Shampine 3(2) by default,
//!   Dormand-Prince 5(4) on request) with breakpoints and state events.
//! * `rhs`: the right-hand side assembled from the above, and the discrete state it reads.
//!
//! The continuous state is x, v, p1, p2 and the integrated valve mass of each chamber;
//! the discrete state is the motion mode (stuck, or sliding in a direction), the
//! valve delay lines, the C_FV reversal latch, the brake's contact (holding where it is
//! anchored, or slipping), the external force and the proposed step size. Everything is plain data, so `Clone` and serde give exact snapshots
//! and a restored plant continues bit-identically.

pub mod brake;
pub mod chamber;
pub mod friction;
pub mod integrator;
pub mod load;
pub mod params;
pub mod reference;
mod rhs;
pub mod sensor;
pub mod supply_draw;
pub mod valve;

pub use integrator::IntegrationError;
pub use params::{ParamError, PlantParams};

use brake::{Contact, Rest};
use friction::FrictionState;
use integrator::{ExactF64, HybridSystem, SolverSettings, SolverState};
use model_description::{variables, VariableGroup};
use rhs::{Discrete, Eval, Model};
use serde::{Deserialize, Serialize};
use supply_draw::SupplyDraw;
use valve::ValvePair;

/// Index of each continuous state.
const X: usize = 0;
const V: usize = 1;
const P1: usize = 2;
const P2: usize = 3;
const M1: usize = 4;
const M2: usize = 5;
const N_STATES: usize = 6;

/// Motion mode of piston and load.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Motion {
    /// At rest, held by static friction or by an end stop.
    Stuck,
    /// Sliding in direction `dir` (+1 toward x = L, -1 toward the bump stop).
    Sliding { dir: i8 },
}

/// Everything except the continuous state and time: the model (parameters and their
/// constants) and the discrete state.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Core {
    model: Model,
    motion: Motion,
    valves: ValvePair,
    friction: FrictionState,
    /// The brake's contact (holding at the start position throughout without a brake) and
    /// when it last came to hold the rod.
    contact: Contact,
    rest: Rest,
    external_force: f64,
    /// Air drawn from the supply (read at valve switches only, never by the right-hand side).
    supply_draw: SupplyDraw,
}

impl Core {
    /// The part of the discrete state the right-hand side reads.
    #[inline(always)]
    fn discrete(&self) -> Discrete {
        Discrete {
            valves: self.valves.effective(),
            motion: self.motion,
            reversed: self.friction.reversed,
            reversal_time: ExactF64(self.friction.reversal_time),
            external_force: ExactF64(self.external_force),
            brake: self.contact,
        }
    }

    /// Decide the mode of a piston at rest (v = 0) at state `y`: slide if the drive
    /// beats the break-away force in a direction not blocked by a stop, else stuck.
    fn resolve_at_rest(&mut self, t: f64, y: &mut [f64; N_STATES]) {
        y[V] = 0.0;
        let (drive, breakaway) = self.model.at_rest(&self.contact, &self.rest, t, y, self.external_force);
        for dir in [1i8, -1] {
            if load::direction_allowed(y[X], self.model.params.stroke, dir) && f64::from(dir) * drive > breakaway {
                self.motion = Motion::Sliding { dir };
                self.friction.start_motion(dir, t);
                let brake = &self.model.k.brake;
                if brake.present() && !brake.compliant() {
                    // The rod breaks away from rigid blocks at the force they held.
                    self.contact = Contact::Slipping { peak: self.rest.breakaway(brake, t) };
                }
                return;
            }
        }
        self.motion = Motion::Stuck;
    }

    /// Margin of compliant blocks holding the rod to their break-away force, N (infinite
    /// when no such blocks hold it).
    #[inline(always)]
    fn holding_margin(&self, t: f64, y: &[f64; N_STATES]) -> f64 {
        let brake = &self.model.k.brake;
        match self.contact {
            Contact::Holding { anchor } if brake.compliant() => {
                self.rest.breakaway(brake, t) - brake.spring_force(y[X] - anchor).abs()
            }
            _ => f64::INFINITY,
        }
    }

    /// The rod stops at `y` (after sliding toward `dir`): blocks that slipped hold it again,
    /// carrying the force they had at the stop, and their static force grows from there.
    fn brake_holds(&mut self, t: f64, y: &[f64; N_STATES], dir: i8) {
        if let Contact::Slipping { peak } = self.contact {
            let brake = &self.model.k.brake;
            let held = brake.force_at_stop(peak);
            self.contact = Contact::Holding { anchor: brake.anchor_for(y[X], f64::from(dir) * held) };
            self.rest = Rest { since: t, held };
        }
        // Held blocks never carry more than their break-away force: past it they slip (the
        // anchor follows) until it is met again.
        if let (Contact::Holding { anchor }, true) = (self.contact, self.holding_margin(t, y) < 0.0) {
            let brake = &self.model.k.brake;
            let limit = self.rest.breakaway(brake, t).copysign(y[X] - anchor);
            self.contact = Contact::Holding { anchor: brake.anchor_for(y[X], limit) };
        }
    }

    fn settings(&self) -> SolverSettings {
        let p = &self.model.params;
        SolverSettings { tolerance: p.tolerance, max_step: p.max_step }
    }
}

/// The number a brake contact holds.
fn contact_number(c: &Contact) -> f64 {
    match *c {
        Contact::Holding { anchor } => anchor,
        Contact::Slipping { peak } => peak,
    }
}

impl Core {
    /// A restored brake contact (untrusted) against what the plant can produce at `time` with
    /// the state `y`: none without a brake; holding while the piston is stuck (and, for
    /// compliant blocks, while it moves elastically), deflected no further than its break-away
    /// force allows; slipping only while the piston slides, from a force between brake.F_C and
    /// the static force; at rest since a time of the run, having carried such a force.
    fn check_contact(&self, start: f64, time: f64, y: &[f64; N_STATES]) -> Result<(), String> {
        let brake = &self.model.k.brake;
        let (c, rest) = (self.contact, self.rest);
        let refuse = |what: String| Err(format!("its brake contact {c:?} ({rest:?}): {what}"));
        if !brake.present() {
            let (none, none_rest) = (Contact::Holding { anchor: self.model.params.x0 }, Rest::long(brake, start));
            return if c == none && rest == none_rest {
                Ok(())
            } else {
                refuse(format!("without a brake (brake.F_C = 0) it must be {none:?} ({none_rest:?})"))
            };
        }
        let forces =
            format!("[brake.F_C, brake.staticRatio x brake.F_C] = [{}, {}] N", brake.coulomb, brake.static_force);
        let in_forces = |f: f64| f >= brake.coulomb && f <= brake.static_force;
        let Rest { since, held } = rest;
        if !(since >= start && since <= time) {
            return refuse(format!("its time at rest began at {since} s, outside [{start}, {time}] s"));
        }
        if !in_forces(held) {
            return refuse(format!("the force it held {held} N is outside {forces}"));
        }
        match (c, self.motion) {
            (Contact::Holding { anchor }, motion) => {
                if !brake.compliant() && motion != Motion::Stuck {
                    return refuse("rigid blocks hold the rod only while the piston is stuck".into());
                }
                let limit = rest.breakaway(brake, time);
                let spring = brake.spring_force(y[X] - anchor);
                if !(anchor.is_finite() && spring.abs() <= limit * (1.0 + 1e-12)) {
                    return refuse(format!(
                        "anchored at {anchor} m it carries {spring} N at piston.x = {} m, beyond its break-away force {limit} N",
                        y[X]
                    ));
                }
            }
            (Contact::Slipping { peak }, Motion::Sliding { .. }) => {
                if !in_forces(peak) {
                    return refuse(format!("its break-away force {peak} N is outside {forces}"));
                }
            }
            (Contact::Slipping { .. }, Motion::Stuck) => return refuse("it slips while the piston is stuck".into()),
        }
        Ok(())
    }
}

impl HybridSystem<N_STATES> for Core {
    /// The whole of [`Discrete`]: the right-hand side can read nothing else.
    type Key = Discrete;

    #[inline(always)]
    fn rhs(&self, t: f64, y: &[f64; N_STATES]) -> [f64; N_STATES] {
        self.model.evaluate(&self.discrete(), t, y).deriv
    }

    #[inline(always)]
    fn guard(&self, t: f64, y: &[f64; N_STATES]) -> f64 {
        let stroke = self.model.params.stroke;
        match self.motion {
            Motion::Stuck => {
                // Margin to break-away in the most loaded allowed direction.
                let (drive, breakaway) = self.model.at_rest(&self.contact, &self.rest, t, y, self.external_force);
                let mut worst = f64::INFINITY;
                for dir in [1i8, -1] {
                    if load::direction_allowed(y[X], stroke, dir) {
                        worst = worst.min(breakaway - f64::from(dir) * drive);
                    }
                }
                worst
            }
            Motion::Sliding { dir } => {
                // Velocity must keep its direction and the stop ahead must not be passed, and
                // blocks that hold the rod must not be loaded past their break-away force.
                let s = f64::from(dir);
                (s * y[V]).min(load::gap_ahead(y[X], stroke, dir)).min(self.holding_margin(t, y))
            }
        }
    }

    fn on_event(&mut self, t: f64, y: &mut [f64; N_STATES]) {
        let stroke = self.model.params.stroke;
        if let Motion::Sliding { dir } = self.motion {
            let gap = load::gap_ahead(y[X], stroke, dir);
            if gap <= 0.0 {
                // Inelastic impact: no penetration, velocity lost.
                y[X] = load::stop_ahead(stroke, dir);
            } else if f64::from(dir) * y[V] > 0.0 && self.holding_margin(t, y) < 0.0 {
                // Compliant blocks reach their break-away force while the rod moves on: they
                // slip from that force on, and the piston keeps sliding.
                self.contact = Contact::Slipping { peak: self.rest.breakaway(&self.model.k.brake, t) };
                return;
            }
            // A reversal located right next to a stop may leave x a rounding error beyond it.
            y[X] = y[X].clamp(0.0, stroke);
            self.brake_holds(t, y, dir);
        }
        y[X] = y[X].clamp(0.0, stroke);
        self.resolve_at_rest(t, y);
    }

    fn next_breakpoint(&self, t: f64) -> f64 {
        let mut next = self.valves.next_change_time().unwrap_or(f64::INFINITY);
        let tc = self.model.k.supply_clamp_time;
        if tc > t {
            next = next.min(tc);
        }
        next
    }

    fn apply_due(&mut self, t: f64, y: &[f64; N_STATES]) {
        let before = self.valves.effective();
        self.valves.apply_due(t);
        let after = self.valves.effective();
        if after != before {
            self.supply_draw.on_switch(before, after, [y[M1], y[M2]]);
        }
    }

    fn error_scale(&self) -> [f64; N_STATES] {
        self.model.k.error_scale
    }

    fn project(&self, y: &mut [f64; N_STATES]) {
        y[P1] = y[P1].max(0.0);
        y[P2] = y[P2].max(0.0);
    }

    #[inline(always)]
    fn rhs_key(&self) -> Option<Discrete> {
        Some(self.discrete())
    }
}

/// The pneumatic actuator plant: parameters plus full state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Plant {
    core: Core,
    time: f64,
    state: [f64; N_STATES],
    solver: SolverState<N_STATES, Discrete>,
}

variables! {
    /// What the plant reads at each communication point.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct PlantInputs as inputs with names PlantInputNames {
        pub valve1_to_exhaust: bool = false => "valve1.toExhaust",
            "Valve 1 command: true connects chamber 1 to exhaust, false to supply (3/2 valve, section 3.2); applied after the valve delays";
        pub valve2_to_exhaust: bool = false => "valve2.toExhaust",
            "Valve 2 command: true connects chamber 2 to exhaust, false to supply (3/2 valve, section 3.2); applied after the valve delays";
        /// N, positive toward +x.
        pub external_force: f64 = 0.0 => "external.F" .quantity(Force).range(-1e6, 1e6),
            "External force on the load, positive toward +x, at most 1 MN either way (eq 12; 0 in the thesis's tests)";
    }
}

/// The inputs' names, which the outputs' ModelStructure dependencies name them by.
const INPUT: PlantInputNames = PlantInputs::NAMES;

variables! {
    /// Outputs at the plant's current time (SI, absolute pressures). None follows an input
    /// within a communication point: they are the state at the end of the last step and
    /// what the state gives with the inputs of that step (piston.a, piston.F_friction,
    /// the valve flows), so a new input shows from the next step on. In Initialization
    /// Mode the plant is built with the inputs set so far: the external force can break
    /// the piston loose and sets the acceleration and the friction that holds it, and with
    /// a zero valve.firstDelay a valve command switches its valve at once (its chamber's
    /// flow and the flow drawn from the supply). supply.m and the velocities start at 0.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct PlantOutputs as outputs {
        pub x: f64 => "piston.x" .quantity(Position), "Piston position x from the bump stop of chamber 1 (section 3.3.3)";
        pub v: f64 => "piston.v" .constant_at_start().quantity(Velocity), "Piston velocity dx/dt";
        pub a: f64 => "piston.a" .initial_feedthrough(&[INPUT.external_force]).quantity(Acceleration), "Piston acceleration d2x/dt2 (eq 12)";
        pub p1: f64 => "chamber1.p" .quantity(Pressure), "Absolute pressure p1 of chamber 1 (eqs 1-7)";
        pub p2: f64 => "chamber2.p" .quantity(Pressure), "Absolute pressure p2 of chamber 2 (eqs 1-7)";
        pub dp: f64 => "dp" .quantity(Pressure), "Pressure difference p1 - p2 across the piston";
        /// Positive while moving toward +x; at rest the static friction that holds the piston,
        /// zero for the part an end stop carries.
        pub friction: f64 => "piston.F_friction" .initial_feedthrough(&[INPUT.external_force]).quantity(Force),
            "Total friction force incl. brake, signed so that m a = A dp + external.F - piston.F_friction (eq 16, section 5.7)";
        pub mdot1: f64 => "chamber1.mdot" .initial_feedthrough(&[INPUT.valve1_to_exhaust]).quantity(MassFlowRate),
            "Net mass flow into chamber 1 through valve 1 (Sanville, eqs 10-11)";
        pub mdot2: f64 => "chamber2.mdot" .initial_feedthrough(&[INPUT.valve2_to_exhaust]).quantity(MassFlowRate),
            "Net mass flow into chamber 2 through valve 2 (Sanville, eqs 10-11)";
        pub supply_p: f64 => "supply.p" .quantity(Pressure), "Absolute supply pressure p_s(t) (section 3.5.1)";
        pub stuck: bool => "piston.stuck" .discrete().initial_feedthrough(&[INPUT.external_force]),
            "True while the piston is held at rest by static friction or an end stop (Karnopp stick state)";
        pub sensor_x: f64 => "sensor.x" .quantity(Position),
            "Position as the rig's transducer reads it, quantised to the resolution of Table 3.1";
        pub sensor_v: f64 => "sensor.v" .constant_at_start().quantity(Velocity),
            "Velocity as the rig's transducer reads it, quantised to the resolution of Table 3.1";
        pub sensor_p1: f64 => "sensor.p1" .quantity(Pressure),
            "Chamber 1 pressure as the rig's transducer reads it, quantised to the resolution of Table 3.1";
        pub sensor_p2: f64 => "sensor.p2" .quantity(Pressure),
            "Chamber 2 pressure as the rig's transducer reads it, quantised to the resolution of Table 3.1";
        /// Negative while a chamber above supply pressure blows back into the supply.
        pub supply_mdot: f64 => "supply.mdot" .initial_feedthrough(&[INPUT.valve1_to_exhaust, INPUT.valve2_to_exhaust]).quantity(MassFlowRate),
            "Mass flow drawn from the supply through the supply paths of both valves (negative while a chamber above supply pressure blows back)";
        pub supply_m: f64 => "supply.m" .constant_at_start().quantity(Mass),
            "Net air mass drawn from the supply since the start time: the integral of supply.mdot, exact at valve switches";
    }
}

impl Plant {
    /// Validate `params` and build the plant at rest at `start_time`: both valves at supply
    /// (closed mode), velocity 0, stuck unless the initial forces beat static friction.
    pub fn new(params: PlantParams, start_time: f64) -> Result<Plant, ParamError> {
        params.validate()?;
        if !start_time.is_finite() {
            return Err(ParamError { name: "startTime", allowed: "finite".into(), value: start_time });
        }
        let state = [params.x0, 0.0, params.p1_initial, params.p2_initial, 0.0, 0.0];
        let model = Model::new(params, start_time);
        let (contact, rest) = (Contact::Holding { anchor: model.params.x0 }, Rest::long(&model.k.brake, start_time));
        let mut core = Core {
            model,
            motion: Motion::Stuck,
            valves: ValvePair::new(),
            friction: FrictionState::default(),
            contact,
            rest,
            external_force: 0.0,
            supply_draw: SupplyDraw::new(),
        };
        let mut state = state;
        core.resolve_at_rest(start_time, &mut state);
        Ok(Plant { core, time: start_time, state, solver: SolverState::default() })
    }

    /// Parameters the plant was built with.
    pub fn params(&self) -> &PlantParams {
        &self.core.model.params
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Current motion mode.
    pub fn motion(&self) -> Motion {
        self.core.motion
    }

    /// Has the motion reversed at least once (C_FV switched to its reversed value)?
    pub fn friction_reversed(&self) -> bool {
        self.core.friction.reversed
    }

    /// Valve positions in effect now (true = chamber to exhaust).
    pub fn valve_positions(&self) -> [bool; 2] {
        self.core.valves.effective()
    }

    /// Delay lines of both valves (pending changes), for inspection.
    pub fn valves(&self) -> &ValvePair {
        &self.core.valves
    }

    /// New valve commands at the plant's current time (true = chamber to exhaust, false =
    /// chamber to supply); delays applied internally; a call with unchanged commands is a no-op.
    pub fn command_valves(&mut self, valve1_to_exhaust: bool, valve2_to_exhaust: bool) {
        let delays = self.core.model.params.valve.delays();
        let before = self.core.valves.effective();
        self.core.valves.command(self.time, [valve1_to_exhaust, valve2_to_exhaust], &delays);
        let after = self.core.valves.effective();
        if after != before {
            // a zero delay applies the change at once
            self.core.supply_draw.on_switch(before, after, [self.state[M1], self.state[M2]]);
        }
    }

    /// External force on the load, N, positive toward +x. Non-finite values are ignored
    /// (the previous force stays). A piston at rest is re-checked for break-away at once.
    pub fn set_external_force(&mut self, force: f64) {
        if !force.is_finite() || force == self.core.external_force {
            return;
        }
        self.core.external_force = force;
        if self.core.motion == Motion::Stuck {
            self.core.resolve_at_rest(self.time, &mut self.state);
        }
    }

    /// The inputs of a communication point: valve commands, then the external force.
    #[inline]
    pub fn set_inputs(&mut self, inputs: &PlantInputs) {
        self.command_valves(inputs.valve1_to_exhaust, inputs.valve2_to_exhaust);
        self.set_external_force(inputs.external_force);
    }

    /// External force in effect, N.
    pub fn external_force(&self) -> f64 {
        self.core.external_force
    }

    /// Integrate from `self.time()` to `t_end` (t_end >= time; equal is a no-op). On error
    /// the plant is left unchanged, except that the integrator's derivative cache is
    /// emptied (it only saves evaluations: the results do not depend on it).
    pub fn advance_to(&mut self, t_end: f64) -> Result<(), IntegrationError> {
        self.advance_with_stats(t_end).map(|_| ())
    }

    /// As [`Plant::advance_to`], returning the integrator's work counters.
    pub fn advance_with_stats(&mut self, t_end: f64) -> Result<integrator::Stats, IntegrationError> {
        if t_end == self.time {
            return Ok(integrator::Stats::default());
        }
        // Integrate in place; on error the discrete state advance() may change (mode,
        // friction latch, consumed valve changes) is restored.
        let brake_state = (self.core.contact, self.core.rest);
        let backup = (self.core.motion, self.core.friction, self.core.valves.mark(), self.solver.step, brake_state);
        let supply_draw = self.core.supply_draw;
        // The solver memory is updated in place (copying it costs more than the rest of
        // the bookkeeping); on error its step proposal is restored and its cache dropped.
        let (mut t, mut y) = (self.time, self.state);
        let memory = &mut self.solver;
        let settings = self.core.settings();
        let result = match self.core.model.params.method {
            params::METHOD_BOGACKI_SHAMPINE => integrator::advance::<integrator::BogackiShampine32, _, N_STATES>(
                &mut self.core,
                &mut t,
                &mut y,
                memory,
                &settings,
                t_end,
            ),
            // validate() admits only the two methods.
            _ => integrator::advance::<integrator::DormandPrince54, _, N_STATES>(
                &mut self.core,
                &mut t,
                &mut y,
                memory,
                &settings,
                t_end,
            ),
        };
        match result {
            Ok(stats) => {
                self.time = t;
                self.state = y;
                Ok(stats)
            }
            Err(e) => {
                (self.core.motion, self.core.friction) = (backup.0, backup.1);
                self.core.valves.rewind(backup.2);
                self.core.supply_draw = supply_draw;
                self.solver.step = backup.3;
                (self.core.contact, self.core.rest) = backup.4;
                self.solver.last_stage = None;
                Err(e)
            }
        }
    }

    /// Outputs consistent with the state at `self.time()`.
    pub fn outputs(&self) -> PlantOutputs {
        let y = &self.state;
        // The integrator's last stage is the right-hand side at exactly this state when
        // nothing discrete changed since (FSAL); then only the cheap parts are recomputed.
        let (model, discrete) = (&self.core.model, self.core.discrete());
        let e = match self.solver.last_stage {
            Some(st) if st.matches(self.time, y, &discrete) => {
                let (_, a, friction) = model.mechanics(&discrete, self.time, y);
                let supply_p = model.supply_pressure(self.time);
                Eval { supply_p, mdot: [st.dy[M1], st.dy[M2]], a, friction, deriv: st.dy }
            }
            _ => model.evaluate(&discrete, self.time, y),
        };
        let [sx, sv, sp1, sp2] = sensor::readings(y[X], y[V], y[P1], y[P2]);
        let valves = self.core.valves.effective();
        PlantOutputs {
            x: y[X],
            v: y[V],
            a: e.a,
            p1: y[P1],
            p2: y[P2],
            dp: y[P1] - y[P2],
            friction: e.friction,
            mdot1: e.mdot[0],
            mdot2: e.mdot[1],
            supply_p: e.supply_p,
            stuck: self.core.motion == Motion::Stuck,
            sensor_x: sx,
            sensor_v: sv,
            sensor_p1: sp1,
            sensor_p2: sp2,
            supply_mdot: supply_draw::supply_mass_flow(valves, e.mdot),
            supply_m: self.core.supply_draw.total(valves, [y[M1], y[M2]]),
        }
    }

    /// Checks a plant restored from an FMU state (untrusted bytes) against what
    /// [`Plant::new`] and [`Plant::advance_to`] can produce, at `time` (the instance's
    /// time): parameters through [`PlantParams::validate`] (the constants derived from them
    /// were recomputed when the state was decoded), the continuous state finite and in its
    /// physical domain, a motion mode, friction latch, external force and valve delay lines
    /// that fit it, a positive step proposal no larger than the solver allows, and a cached
    /// derivative that is exactly the right-hand side at its own state. The first field
    /// that fails is named.
    pub fn check_restored(&self, time: f64) -> Result<(), String> {
        let model = &self.core.model;
        let p = &model.params;
        p.validate().map_err(|e| format!("parameter {e}"))?;
        let start = model.start_time;
        if !(start.is_finite() && self.time.is_finite() && self.time >= start) {
            return Err(format!("its time {} s is not a finite time after its start time {start} s", self.time));
        }
        if (self.time - time).abs() > 1e-9 * time.abs().max(1.0) {
            return Err(format!("its time {} s is not the instance's time {time} s", self.time));
        }
        let y = &self.state;
        if !(y[X] >= 0.0 && y[X] <= p.stroke) {
            return Err(format!("piston.x = {} m is outside [0, cylinder.L = {}] m", y[X], p.stroke));
        }
        for (name, value) in
            [("piston.v", y[V]), ("the integrated mass of valve 1", y[M1]), ("the integrated mass of valve 2", y[M2])]
        {
            if !value.is_finite() {
                return Err(format!("{name} = {value} is not a finite number"));
            }
        }
        for (name, value) in [("chamber1.p", y[P1]), ("chamber2.p", y[P2])] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} = {value} Pa is not a finite absolute pressure >= 0"));
            }
        }
        let core = &self.core;
        let motion_fits = match core.motion {
            Motion::Stuck => y[V] == 0.0,
            Motion::Sliding { dir } => {
                (dir == 1 || dir == -1) && f64::from(dir) * y[V] >= 0.0 && core.friction.last_direction == dir
            }
        };
        let friction = core.friction;
        if !motion_fits
            || !(-1..=1).contains(&friction.last_direction)
            || (friction.reversed && friction.last_direction == 0)
        {
            return Err(format!(
                "its motion {:?} does not fit piston.v = {} and the friction state {friction:?}",
                core.motion, y[V]
            ));
        }
        // The latest reversal happened while the plant ran (0 before the first one).
        let reversal = friction.reversal_time;
        let reversal_fits =
            if friction.reversed { reversal >= start && reversal <= self.time } else { reversal == 0.0 };
        if !reversal_fits {
            return Err(format!(
                "its friction's latest reversal time {reversal} s is outside [{start}, {}] s (0 before the first reversal)",
                self.time
            ));
        }
        core.check_contact(start, self.time, y)?;
        // The external force came from the external.F input: its declared range.
        let force = PlantInputs { external_force: core.external_force, ..PlantInputs::default() };
        force.check_ranges().map_err(|e| format!("its external force {e}"))?;
        // A pending change lies at most the longest dead time ahead of its command (a change to
        // supply takes valve.switchDelay + valve.supplyDelayOffset).
        core.valves.check_restored(self.time, p.valve.delays().longest())?;
        let step = self.solver.step;
        if !(step > 0.0 && step <= p.max_step.max(integrator::INITIAL_STEP)) {
            return Err(format!(
                "its integrator's step proposal {step} s is not in (0, solver.maxStep = {}] s",
                p.max_step
            ));
        }
        if let Some(stage) = &self.solver.last_stage {
            let key = &stage.key;
            let key_fits = match key.motion {
                Motion::Stuck => true,
                Motion::Sliding { dir } => dir == 1 || dir == -1,
            } && key.external_force.0.is_finite()
                && contact_number(&key.brake).is_finite();
            let all_finite = stage.t.is_finite() && stage.y.iter().chain(&stage.dy).all(|v| v.is_finite());
            let recomputed = model.evaluate(key, stage.t, &stage.y).deriv;
            if !key_fits || !all_finite || recomputed.iter().zip(&stage.dy).any(|(a, b)| a.to_bits() != b.to_bits()) {
                return Err("its integrator's cached derivative is not the right-hand side at its own state".into());
            }
        }
        Ok(())
    }

    /// Gas mass in each chamber, p V / (R T), kg.
    pub fn chamber_gas_masses(&self) -> [f64; 2] {
        let p = &self.core.model.params;
        let vol = chamber::volumes(self.state[X], p.piston_area, p.stroke, p.dead_volume1, p.dead_volume2);
        [
            chamber::gas_mass(self.state[P1], vol[0], p.gas.gas_constant, p.gas.temperature),
            chamber::gas_mass(self.state[P2], vol[1], p.gas.gas_constant, p.gas.temperature),
        ]
    }

    /// Cumulative integral of each valve's net mass flow into its chamber since start, kg.
    pub fn integrated_valve_mass(&self) -> [f64; 2] {
        [self.state[M1], self.state[M2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The friction's latest reversal time is checked in a restored plant: 0 before the
    /// first reversal, else between the start and the plant's time.
    #[test]
    fn a_restored_reversal_time_outside_the_run_is_refused() {
        let plant = Plant::new(PlantParams::default(), 0.0).unwrap();
        plant.check_restored(0.0).expect("a new plant");
        let with = |reversed: bool, reversal_time: f64| {
            let mut p = plant.clone();
            p.time = 0.4;
            p.core.friction = FrictionState { reversed, last_direction: 1, reversal_time };
            p.check_restored(0.4)
        };
        with(true, 0.3).expect("a reversal during the run");
        for (reversed, t) in [(true, 0.5), (true, -1.0), (true, f64::NAN), (false, 0.3)] {
            let e = with(reversed, t).expect_err("a reversal time the run cannot produce");
            assert!(e.contains("reversal time") && e.contains("[0, 0.4]"), "{e}");
        }
    }
}
