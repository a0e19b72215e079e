//! The small model both layer tests drive (FMI 2.0 in layer.rs, FMI 3.0 in layer3.rs): an
//! integrator with a panic and a failure on demand, a warning for long steps, a tunable
//! parameter with a rule across parameters, and one variable of each type.
#![allow(dead_code)]

use fmu::model_description::{variables, DefaultExperiment};
use fmu::{About, FmuModel, Log};
use serde::{Deserialize, Serialize};

variables! {
    #[derive(Clone, Debug)]
    pub struct ToyInputs as inputs {
        u: f64 = 1.0 => "u", "input u";
    }
}

variables! {
    #[derive(Clone, Debug)]
    pub struct ToyOutputs as outputs {
        y: f64 => "y", "output y = integral of k u";
        steps: i32 => "steps" .discrete(), "number of steps taken";
        positive: bool => "positive" .discrete(), "y > 0";
        version: i32 = 1 => "toy.version" .constant(), "a constant";
    }
}

variables! {
    #[derive(Clone, Debug)]
    pub struct ToyParameters as parameters {
        gain: f64 = 2.0 => "gain" .range(0.0, 10.0).quantity(Ratio), "gain k";
        panic_at: f64 = -1.0 => "panicAt", "panic when a step starts at or after this time (< 0: never)";
        fail_at: f64 = -1.0 => "failAt", "fail when a step starts at or after this time (< 0: never)";
        label: String = "toy".into() => "label", "a string parameter";
        count: i32 = 3 => "count" .range(0.0, 10.0), "an integer parameter";
        flag: bool = false => "flag", "a boolean parameter";
        rate: f64 = 1.0 => "rate" .tunable().range(0.0, 10.0),
            "a tunable factor on y's rate; rate * count <= 20 (a rule across parameters)";
        warn_step: f64 = 1.0 => "warnStep", "a step longer than this logs a warning";
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Toy {
    gain: f64,
    rate: f64,
    warn_step: f64,
    panic_at: f64,
    fail_at: f64,
    y: f64,
    steps: i32,
}

impl FmuModel for Toy {
    const ABOUT: About = About {
        model_name: "Toy",
        model_identifier: "Toy",
        description: "integrator used to test the export layer",
        version: "1",
        publisher: fmu::model_description::PROJECT,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 },
        documentation: &[],
    };
    type Inputs = ToyInputs;
    type Outputs = ToyOutputs;
    type Parameters = ToyParameters;

    fn initialize(p: ToyParameters, _inputs: &ToyInputs, _start: f64, _log: &Log) -> Result<Self, String> {
        if p.count == 7 {
            return Err("count = 7: allowed range [0, 10] without 7".into());
        }
        check_rate(&p)?;
        Ok(Toy {
            gain: p.gain,
            rate: p.rate,
            warn_step: p.warn_step,
            panic_at: p.panic_at,
            fail_at: p.fail_at,
            y: 0.0,
            steps: 0,
        })
    }

    fn retune(&mut self, p: ToyParameters, _log: &Log) -> Result<(), String> {
        check_rate(&p)?;
        self.rate = p.rate;
        Ok(())
    }

    fn outputs(&self) -> ToyOutputs {
        ToyOutputs { y: self.y, steps: self.steps, positive: self.y > 0.0, version: 1 }
    }

    fn do_step(&mut self, inputs: &ToyInputs, t: f64, h: f64, log: &Log) -> Result<(), fmu::StepError> {
        if self.panic_at >= 0.0 && t >= self.panic_at {
            panic!("deliberate panic at t = {t}");
        }
        if self.fail_at >= 0.0 && t >= self.fail_at {
            return Err(format!("deliberate failure at t = {t}").into());
        }
        self.y += self.gain * self.rate * inputs.u * h;
        self.steps += 1;
        log.event("stepped");
        if h > self.warn_step {
            log.warning("step longer than warnStep");
        }
        Ok(())
    }

    fn check_restored(&self, _time: f64) -> Result<(), String> {
        if !(0.0..=10.0).contains(&self.gain) || !self.y.is_finite() || self.steps < 0 {
            return Err(format!("gain {} in [0, 10], y {} finite, steps {} >= 0", self.gain, self.y, self.steps));
        }
        Ok(())
    }
}

fn check_rate(p: &ToyParameters) -> Result<(), String> {
    let limit = 20.0 / f64::from(p.count.max(1));
    if p.rate > limit {
        return Err(format!("rate = {}: allowed range [0, {limit}] with count = {}", p.rate, p.count));
    }
    Ok(())
}

fmu::export_fmu!(Toy);

pub const U: u32 = vr("u");
pub const Y: u32 = vr("y");
pub const STEPS: u32 = vr("steps");
pub const POSITIVE: u32 = vr("positive");
pub const VERSION: u32 = vr("toy.version");
pub const GAIN: u32 = vr("gain");
pub const PANIC_AT: u32 = vr("panicAt");
pub const FAIL_AT: u32 = vr("failAt");
pub const LABEL: u32 = vr("label");
pub const COUNT: u32 = vr("count");
pub const RATE: u32 = vr("rate");
