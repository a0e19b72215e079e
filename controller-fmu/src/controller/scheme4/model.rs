//! The controller's own model of the actuator, used by scheme 4 to predict what a valve
//! plan will do before committing to it.
//!
//! It is the physics of thesis chapter 3 reduced to what a prediction over a few hundred
//! milliseconds needs: two chambers with polytropic pressure dynamics (eqs 1-7), Sanville
//! orifice flow with a linear band next to equal pressures (eqs 10-11), a rigid load with
//! Coulomb, velocity and pressure-difference friction (eq 16) and a stick state, and a
//! supply pressure falling along a straight line (section 3.5.1). The chamber, orifice,
//! friction and supply equations are the plant's own (the `pneumatics` crate); what is
//! reduced here is the rest: the air constants (R = 287 J/(kg K), a laminar band of 1e-3),
//! friction without a brake, acceleration term or relaxing C_FV, and the integration. It is integrated with a
//! fixed-step Heun (second-order Runge-Kutta) rule at [`MODEL_STEP`], which is well inside
//! the stability limit of the fastest chamber time constant near equal pressures and
//! accurate to a few micrometres over a braking manoeuvre.
//!
//! Everything is plain `Copy` data: a prediction never allocates.

use model_description::variables;
use pneumatics::orifice::Orifice;
use pneumatics::{chamber, friction, supply};
use serde::{Deserialize, Serialize};

/// Integration step of the predictions, s.
pub const MODEL_STEP: f64 = 0.5e-3;

/// A valve pair state: `(valve 1 to exhaust, valve 2 to exhaust)`.
pub type Valves = (bool, bool);

/// Both chambers to exhaust: the vented neutral of scheme 4.
pub const VENT: Valves = (true, true);

/// Drive toward +x (`dir > 0`: chamber 1 to supply, chamber 2 to exhaust) or -x.
pub fn thrust(dir: f64) -> Valves {
    if dir > 0.0 {
        (false, true)
    } else {
        (true, false)
    }
}

