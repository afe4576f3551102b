//! Which compiled form of the recursions' inner loops runs: the portable one (SSE2 on
//! x86-64) or, where the CPU has it, one compiled for AVX2 (four `f64` a lane-wise add or
//! multiply instead of two).
//!
//! Both forms compute the same bits: the loops are element-wise (each entry summed in the same
//! order), LLVM reorders no floating-point arithmetic without fast-math, and FMA is not
//! enabled (a fused multiply-add would round differently). `tests/baum_welch.rs` checks that
//! a fit gives identical bits either way ([`use_portable_kernels`]).

use std::sync::atomic::{AtomicBool, Ordering};

static PORTABLE_ONLY: AtomicBool = AtomicBool::new(false);

/// Runs the portable loops even where AVX2 is available (`true`), or the fastest the CPU has
/// (`false`, the default). Results are bit-identical either way; this is for tests and for
/// measuring the difference. Process-wide.
pub fn use_portable_kernels(portable: bool) {
    PORTABLE_ONLY.store(portable, Ordering::Relaxed);
}

/// Whether the AVX2 form runs.
#[inline]
pub(crate) fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !PORTABLE_ONLY.load(Ordering::Relaxed) && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
