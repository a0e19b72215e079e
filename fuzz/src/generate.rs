//! Valid-state generation for the state targets: FMU states that the restore checks
//! accept, made by the FMU itself from the fuzzer's choices, so most executions get past
//! fmi2DeSerializeFMUstate into the model.
//!
//! A state the checks accept must be one the FMU could have captured (its derivative
//! cache is exactly the right-hand side at its own state, its delay lines, friction latch,
//! sample clock, mode and scheme-4 planner fit each other and the time), so a generated
//! state is never edited byte by byte: it is the state an instance reaches when it is
//!
//! * **evolved**: the input's state (or, when the FMU refuses it, a real state of the
//!   pool) restored into an instance and stepped 1 to 48 times, in closed loop with a
//!   surrogate counterpart ([`Feedback`]) and with inputs and tunable parameters moved
//!   now and then to values within their declared ranges (the ends included), at
//!   communication steps between 0.1 and 20 ms;
//! * **reparameterized**: a new instance with one to four parameters moved within their
//!   declared ranges (another scheme, a brake, a drained supply, other delays...), then
//!   run in closed loop for up to 150 steps (parameters that do not fit together are
//!   refused at initialization: a pool state is evolved instead);
//! * **taken from the pool** (also when a run fails): the real states captured along closed-loop runs of every
//!   case of the FMU ([`Explore::cases`]: schemes 1 to 4, the brake cases) at start-up.
//!
//! Those are 11 of 16 mutations; the rest break invariants on purpose: 2 of 16 are the
//! field-aware edits of [`crate::state::mutate_fields`], 3 of 16 libFuzzer's byte-level
//! ones. All randomness comes from libFuzzer's seed and the input's bytes.
//!
//! Every generated state is first deserialized back by the instance that captured it: a
//! state the FMU captured after legal calls and then refuses is a finding (a failed
//! round trip), counted and named by [`self_refusals`] (printed at exit with the
//! target's counts) and not handed to the fuzzer.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

use fmu::ffi::fmi2Status;
use fmu::model_description::{Causality, Value, ValueType, Variability};
use fmu::State;
use fmu_testing::hostile::{payload, reseal};
use fmu_testing::{Harness, Instance};

static SELF_REFUSED: AtomicU64 = AtomicU64::new(0);
static FIRST_SELF_REFUSAL: OnceLock<String> = OnceLock::new();

/// How many generated states the FMU refused to deserialize right after capturing them,
/// and the first refusal's message with the parameters it had changed.
pub fn self_refusals() -> (u64, Option<&'static String>) {
    (SELF_REFUSED.load(Ordering::Relaxed), FIRST_SELF_REFUSAL.get())
}

/// A small xorshift generator: the mutator's randomness, seeded from libFuzzer.
pub struct Rng(u64);

impl Rng {
    /// Every bit of `seed` reaches every bit of the state (splitmix64's finalizer): a
    /// plain multiplication would leave the low bits, which choose the mutation, to the
    /// seed's low bits alone.
    pub fn new(seed: u64) -> Self {
        let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        Rng((z ^ (z >> 31)) | 1)
    }

    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// In `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// In `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// True with probability 1/n.
    pub fn one_in(&mut self, n: usize) -> bool {
        self.below(n) == 0
    }
}

/// Sets the inputs of an initialized instance for its next step from a surrogate of the
/// other FMU that reads this one's variables (closed loop); `h` is the step about to be
/// taken, `run` a number fixed for the whole run (the surrogate's target, its gains).
pub type Feedback = fn(&Instance, h: f64, run: u64);

/// What the generator needs to know of one FMU besides its variable table.
pub struct Explore {
    pub feedback: Feedback,
    /// Parameter sets of the closed-loop runs whose states form the pool and the seeds.
    pub cases: fn() -> Vec<Vec<(u32, Value)>>,
}

/// A variable the generator moves within its declared range.
struct Knob {
    vr: u32,
    ty: ValueType,
    lo: Option<f64>,
    hi: Option<f64>,
    start: Option<Value>,
}

impl Knob {
    fn of(v: &fmu::model_description::Variable) -> Knob {
        Knob { vr: v.value_reference, ty: v.value_type, lo: v.range.min(), hi: v.range.max(), start: v.start.clone() }
    }

