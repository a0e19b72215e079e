//! The right-hand side of the plant's equations (chapter 3): the parameters and what is
//! computed from them alone ([`Model`]), the discrete state the equations read
//! ([`Discrete`]), and the derivatives at one state ([`Model::evaluate`]).
//!
//! The right-hand side is a function of (t, y, [`Discrete`]) for a given [`Model`]:
//! [`Model`] holds no discrete state, so [`Model::evaluate`] can only read what the
//! caller passes in a [`Discrete`]. That is what makes the integrator's reuse of an
//! already evaluated derivative (FSAL) safe: its cache is keyed on the whole [`Discrete`],
//! and a discrete quantity the equations need can only be added there.

use serde::{Deserialize, Serialize};

use super::friction::{FrictionCoefficients, SlidingFriction};
use super::integrator::ExactF64;
use super::valve::Orifice;
use super::{chamber, load, supply, Motion, PlantParams, N_STATES, P1, P2, V, X};

/// Every discrete quantity the right-hand side reads.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Discrete {
    /// Valve positions in effect, true = chamber to exhaust.
    pub valves: [bool; 2],
    pub motion: Motion,
    /// The C_FV latch: the motion has reversed at least once (section 3.6.1).
    pub reversed: bool,
    /// Time of the latest reversal of motion (the relaxing C_FV reads it).
    pub reversal_time: ExactF64,
    /// External force on the load, N, positive toward +x.
    pub external_force: ExactF64,
}

/// The parameters, the start time and the constants computed from them. In an FMU state
/// only the parameters and the start time are stored; the constants are recomputed when
/// the state is read back, bitwise the same.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "ModelSpec", into = "ModelSpec")]
pub(super) struct Model {
    pub params: PlantParams,
    pub start_time: f64,
    pub k: Constants,
}

/// What is serialized of a [`Model`].
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ModelSpec {
    params: PlantParams,
    start_time: f64,
}

impl From<ModelSpec> for Model {
    fn from(spec: ModelSpec) -> Model {
        Model::new(spec.params, spec.start_time)
    }
}

impl From<Model> for ModelSpec {
    fn from(model: Model) -> ModelSpec {
        ModelSpec { params: model.params, start_time: model.start_time }
    }
}

/// Parameter-only constants of the right-hand side, computed once.
#[derive(Clone, Copy, Debug)]
pub(super) struct Constants {
    pub friction: FrictionCoefficients,
    pub sliding: SlidingFriction,
    pub supply_orifice: Orifice,
    pub exhaust_orifice: Orifice,
    /// n R T, J/kg.
    pub n_rt: f64,
    /// Absolute time of the supply clamp kink, or infinity.
    pub supply_clamp_time: f64,
    pub error_scale: [f64; N_STATES],
}

impl Constants {
    fn new(p: &PlantParams, start_time: f64) -> Self {
        let friction = FrictionCoefficients {
            coulomb: p.coulomb_friction,
            viscous: p.viscous_friction,
            viscous_reversed: p.viscous_friction_reversed,
            acceleration: p.acceleration_friction,
            pressure: p.pressure_friction,
            static_friction: p.static_friction,
            brake_coulomb: p.brake_coulomb,
            brake_static: p.brake_static,
            brake_viscous: p.brake_viscous,
            viscous_decay_rate: p.viscous_decay_rate,
        };
        let (valve, gas) = (&p.valve, &p.gas);
        let orifice =
            |area| Orifice::new(area, valve.critical_ratio, valve.laminar_band, gas.gas_constant, gas.temperature);
        let supply_clamp_time =
            supply::clamp_elapsed_time(p.supply_pressure, p.supply_pressure_rate, p.exhaust_pressure)
                .map_or(f64::INFINITY, |dt| start_time + dt);
        let p_ref = p.supply_pressure.max(p.p1_initial).max(p.p2_initial).max(p.exhaust_pressure);
        let v_total = p.dead_volume1 + p.dead_volume2 + p.piston_area * p.stroke;
        let m_ref = chamber::gas_mass(p_ref, v_total, gas.gas_constant, gas.temperature);
        Constants {
            friction,
            sliding: SlidingFriction::new(&friction, p.mass),
            supply_orifice: orifice(valve.supply_area),
            exhaust_orifice: orifice(valve.exhaust_area),
            n_rt: gas.polytropic * gas.gas_constant * gas.temperature,
            supply_clamp_time,
            error_scale: [p.stroke, 1.0, p_ref, p_ref, m_ref, m_ref],
        }
    }
}

