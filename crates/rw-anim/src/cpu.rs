//! Run-time CPU dispatch for the hot loops (skinning, posing): the same Rust code compiled
//! a second time for AVX, chosen when the CPU has it. The portable build targets baseline
//! x86-64 (SSE2), whose two-operand instructions need a register copy before most
//! operations; the AVX encoding has three operands, so the same arithmetic (the same
//! operations in the same order, no fused multiply-adds: the results are bit for bit those of
//! the portable build) takes fewer instructions.

#![allow(unsafe_code)]

/// Runs `f`, compiled for AVX when this CPU has it (the closure is inlined into an
/// AVX-enabled function), else as it is.
#[inline(always)]
pub(crate) fn with_avx<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, the only requirement of `avx`.
        return unsafe { avx(f) };
    }
    f()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn avx<R>(f: impl FnOnce() -> R) -> R {
    f()
}