variables! {
    /// Physical parameters of the model (SI, absolute pressures): the `scheme4.model.*`
    /// parameters. Their defaults are the actuator of Table 4.2 with the dead volumes and
    /// orifice characteristics documented for the PneumaticActuator FMU.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct ModelParams as parameters with names ModelParamNames {
        pub mass: f64 = 37.0 => "scheme4.model.m" .quantity(Mass).range(1e-3, 1e5),
            "Scheme 4 model: moving mass (Table 4.2: 37 kg; refined during transport when scheme4.identifyLoad)";
        pub area: f64 = 2.9e-3 => "scheme4.model.A" .quantity(Area).range(1e-6, 1.0),
            "Scheme 4 model: piston area (2.9e-3 m^2)";
        pub stroke: f64 = 0.3 => "scheme4.model.L" .quantity(Position).range(1e-3, 10.0),
            "Scheme 4 model: stroke (300 mm)";
        pub dead_volume1: f64 = 1.5e-5 => "scheme4.model.V_dead1" .quantity(Volume).range(1e-8, 1.0),
            "Scheme 4 model: dead volume of chamber 1 at x = 0";
        pub dead_volume2: f64 = 1.5e-5 => "scheme4.model.V_dead2" .quantity(Volume).range(1e-8, 1.0),
            "Scheme 4 model: dead volume of chamber 2 at x = L";
        pub supply_area: f64 = 3.1e-6 => "scheme4.model.A_supply" .quantity(Area).above(0.0).max(1e-3),
            "Scheme 4 model: effective area of each valve's supply path (Table 4.2: 3.1e-6 m^2)";
        pub exhaust_area: f64 = 4.6e-6 => "scheme4.model.A_exhaust" .quantity(Area).above(0.0).max(1e-3),
            "Scheme 4 model: effective area of each valve's exhaust path (Table 4.2: 4.6e-6 m^2)";
        /// Below 1 - the model's linear band (1e-3), with a margin.
        pub critical_ratio: f64 = 0.3 => "scheme4.model.b" .quantity(Ratio).min(0.0).below(0.998),
            "Scheme 4 model: critical pressure ratio of the Sanville flow formula";
        pub polytropic: f64 = 1.27 => "scheme4.model.n" .quantity(Ratio).range(1.0, 1.67),
            "Scheme 4 model: polytropic exponent of the chambers (Table 4.2: 1.27)";
        pub temperature: f64 = 293.0 => "scheme4.model.T" .quantity(Temperature).range(1.0, 2000.0),
            "Scheme 4 model: gas temperature (293 K)";
        pub exhaust_pressure: f64 = 1.0e5 => "scheme4.model.p_exhaust" .quantity(Pressure).above(0.0).max(1e8),
            "Scheme 4 model: absolute exhaust pressure (1.0 bar)";
        /// Pa abs; used at the controller's first sample only when the chambers do not
        /// show it (the first sample finds both chambers at one pressure, the closed mode
        /// of section 3.2: then that reading is used).
        pub supply_pressure: f64 = 6.5e5 => "scheme4.model.p_supply" .quantity(Pressure).above(0.0).max(1e8),
            "Scheme 4 model: absolute supply pressure, used only when the first sample does not find both chambers at one pressure (closed mode), which is then taken as the supply (> scheme4.model.p_exhaust)";
        pub supply_rate: f64 = 0.17e5 => "scheme4.model.k_supply" .quantity(PressureRate).range(0.0, 1e8),
            "Scheme 4 model: fall rate of the supply pressure (Table 4.2: 0.17 bar/s)";
        pub coulomb: f64 = 22.0 => "scheme4.model.F_C" .quantity(Force).range(0.0, 1e5),
            "Scheme 4 model: Coulomb friction (22 N; refined during transport when scheme4.identifyLoad)";
        pub viscous_first: f64 = 75.0 => "scheme4.model.C_FV" .quantity(ViscousDamping).range(0.0, 1e6),
            "Scheme 4 model: velocity friction before the first reversal (75 N s/m)";
        pub viscous: f64 = 375.0 => "scheme4.model.C_FV_reversed" .quantity(ViscousDamping).range(0.0, 1e6),
            "Scheme 4 model: velocity friction after the first reversal (375 N s/m)";
        pub pressure_friction: f64 = 30e-5 => "scheme4.model.C_FP" .quantity(Area).range(0.0, 1.0),
            "Scheme 4 model: pressure-difference friction coefficient (30e-5 m^2)";
        pub static_friction: f64 = 22.0 => "scheme4.model.F_static" .quantity(Force).range(0.0, 1e5),
            "Scheme 4 model: static (break-away) friction (22 N)";
    }
}

/// Specific gas constant of air, J/(kg K).
const GAS_CONSTANT: f64 = 287.0;
/// Width (in pressure ratio) of the linear flow band next to equal pressures.
const LINEAR_BAND: f64 = 1e-3;

/// State of the model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelState {
    pub x: f64,
    pub v: f64,
    pub p1: f64,
    pub p2: f64,
    /// Held by static friction.
    pub stuck: bool,
    /// A reversal of motion has happened (the higher velocity friction applies).
    pub reversed: bool,
    /// Direction of the last motion (+1, -1, 0 before any).
    pub last_dir: f64,
}

/// Effective valve states over time: `base` until the first change, then each change in
/// time order. Fixed capacity; changes beyond it are dropped (predictions never need more).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Schedule {
    pub base: Valves,
    changes: [(f64, Valves); Schedule::CAPACITY],
    len: usize,
}

impl Schedule {
    pub const CAPACITY: usize = 24;

    pub fn constant(base: Valves) -> Self {
        Schedule { base, changes: [(0.0, base); Schedule::CAPACITY], len: 0 }
    }

    /// Append a change at `t` (not before the last one).
    pub fn push(&mut self, t: f64, state: Valves) {
        if self.len < Schedule::CAPACITY {
            self.changes[self.len] = (t, state);
            self.len += 1;
        }
    }

