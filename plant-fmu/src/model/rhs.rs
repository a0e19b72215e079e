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

use super::brake::{Brake, BrakeMaterial, Contact, Rest};
use super::friction::{FrictionCoefficients, SlidingFriction};
use super::integrator::ExactF64;
use super::{chamber, load, Motion, PlantParams, N_STATES, P1, P2, V, X};
use pneumatics::orifice::Orifice;
use pneumatics::supply;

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
    /// The brake's contact: holding (where it is anchored) or slipping (from which peak).
    pub brake: Contact,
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
    /// The actuator's friction with the brake's rigid Coulomb part.
    pub friction: FrictionCoefficients,
    /// Sliding friction of actuator and slipping brake (its F_C and C_V).
    pub sliding: SlidingFriction,
    /// Sliding friction of the actuator alone, beside blocks that hold the rod elastically.
    pub actuator: SlidingFriction,
    pub brake: Brake,
    /// Does the brake slide other than as rigid Coulomb friction in the actuator's equation
    /// (compliant blocks, a Stribeck curve or a logarithmic strengthening)?
    pub brake_structured: bool,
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
        let brake = Brake::new(
            p.brake_coulomb,
            &BrakeMaterial {
                static_ratio: p.brake_static_ratio,
                dwell_time: p.brake_dwell_time,
                stribeck_velocity: p.brake_stribeck_velocity,
                viscous_velocity: p.brake_viscous_velocity,
                strengthening_velocity: p.brake_strengthening_velocity,
                presliding_length: p.brake_presliding_length,
                damping_time: p.brake_damping_time,
            },
        );
        let friction = FrictionCoefficients {
            coulomb: p.coulomb_friction,
            viscous: p.viscous_friction,
            viscous_reversed: p.viscous_friction_reversed,
            acceleration: p.acceleration_friction,
            pressure: p.pressure_friction,
            static_friction: p.static_friction,
            brake_coulomb: brake.coulomb,
            brake_static: brake.static_force,
            brake_viscous: brake.viscous,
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
        let actuator_alone =
            FrictionCoefficients { brake_coulomb: 0.0, brake_static: 0.0, brake_viscous: 0.0, ..friction };
        Constants {
            friction,
            sliding: SlidingFriction::new(&friction, p.mass),
            actuator: SlidingFriction::new(&actuator_alone, p.mass),
            brake_structured: brake.compliant() || brake.stribeck() || brake.log_strengthens(),
            brake,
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

    /// At rest at (t, `y`) with the brake's contact `contact`, held since `rest`: the drive
    /// the static friction must hold (less the force of blocks that hold the rod elastically)
    /// and the break-away force (actuator and load, and a rigid brake's static force after
    /// its time at rest).
    #[inline(always)]
    pub fn at_rest(
        &self,
        contact: &Contact,
        rest: &Rest,
        t: f64,
        y: &[f64; N_STATES],
        external_force: f64,
    ) -> (f64, f64) {
        let drive = self.drive(y, external_force);
        let dp = y[P1].max(0.0) - y[P2].max(0.0);
        let (brake, friction) = (&self.k.brake, &self.k.friction);
        match *contact {
            Contact::Holding { anchor } if brake.compliant() => {
                (drive - brake.spring_force(y[X] - anchor), friction.breakaway_with(0.0, dp))
            }
            _ if brake.ages() => (drive, friction.breakaway_with(rest.breakaway(brake, t), dp)),
            _ => (drive, friction.breakaway(dp)),
        }
    }

    /// Velocity, acceleration and friction force at (t, `y`) in the mode of `d`.
    #[inline(always)]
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
                let (v, dp) = (y[V], y[P1].max(0.0) - y[P2].max(0.0));
                let (a, fr) = if self.k.brake_structured {
                    self.structured_brake_sliding(d, t, y, drive, dir, dp)
                } else {
                    self.sliding(&self.k.sliding, d, t, drive, dir, v, dp)
                };
                (v, a, fr)
            }
        }
    }

    /// [`Model::mechanics`] while sliding beside a brake that is more than rigid Coulomb
    /// friction. Its force is taken off the drive, so the closed form of the acceleration
    /// friction (friction.rs) holds as it is. Out of line: the common cases stay short.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn structured_brake_sliding(
        &self,
        d: &Discrete,
        t: f64,
        y: &[f64; N_STATES],
        drive: f64,
        dir: i8,
        dp: f64,
    ) -> (f64, f64) {
        let (brake, v) = (&self.k.brake, y[V]);
        let (sliding, f_b) = match d.brake {
            Contact::Holding { anchor } if brake.compliant() => {
                (&self.k.actuator, brake.elastic_force(y[X] - anchor, v))
            }
            Contact::Slipping { peak } => (&self.k.sliding, f64::from(dir) * brake.sliding_excess(peak, v.abs())),
            // rigid blocks hold the rod only while the piston is stuck
            Contact::Holding { .. } => (&self.k.sliding, 0.0),
        };
        let (a, fr) = self.sliding(sliding, d, t, drive - f_b, dir, v, dp);
        (a, fr + f_b)
    }

    /// Acceleration and friction while sliding with the friction `sliding` (eq 16, the C_FV
    /// latch or its relaxation).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn sliding(
        &self,
        sliding: &SlidingFriction,
        d: &Discrete,
        t: f64,
        drive: f64,
        dir: i8,
        v: f64,
        dp: f64,
    ) -> (f64, f64) {
        if sliding.decays() {
            let viscous = sliding.relaxed_viscous(d.reversed, t - d.reversal_time.0);
            sliding.sliding_with_viscous(viscous, drive, dir, v, dp)
        } else {
            sliding.sliding(d.reversed, drive, dir, v, dp)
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
