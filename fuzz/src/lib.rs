//! The drivers behind the fuzz targets, generic over the FMU: each target binary links one
//! FMU (both rlibs define the same `fmi2*` symbols) and hands its exports here.
//!
//! * [`state`]: a serialized FMU state whose payload comes from the fuzzer, wrapped in a
//!   valid envelope with the checksum recomputed (so mutations reach the decoder and the
//!   FMU's checks instead of stopping at the CRC), then fmi2DeSerializeFMUstate,
//!   fmi2SetFMUstate, steps, reset and a legal run.
//! * [`api`]: random API call sequences through the C entry points, drawn by the
//!   generator of `fmu_testing::random` from the fuzzer's bytes and checked by its
//!   checker (predictions from the FMI 2.0 standard and the published XML).
//!
//! Any failed check panics, and libFuzzer's panic hook turns every panic, also one the
//! layer would catch, into a crash report with the input.

pub mod api;
pub mod state;

#[cfg(all(feature = "plant", feature = "controller"))]
compile_error!("build one FMU at a time (--features plant, or --features controller): both define the fmi2* symbols");

#[cfg(feature = "controller")]
pub mod controller;
#[cfg(feature = "plant")]
pub mod plant;

use fmu_testing::Harness;

/// The harness of a target, made once per process and never freed (libFuzzer calls the
/// target from one thread, many times).
pub fn leak(h: Harness) -> &'static Harness {
    Box::leak(Box::new(h))
}

/// Writes `seeds` as the files `seed-NN` of the corpus directory `fuzz/corpus/<target>`.
pub fn write_corpus(target: &str, seeds: &[Vec<u8>]) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus").join(target);
    std::fs::create_dir_all(&dir).unwrap();
    for (k, seed) in seeds.iter().enumerate() {
        std::fs::write(dir.join(format!("seed-{k:02}")), seed).unwrap();
    }
}