    /// The state in effect at `t` (a change at exactly `t` is in effect).
    pub fn at(&self, t: f64) -> Valves {
        let mut s = self.base;
        for &(tc, v) in &self.changes[..self.len] {
            if tc <= t + TIME_EPS {
                s = v;
            } else {
                break;
            }
        }
        s
    }

    /// The first change strictly after `t`, or infinity.
    pub fn next_change_after(&self, t: f64) -> f64 {
        self.changes[..self.len].iter().map(|c| c.0).find(|&tc| tc > t + TIME_EPS).unwrap_or(f64::INFINITY)
    }
}

/// Times closer than this are the same instant (well below any sample period).
pub const TIME_EPS: f64 = 1e-9;

/// Constants derived once from [`ModelParams`]. An FMU state holds the parameters only
/// (the constants are derived again on restoring it, so they cannot disagree with them).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "ModelParams", into = "ModelParams")]
pub struct ActuatorModel {
    pub p: ModelParams,
    /// n R T, J/kg.
    n_rt: f64,
    /// The supply and the exhaust path of each valve.
    supply_orifice: Orifice,
    exhaust_orifice: Orifice,
}

impl From<ModelParams> for ActuatorModel {
    fn from(p: ModelParams) -> Self {
        ActuatorModel::new(p)
    }
}

impl From<ActuatorModel> for ModelParams {
    fn from(model: ActuatorModel) -> Self {
        model.p
    }
}

impl ActuatorModel {
    pub fn new(p: ModelParams) -> Self {
        let orifice = |area| Orifice::new(area, p.critical_ratio, LINEAR_BAND, GAS_CONSTANT, p.temperature);
        ActuatorModel {
            p,
            n_rt: p.polytropic * GAS_CONSTANT * p.temperature,
            supply_orifice: orifice(p.supply_area),
            exhaust_orifice: orifice(p.exhaust_area),
        }
    }

    /// Chamber volumes at `x`, m^3 (eqs 1-2, [`pneumatics::chamber::volumes`]).
    pub fn volumes(&self, x: f64) -> [f64; 2] {
        let p = &self.p;
        chamber::volumes(x, p.area, p.stroke, p.dead_volume1, p.dead_volume2)
    }

    /// The supply pressure `elapsed` after it was `supply0` (section 3.5.1).
    pub fn supply_after(&self, supply0: f64, elapsed: f64) -> f64 {
        supply::supply_pressure(supply0, self.p.supply_rate, self.p.exhaust_pressure, elapsed)
    }

    /// Mass flows into both chambers through their valves, kg/s.
    pub fn mass_flows(&self, p1: f64, p2: f64, valves: Valves, supply: f64) -> [f64; 2] {
        let pe = self.p.exhaust_pressure;
        let flow = |to_exhaust: bool, p: f64| {
            if to_exhaust {
                self.exhaust_orifice.mass_flow_into_chamber(pe, p)
            } else {
                self.supply_orifice.mass_flow_into_chamber(supply, p)
            }
        };
        [flow(valves.0, p1), flow(valves.1, p2)]
    }

    /// Pressure rates of both chambers due to the valve flows alone (piston at rest), Pa/s.
    pub fn flow_rates(&self, x: f64, p1: f64, p2: f64, valves: Valves, supply: f64) -> [f64; 2] {
        let vol = self.volumes(x);
        let m = self.mass_flows(p1, p2, valves, supply);
        [self.n_rt * m[0] / vol[0], self.n_rt * m[1] / vol[1]]
    }

    /// Break-away force at pressure difference `dp`, N.
    pub fn breakaway(&self, dp: f64) -> f64 {
        friction::breakaway(friction::static_part(self.p.static_friction, self.p.coulomb), self.p.pressure_friction, dp)
    }

    /// Largest |p1 - p2| a piston at rest withstands, Pa.
    pub fn holding_band(&self) -> f64 {
        let net = self.p.area - self.p.pressure_friction;
        if net > 0.0 {
            friction::static_part(self.p.static_friction, self.p.coulomb) / net
        } else {
            f64::INFINITY
        }
    }