    /// A value within the declared range: an end, uniform between bounded ends, or the
    /// start (or `around`) scaled by up to a factor of 10 either way.
    fn draw(&self, r: &mut Rng, around: Option<f64>) -> Option<Value> {
        let start = match &self.start {
            Some(Value::Real(x)) => Some(*x),
            Some(Value::Integer(i)) => Some(f64::from(*i)),
            _ => None,
        };
        let base = around.or(start).unwrap_or(0.0);
        let x = match (r.below(6), self.lo, self.hi) {
            (0, Some(lo), _) => lo,
            (1, _, Some(hi)) => hi,
            (2 | 3, Some(lo), Some(hi)) => lo + (hi - lo) * r.unit(),
            (4, _, _) if base != 0.0 => base * 10f64.powf(2.0 * r.unit() - 1.0),
            _ => base + (r.unit() - 0.5) * 0.2 * base.abs().max(1e-3),
        };
        let x = x.clamp(self.lo.unwrap_or(f64::MIN), self.hi.unwrap_or(f64::MAX));
        match self.ty {
            ValueType::Real => Some(Value::Real(x)),
            ValueType::Integer => Some(Value::Integer(x.round() as i32)),
            ValueType::Boolean => Some(Value::Boolean(r.one_in(2))),
            _ => None,
        }
    }

    fn set(&self, i: &Instance, r: &mut Rng) {
        let around = (self.ty == ValueType::Real).then(|| i.get_real(self.vr)).filter(|g| g.0 == fmi2Status::fmi2OK);
        if let Some(v) = self.draw(r, around.map(|g| g.1)) {
            // Refused values (a setter's own checks) leave the instance as it was.
            let _ = i.set_value(self.vr, &v);
        }
    }
}

pub struct Generator {
    h: &'static Harness,
    template: Vec<u8>,
    feedback: Feedback,
    /// Payloads of real states in StepComplete, captured along the closed-loop runs.
    pool: Vec<Vec<u8>>,
    /// Inputs and tunable parameters: settable in StepComplete.
    live: Vec<Knob>,
    /// Every parameter: settable before initialization.
    parameters: Vec<Knob>,
}

/// Communication steps of the generator's runs.
const STEP_SIZES: [f64; 6] = [1e-3, 1e-3, 1e-3, 1e-4, 5e-3, 2e-2];

impl Generator {
    pub fn new(h: &'static Harness, template: Vec<u8>, explore: &Explore) -> Self {
        let info = h.info();
        let settable = |v: &&fmu::model_description::Variable| v.value_type != ValueType::String;
        let live = info
            .variables
            .iter()
            .filter(settable)
            .filter(|v| v.causality == Causality::Input || v.variability == Variability::Tunable)
            .map(Knob::of)
            .collect();
        let parameters = info
            .variables
            .iter()
            .filter(settable)
            .filter(|v| v.causality == Causality::Parameter)
            .map(Knob::of)
            .collect();
        let mut g = Generator { h, template, feedback: explore.feedback, pool: vec![], live, parameters };
        for (k, case) in (explore.cases)().iter().enumerate() {
            let states = g.closed_loop(case, 300, 25, k as u64);
            g.pool.extend(states.into_iter().map(|s| payload(&s)));
        }
        h.host.take();
        assert!(!g.pool.is_empty(), "no closed-loop state captured");
        g
    }

    /// Serialized states (whole buffers) of a closed-loop run with `parameters`: `steps`
    /// steps of 1 ms, a state every `every` steps, the initialized one first.
    pub fn closed_loop(&self, parameters: &[(u32, Value)], steps: usize, every: usize, run: u64) -> Vec<Vec<u8>> {
        let i = self.h.instantiate("closed-loop");
        i.init(0.0, parameters);
        let mut out = vec![capture(&i)];
        for k in 0..steps {
            (self.feedback)(&i, 1e-3, run);
            let status = i.do_step(i.last_successful_time(), 1e-3);
            assert_eq!(status, fmi2Status::fmi2OK, "closed loop step {k}: {:?}", self.h.host.take());
            if (k + 1) % every == 0 {
                out.push(capture(&i));
            }
        }
        self.h.host.take();
        out
    }

    /// A new payload of a state the FMU captured after a generated run (or, when the
    /// runs fail, of a pool state).
    pub fn generate(&self, payload_in: &[u8], r: &mut Rng) -> Vec<u8> {
        // A run that fails (a step refused or failed, parameters refused at
        // initialization) falls back to a pool state evolved, then to a pool state as is.
        let out = match r.below(11) {
            0..=7 => self.evolve(payload_in, r),
            8..=9 => self.reparameterize(r),
            _ => None,
        }
        .or_else(|| self.evolve(&[], r))
        .unwrap_or_else(|| self.pool[r.below(self.pool.len())].clone());
        self.h.host.take();
        out
    }

