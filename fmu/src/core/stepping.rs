//! One communication step, as both standards' doStep take it: the checks of the step size
//! and communication point, the model's step with the inputs as set, and the check of
//! every output before it reaches the value store.

use std::os::raw::c_void;

use model_description::VariableGroup;

use super::{all_finite, output_refusal, refused, time_tolerance, with_instance, Failure, Instance};
use crate::logger::{Log, Logger};
use crate::standard::{Standard, Status};
use crate::{FmuModel, StepError};

impl<M: FmuModel, S: Standard> Instance<M, S> {
    /// Steps from `t` (within round-off of the instance's time) over `h`; returns Warning
    /// when the model warned through the logger.
    #[inline]
    fn step(&mut self, t: f64, h: f64, logger: &Logger) -> Result<Status, Failure> {
        if !h.is_finite() || h <= 0.0 {
            return refused(format!("communicationStepSize = {h} must be a finite number > 0"));
        }
        if !t.is_finite() || (t - self.time).abs() > time_tolerance(self.time) {
            return refused(format!(
                "currentCommunicationPoint = {t} does not match the instance's time {} (tolerance {:e})",
                self.time,
                time_tolerance(self.time)
            ));
        }
        // A communication point within round-off of the instance's time is taken as that
        // time: the step runs from the instance's time to t + h, the master's clock (so the
        // time does not drift from a master that computes its points as k h over millions
        // of steps), and never to a time before the instance's own. A model therefore gets
        // a t that may lie a few ulps before its own time, and a t + h that may too (a step
        // shorter than the master's lag), and must take both as its own time.
        let end = if t + h < self.time { self.time } else { t + h };
        if let Some(stop) = self.stop_time {
            if end > stop + time_tolerance(stop) {
                return refused(format!("step to {end} would pass the stopTime = {stop} of the experiment"));
            }
        }
        let inputs = self.inputs()?;
        let Some(model) = self.model.as_mut() else {
            return Err(Failure::Failed("no model is initialized".into()));
        };
        let log = Log::new(logger);
        model.do_step(&inputs, t, h, &log).map_err(|e| match e {
            StepError::Refused(message) => Failure::Refused(message),
            StepError::Failed(message) => Failure::Failed(message),
        })?;
        // Never OK with an output that is not finite (or outside its declared range): the
        // step fails and names it; the output slots keep the last accepted values.
        let outputs = model.outputs();
        if !all_finite(&outputs) {
            let e = outputs.check_ranges().err().map_or_else(|| "a Real output not finite".into(), output_refusal);
            return Err(Failure::Failed(format!(
                "the step from t = {t} to {end} would make output {e}; the instance is now in the {} state",
                S::state_name(S::state_after(self.state, crate::standard::Outcome::Failed))
            )));
        }
        Self::write_outputs(&mut self.values, &outputs);
        self.time = end;
        Ok(if log.warned() { Status::Warning } else { Status::Ok })
    }
}

/// doStep: on success `reached` gets the instance's new time (FMI 3.0 reports it as
/// lastSuccessfulTime).
///
/// # Safety
/// `component` must be NULL or an instance of this FMU.
#[inline]
pub(crate) unsafe fn do_step<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    t: f64,
    h: f64,
    reached: impl FnOnce(f64),
) -> Status {
    let body = |inst: &mut Instance<M, S>, logger: &Logger| {
        let status = inst.step(t, h, logger)?;
        reached(inst.time);
        Ok(status)
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, S>(component, function, body) }
}