    /// A state at rest is held if the drive is within the break-away force (or pushes into
    /// an end stop).
    pub fn holds(&self, s: &ModelState) -> bool {
        let dp = s.p1 - s.p2;
        let drive = self.p.area * dp;
        drive.abs() <= self.breakaway(dp) || (s.x <= 0.0 && drive < 0.0) || (s.x >= self.p.stroke && drive > 0.0)
    }

    /// (dx, dv, dp1, dp2). `balanced`: the vent's flows are replaced by their mean, the
    /// ideal of scheme 4's vent balancer (the flows no longer change p1 - p2).
    fn derivative(&self, s: &ModelState, valves: Valves, supply: f64, balanced: bool) -> [f64; 4] {
        let vol = self.volumes(s.x);
        let mut m = self.mass_flows(s.p1, s.p2, valves, supply);
        if balanced && valves == VENT {
            // the flows that give both chambers the mean of their flow pressure rates
            let mean = 0.5 * (m[0] / vol[0] + m[1] / vol[1]);
            m = [mean * vol[0], mean * vol[1]];
        }
        let v = if s.stuck { 0.0 } else { s.v };
        let n = self.p.polytropic;
        let dv_dt = chamber::volume_rates(v, self.p.area);
        let [dp1, dp2] = chamber::pressure_rates(n, self.n_rt, vol, [s.p1, s.p2], m, dv_dt);
        let a = if s.stuck {
            0.0
        } else {
            let dp = s.p1 - s.p2;
            let dir = if s.v != 0.0 { s.v.signum() } else { dp.signum() };
            let viscous = if s.reversed { self.p.viscous } else { self.p.viscous_first };
            let force = friction::sliding(dir, self.p.coulomb, self.p.pressure_friction, viscous, s.v, dp);
            (self.p.area * dp - force) / self.p.mass
        };
        [v, a, dp1, dp2]
    }

    /// Advance `s` by `h` with the valves held.
    pub fn step(&self, s: &mut ModelState, valves: Valves, supply: f64, h: f64, balanced: bool) {
        if s.stuck && !self.holds(s) {
            s.stuck = false;
            s.v = 0.0;
            let dir = (s.p1 - s.p2).signum();
            if s.last_dir != 0.0 && dir != s.last_dir {
                s.reversed = true;
            }
            s.last_dir = dir;
        } else if !s.stuck && s.v == 0.0 && self.holds(s) {
            s.stuck = true;
        }
        let k1 = self.derivative(s, valves, supply, balanced);
        let mut mid = *s;
        mid.x += h * k1[0];
        mid.v += h * k1[1];
        mid.p1 += h * k1[2];
        mid.p2 += h * k1[3];
        let k2 = self.derivative(&mid, valves, supply, balanced);
        let v_new = s.v + 0.5 * h * (k1[1] + k2[1]);
        s.p1 = (s.p1 + 0.5 * h * (k1[2] + k2[2])).max(1.0);
        s.p2 = (s.p2 + 0.5 * h * (k1[3] + k2[3])).max(1.0);
        if !s.stuck && s.v != 0.0 && v_new * s.v < 0.0 {
            // The motion stops inside the step: place the stop, then stick or reverse.
            let fraction = s.v / (s.v - v_new);
            s.x += 0.5 * fraction * h * s.v;
            s.last_dir = s.v.signum();
            s.v = 0.0;
            s.stuck = self.holds(s);
            if !s.stuck {
                s.reversed = true;
                s.last_dir = -s.last_dir;
            }
        } else {
            if !s.stuck && s.v == 0.0 {
                s.last_dir = v_new.signum();
            }
            s.x += 0.5 * h * (k1[0] + k2[0]);
            s.v = if s.stuck { 0.0 } else { v_new };
        }
        if s.x <= 0.0 {
            s.x = 0.0;
            if s.v < 0.0 {
                s.v = 0.0;
                s.stuck = true;
            }
        } else if s.x >= self.p.stroke {
            s.x = self.p.stroke;
            if s.v > 0.0 {
                s.v = 0.0;
                s.stuck = true;
            }
        }
    }