/// Derived quantities at one state.
#[derive(Clone, Copy, Debug)]
pub(super) struct Eval {
    pub supply_p: f64,
    pub mdot: [f64; 2],
    pub a: f64,
    pub friction: f64,
    pub deriv: [f64; N_STATES],
}

impl Model {
    pub fn new(params: PlantParams, start_time: f64) -> Model {
        let k = Constants::new(&params, start_time);
        Model { params, start_time, k }
    }

    /// The falling supply pressure at absolute time `t` (section 3.5.1).
    pub fn supply_pressure(&self, t: f64) -> f64 {
        let p = &self.params;
        supply::supply_pressure(p.supply_pressure, p.supply_pressure_rate, p.exhaust_pressure, t - self.start_time)
    }

    /// A (p1 - p2) + F_ext (eq 12).
    pub fn drive(&self, y: &[f64; N_STATES], external_force: f64) -> f64 {
        load::drive_force(self.params.piston_area, y[P1].max(0.0), y[P2].max(0.0), external_force)
    }

    /// Break-away force at `y` (friction of actuator, load and brake at rest).
    pub fn breakaway(&self, y: &[f64; N_STATES]) -> f64 {
        self.k.friction.breakaway(y[P1].max(0.0) - y[P2].max(0.0))
    }

    /// Velocity, acceleration and friction force at (t, `y`) in the mode of `d`.
    #[inline]
    pub fn mechanics(&self, d: &Discrete, t: f64, y: &[f64; N_STATES]) -> (f64, f64, f64) {
        let drive = self.drive(y, d.external_force.0);
        match d.motion {
            Motion::Stuck => {
                // Static friction balances the drive, except the part an end stop takes.
                let x = y[X];
                let into_stop = (x <= 0.0 && drive < 0.0) || (x >= self.params.stroke && drive > 0.0);
                (0.0, 0.0, if into_stop { 0.0 } else { drive })
            }
            Motion::Sliding { dir } => {
                let (p1, p2) = (y[P1].max(0.0), y[P2].max(0.0));
                let sliding = &self.k.sliding;
                let (a, fr) = if sliding.decays() {
                    let viscous = sliding.relaxed_viscous(d.reversed, t - d.reversal_time.0);
                    sliding.sliding_with_viscous(viscous, drive, dir, y[V], p1 - p2)
                } else {
                    sliding.sliding(d.reversed, drive, dir, y[V], p1 - p2)
                };
                (y[V], a, fr)
            }
        }
    }

    /// dy/dt at (t, y) with the discrete state `d`: valve flows (eqs 10-11), mechanics
    /// (eqs 12, 16) and chamber pressures (eqs 1-7).
    ///
    /// Inlined into every stage: returned through memory, the 11 fields cost a
    /// store-forwarding stall per stage that is larger than the call itself.
    #[inline(always)]
    pub fn evaluate(&self, d: &Discrete, t: f64, y: &[f64; N_STATES]) -> Eval {
        let p = &self.params;
        let supply_p = self.supply_pressure(t);
        let (p1, p2) = (y[P1].max(0.0), y[P2].max(0.0));
        let flow = |to_exhaust: bool, p_ch: f64| {
            if to_exhaust {
                self.k.exhaust_orifice.mass_flow_into_chamber(p.exhaust_pressure, p_ch)
            } else {
                self.k.supply_orifice.mass_flow_into_chamber(supply_p, p_ch)
            }
        };
        let mdot = [flow(d.valves[0], p1), flow(d.valves[1], p2)];
        let (v, a, friction) = self.mechanics(d, t, y);
        let volume = chamber::volumes(y[X], p.piston_area, p.stroke, p.dead_volume1, p.dead_volume2);
        let dv_dt = chamber::volume_rates(v, p.piston_area);
        let [rate1, rate2] = chamber::pressure_rates(p.gas.polytropic, self.k.n_rt, volume, [p1, p2], mdot, dv_dt);
        let deriv = [v, a, rate1, rate2, mdot[0], mdot[1]];
        Eval { supply_p, mdot, a, friction, deriv }
    }
}
