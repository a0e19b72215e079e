//! `LD_PRELOAD` shim for the coupled benchmark: glibc's `get_nprocs()` answers with the
//! number of CPUs the process may run on (its affinity mask, and any cgroup quota) instead
//! of the number of CPUs online.
//!
//! Why it exists: libstdc++'s `std::thread::hardware_concurrency()` is `get_nprocs()`, and
//! libcosim's fixed-step algorithm starts `hardware_concurrency() - 1` worker threads and
//! hands every slave's step to them. Its C++ constructor takes a worker-thread count, but
//! neither libcosimc 0.11 nor libcosimpy 0.0.6 passes one on. A process that pins itself
//! to one CPU and runs with this library preloaded gets a libcosim with no worker threads,
//! whose thread pool then runs each step in the calling thread. `scripts/bench/coupled.py`
//! uses it for its "no worker threads" row and checks that no thread was started.
//!
//! Nothing of the FMUs depends on it; it is never loaded by them.

use std::os::raw::c_int;

/// CPUs available to the calling process, at least 1.
pub fn available_cpus() -> c_int {
    // available_parallelism reads sched_getaffinity (and the cgroup quota). Its fallback,
    // sysconf(_SC_NPROCESSORS_ONLN), calls glibc's internal __get_nprocs, not this symbol,
    // so there is no recursion.
    std::thread::available_parallelism().map_or(1, |n| c_int::try_from(n.get()).unwrap_or(c_int::MAX))
}

/// Replaces glibc's `get_nprocs` for everything in a process that preloads this library.
#[no_mangle]
pub extern "C" fn get_nprocs() -> c_int {
    available_cpus()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_the_cpus_of_the_affinity_mask() {
        let n = get_nprocs();
        assert!(n >= 1);
        assert_eq!(n as usize, std::thread::available_parallelism().unwrap().get());
    }
}