    /// Integrate from `t0` to `t1` along `schedule`, with the supply at `supply0` at `t0`.
    /// The vent is ideally balanced from `balanced_from` on.
    pub fn simulate(
        &self,
        s: &mut ModelState,
        schedule: &Schedule,
        t0: f64,
        t1: f64,
        supply0: f64,
        balanced_from: f64,
    ) {
        let mut t = t0;
        while t < t1 - TIME_EPS {
            let next = schedule.next_change_after(t).min(t1);
            let h = MODEL_STEP.min(next - t);
            let supply = self.supply_after(supply0, t - t0);
            self.step(s, schedule.at(t), supply, h, t >= balanced_from - TIME_EPS);
            t += h;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_rest(p: f64) -> ModelState {
        ModelState { x: 0.15, v: 0.0, p1: p, p2: p, stuck: true, reversed: false, last_dir: 0.0 }
    }

    #[test]
    fn vent_drains_toward_exhaust_and_supply_fills_toward_supply() {
        let m = ActuatorModel::new(ModelParams::default());
        let mut s = at_rest(4e5);
        m.simulate(&mut s, &Schedule::constant(VENT), 0.0, 2.0, 6.5e5, f64::INFINITY);
        assert!(s.p1 < 1.05e5 && s.p2 < 1.05e5, "{s:?}");
        let mut s = at_rest(4e5);
        let sup = ModelParams { supply_rate: 0.0, ..ModelParams::default() };
        ActuatorModel::new(sup).simulate(&mut s, &Schedule::constant((false, false)), 0.0, 3.0, 6.5e5, f64::INFINITY);
        assert!((s.p1 - 6.5e5).abs() < 2e3 && (s.p2 - 6.5e5).abs() < 2e3, "{s:?}");
    }

    #[test]
    fn symmetric_vent_at_mid_stroke_holds_and_balanced_vent_holds_anywhere() {
        let m = ActuatorModel::new(ModelParams::default());
        // mid-stroke: equal volumes, the vent keeps p1 = p2 and the piston stays put
        let mut s = at_rest(4e5);
        m.simulate(&mut s, &Schedule::constant(VENT), 0.0, 0.5, 6.5e5, f64::INFINITY);
        assert!(s.stuck && (s.x - 0.15).abs() < 1e-12);
        // near the end: the small chamber drains faster and the piston is pushed away...
        let mut s = ModelState { x: 0.25, ..at_rest(4e5) };
        m.simulate(&mut s, &Schedule::constant(VENT), 0.0, 0.5, 6.5e5, f64::INFINITY);
        assert!((s.x - 0.25).abs() > 1e-3, "{s:?}");
        // ...unless the vent is balanced
        let mut s = ModelState { x: 0.25, ..at_rest(4e5) };
        m.simulate(&mut s, &Schedule::constant(VENT), 0.0, 0.5, 6.5e5, 0.0);
        assert!(s.stuck && (s.x - 0.25).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn thrust_accelerates_and_reverse_thrust_stops() {
        let m = ActuatorModel::new(ModelParams::default());
        let mut s = ModelState { x: 0.03, p1: 6.5e5, p2: 6.5e5, ..at_rest(6.5e5) };
        m.simulate(&mut s, &Schedule::constant(thrust(1.0)), 0.0, 0.3, 6.5e5, f64::INFINITY);
        assert!(s.v > 0.1 && s.x > 0.04, "{s:?}");
        let x_brake = s.x;
        let mut sched = Schedule::constant(thrust(-1.0));
        sched.push(1.0, VENT);
        let mut t = 0.0;
        while s.v > 0.0 && t < 0.5 {
            m.simulate(&mut s, &sched, t, t + 1e-3, 6.5e5, f64::INFINITY);
            t += 1e-3;
        }
        assert!(s.v <= 0.0 && s.x > x_brake && s.x < x_brake + 0.03, "{s:?}");
    }
}