    /// Restores `payload_in` (a pool state if it is refused or not in StepComplete) into
    /// an instance and steps it from there.
    fn evolve(&self, payload_in: &[u8], r: &mut Rng) -> Option<Vec<u8>> {
        let i = self.h.initialized("generate", 0.0);
        let restored = |p: &[u8]| match i.deserialize(&reseal(&self.template, p)) {
            Ok(mut s) => {
                let ok = i.set_fmu_state(s) == fmi2Status::fmi2OK && i.state() == Some(State::StepComplete);
                i.free_fmu_state(&mut s);
                ok
            }
            Err(_) => false,
        };
        if !restored(payload_in) && !restored(&self.pool[r.below(self.pool.len())]) {
            return None;
        }
        self.run(&i, 1 + r.below(48), r).filter(|p| self.restores(&i, p, "restored state evolved"))
    }

    /// Whether `i`, which captured `payload`, deserializes it again; counts a refusal.
    fn restores(&self, i: &Instance, payload: &[u8], how: &str) -> bool {
        self.h.host.take();
        match i.deserialize(&reseal(&self.template, payload)) {
            Ok(mut s) => {
                i.free_fmu_state(&mut s);
                true
            }
            Err(_) => {
                SELF_REFUSED.fetch_add(1, Ordering::Relaxed);
                let why = self.h.host.take().iter().find(|l| l.is_error()).map(|l| l.message.clone());
                let _ = FIRST_SELF_REFUSAL.set(format!("{} (generated by:{how})", why.unwrap_or_default()));
                false
            }
        }
    }

    /// A new instance with one to four parameters moved, initialized and run.
    fn reparameterize(&self, r: &mut Rng) -> Option<Vec<u8>> {
        let i = self.h.instantiate("generate");
        let mut changed = String::new();
        for _ in 0..1 + r.below(4) {
            let knob = &self.parameters[r.below(self.parameters.len())];
            if let Some(v) = knob.draw(r, None) {
                if i.set_value(knob.vr, &v) == fmi2Status::fmi2OK {
                    let name = self.h.info().variable(knob.vr).map_or("?", |v| v.name.as_str());
                    changed += &format!(" {name} = {v:?};");
                }
            }
        }
        let ready = i.setup(0.0, None) == fmi2Status::fmi2OK
            && i.enter() == fmi2Status::fmi2OK
            && i.exit() == fmi2Status::fmi2OK;
        if !ready {
            return None;
        }
        self.run(&i, r.below(151), r).filter(|p| self.restores(&i, p, &changed))
    }

    /// `steps` steps in closed loop, an input or tunable parameter moved now and then;
    /// the state after them (None if a step fails).
    fn run(&self, i: &Instance, steps: usize, r: &mut Rng) -> Option<Vec<u8>> {
        let run = r.next();
        let h = STEP_SIZES[r.below(STEP_SIZES.len())];
        for _ in 0..steps {
            (self.feedback)(i, h, run);
            if r.one_in(8) {
                self.live[r.below(self.live.len())].set(i, r);
            }
            // A warning (a step longer than the controller's safe one) still completes it.
            let status = i.do_step(i.last_successful_time(), h);
            if !matches!(status, fmi2Status::fmi2OK | fmi2Status::fmi2Warning) || i.state() != Some(State::StepComplete)
            {
                return None;
            }
        }
        Some(payload(&capture(i)))
    }
}

/// The serialized current state of `i`.
pub fn capture(i: &Instance) -> Vec<u8> {
    let mut s = i.get_fmu_state();
    let bytes = i.serialize(s);
    i.free_fmu_state(&mut s);
    bytes
}

impl Generator {
    /// Of `n` states generated from the pool, how many a fresh instance restores into
    /// StepComplete, and the first refusal.
    pub fn acceptance(&self, n: usize) -> (usize, Option<String>) {
        let (mut accepted, mut refusal) = (0, None);
        for k in 0..n {
            let mut r = Rng::new(k as u64);
            let start = self.pool[r.below(self.pool.len())].clone();
            let p = self.generate(&start, &mut r);
            let i = self.h.initialized("check", 0.0);
            if let Ok(mut s) = i.deserialize(&reseal(&self.template, &p)) {
                if i.set_fmu_state(s) == fmi2Status::fmi2OK && i.state() == Some(State::StepComplete) {
                    accepted += 1;
                }
                i.free_fmu_state(&mut s);
            } else if refusal.is_none() {
                refusal = self.h.host.take().iter().find(|l| l.is_error()).map(|l| l.message.clone());
            }
        }
        self.h.host.take();
        (accepted, refusal)
    }
}

#[cfg(test)]
mod tests {
    use super::Rng;

    /// The mutator's first draw from seeds that differ only in their high bits (as
    /// libFuzzer's seed does in `StateTarget::mutate`) is spread over its range.
    #[test]
    fn high_seed_bits_choose_the_mutation() {
        let mut counts = [0usize; 16];
        for seed in 0..1600u64 {
            counts[Rng::new(seed << 32 ^ 0x1234).below(16)] += 1;
        }
        assert!(counts.iter().all(|&c| (60..=140).contains(&c)), "{counts:?}");
    }
}
