//! The drivers behind the fuzz targets, generic over the FMU: each target binary links one
//! FMU (both rlibs define the same `fmi2*` symbols) and hands its exports here.
//!
//! * [`state`]: a serialized FMU state whose payload comes from the fuzzer, wrapped in a
//!   valid envelope with the checksum recomputed (so mutations reach the decoder and the
//!   FMU's checks instead of stopping at the CRC), then fmi2DeSerializeFMUstate,
//!   fmi2SetFMUstate, steps, reset and a legal run; its mutator generates mostly valid
//!   states ([`generate`]) beside invariant-breaking ones.
//! * [`api`]: random API call sequences through the C entry points, drawn by the
//!   generator of `fmu_testing::random` from the fuzzer's bytes and checked by its
//!   checker (predictions from the FMI 2.0 standard and the published XML).
//!
//! Any failed check panics, and libFuzzer's panic hook turns every panic, also one the
//! layer would catch, into a crash report with the input.

#[cfg(all(feature = "plant", feature = "controller"))]
compile_error!("build one FMU at a time (--features plant, or --features controller): both define the fmi2* symbols");

use fmu_testing::Harness;

/// In an FMU's module (beside its `script`, `drive`, `feedback` and `cases`): `harness()`, made once per
/// process for the FMU crate `$fmu`, and its `state_target()` and `api_target()`.
macro_rules! fmu_targets {
    ($fmu:ident) => {
        fn harness() -> &'static fmu_testing::Harness {
            static H: std::sync::OnceLock<&'static fmu_testing::Harness> = std::sync::OnceLock::new();
            H.get_or_init(|| crate::leak(fmu_testing::Harness::new(fmu_testing::exports!($fmu))))
        }

        pub fn state_target() -> &'static crate::state::StateTarget {
            static T: std::sync::OnceLock<crate::state::StateTarget> = std::sync::OnceLock::new();
            T.get_or_init(|| {
                let explore = crate::generate::Explore { feedback, cases };
                crate::state::StateTarget::new(harness(), script(), drive, explore)
            })
        }

        pub fn api_target() -> &'static crate::api::ApiTarget {
            static T: std::sync::OnceLock<crate::api::ApiTarget> = std::sync::OnceLock::new();
            T.get_or_init(|| crate::api::ApiTarget::new(harness(), script()))
        }
    };
}

/// The harness of a target, made once per process and never freed (libFuzzer calls the
/// target from one thread, many times).
pub fn leak(h: Harness) -> &'static Harness {
    Box::leak(Box::new(h))
}

pub mod api;
pub mod generate;
pub mod state;

#[cfg(feature = "controller")]
pub mod controller;
#[cfg(feature = "plant")]
pub mod plant;

/// Writes `seeds` as the files `seed-NN` of the corpus directory `fuzz/corpus/<target>`
/// (replacing the `seed-NN` files there; the others, `campaign-*` of a campaign's
/// minimised corpus, stay).
pub fn write_corpus(target: &str, seeds: &[Vec<u8>]) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus").join(target);
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.strip_prefix("seed-").is_some_and(|k| k.bytes().all(|b| b.is_ascii_digit())))
        {
            std::fs::remove_file(path).unwrap();
        }
    }
    for (k, seed) in seeds.iter().enumerate() {
        std::fs::write(dir.join(format!("seed-{k:02}")), seed).unwrap();
    }
}
