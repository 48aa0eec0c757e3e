//! The SIMD register state left behind by faer's dense kernels.
//!
//! faer multiplies matrices larger than about 16 × 16 with hand-written
//! AVX-512 kernels (the `private-gemm-x86` crate) that return without a
//! `vzeroupper`. The upper halves of the vector registers then stay
//! "dirty" for the rest of the thread's life, and on Intel cores every
//! later legacy-SSE instruction (all of this crate's scalar `f64` code when
//! built for the x86-64 baseline) pays for it: measured here, a scalar loop
//! of `atan2`/`sqrt`/multiply-adds ran 8–10x slower on the thread after one
//! 32 × 32 faer product and at full speed again after a `vzeroupper`; the
//! DE-FastSLAM runs that a thread executed after an EKF-SLAM run took ~4x
//! their time. [`CleanUpperOnDrop`] wraps every call into faer's dense or
//! sparse kernels (EKF-SLAM's update, the smoother's factorisation), so
//! whatever runs next on the thread runs at full speed.

/// Clears the upper halves of the vector registers (`vzeroupper`) when the
/// CPU has AVX; nothing elsewhere. Values in the lower 128 bits (all that
/// legacy-SSE code uses) are kept, so it is safe at any point.
///
/// ```
/// metapf::simd::clear_upper_state(); // a no-op without AVX
/// ```
#[inline]
pub fn clear_upper_state() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked above).
        unsafe { zeroupper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn zeroupper() {
    std::arch::x86_64::_mm256_zeroupper();
}

/// Calls [`clear_upper_state`] when dropped: hold one across a call into
/// faer, so every way out of it (early returns, `?`) leaves clean
/// registers.
///
/// ```
/// let _clean = metapf::simd::CleanUpperOnDrop;
/// // … faer calls …
/// ```
#[derive(Debug, Default)]
pub struct CleanUpperOnDrop;

impl Drop for CleanUpperOnDrop {
    #[inline]
    fn drop(&mut self) {
        clear_upper_state();
    }
}
