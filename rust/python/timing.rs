//! Per-step cost measurements for the benchmarks.

use pyo3::prelude::*;

/// Mean cost [ns] of `step(k)` over k = 0..steps, with the GIL released; the results are summed
/// into a black box so that the steps are not optimised away.
pub fn mean_step_ns(py: Python<'_>, steps: usize, mut step: impl FnMut(usize) -> f64 + Send) -> f64 {
    py.detach(|| {
        let start = std::time::Instant::now();
        let mut sink = 0.0;
        for k in 0..steps {
            sink += step(k);
        }
        std::hint::black_box(sink);
        start.elapsed().as_secs_f64() * 1e9 / steps.max(1) as f64
    })
}
