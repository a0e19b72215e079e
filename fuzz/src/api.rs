//! Random API call sequences through the C entry points: the generator and checker of
//! `fmu_testing::random`, with the fuzzer's bytes as the generator's randomness.

use fmu_testing::random::{check_sequence, sequence_from_bytes, Oracle, MAX_OPS_FROM_BYTES};
use fmu_testing::{Harness, Script};

/// One target: the harness, its fixed legal script and what the checker needs.
pub struct ApiTarget {
    pub h: &'static Harness,
    pub script: Script<'static>,
    pub oracle: Oracle,
}

impl ApiTarget {
    pub fn new(h: &'static Harness, script: Script<'static>) -> Self {
        let oracle = Oracle::new(h, &script);
        ApiTarget { h, script, oracle }
    }

    /// Runs the sequence `data` stands for; panics with the failure and the sequence.
    pub fn run(&self, data: &[u8]) {
        let ops = sequence_from_bytes(data, MAX_OPS_FROM_BYTES);
        if let Err(e) = check_sequence(self.h, &self.oracle, &self.script, &ops) {
            panic!("{} API sequence failed: {e}", self.h.info().model_name);
        }
    }
}
