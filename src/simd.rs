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
/// registers: `let _clean = CleanUpperOnDrop;` before the call.
#[derive(Debug, Default)]
pub struct CleanUpperOnDrop;

impl Drop for CleanUpperOnDrop {
    #[inline]
    fn drop(&mut self) {
        clear_upper_state();
    }
}

// faer's AVX kernels must not leave the thread's upper SIMD state dirty
// (this module): after EKF-SLAM updates and after the smoother, the
// processor's own record of which register state is in use (`XINUSE`,
// read with `xgetbv` and `ecx = 1`) shows the upper halves of the vector
// registers (AVX, bit 2; the upper 256 bits of zmm0–15, bit 6) in their
// initial state. Skipped with a message where the CPU cannot report
// `XINUSE`; a control shows whether the bare faer product dirties it here.
// Without the guard in `Ekf::update` the EKF assertion fails on an
// AVX-512 machine (`0b11100110`: bits 2 and 6 set). The smoother's sparse
// factorisation on this short log left the state clean even without its
// guard (its supernodal dense path was not taken), so that assertion
// guards against a change rather than shows the fault.
#[cfg(test)]
mod tests {
    use super::clear_upper_state;
    use crate::slam::estimators::ekf::run_ekf;
    use crate::slam::estimators::smoother::{SolverOptions, smooth};
    use crate::slam::maps::map::Map;
    use crate::slam::simulation::sim::{SimConfig, simulate};
    use faer::linalg::matmul::matmul;
    use faer::{Accum, Mat, Par};

    /// Bits 2 (upper halves of ymm0–15) and 6 (upper 256 bits of zmm0–15).
    const UPPER: u64 = (1 << 2) | (1 << 6);

    #[cfg(target_arch = "x86_64")]
    fn xinuse() -> Option<u64> {
        use std::arch::x86_64::__cpuid_count;
        // XSAVE enabled by the OS, and XGETBV with ECX = 1 supported
        // (CPUID.(EAX=0DH, ECX=1):EAX bit 2)
        if !std::arch::is_x86_feature_detected!("xsave") {
            return None;
        }
        let leaf = __cpuid_count(0xD, 1);
        if leaf.eax & (1 << 2) == 0 {
            return None;
        }
        let (lo, hi): (u32, u32);
        // SAFETY: XGETBV with ECX = 1 is supported (checked above).
        unsafe {
            std::arch::asm!("xgetbv", in("ecx") 1u32, out("eax") lo, out("edx") hi,
                options(nomem, nostack, preserves_flags));
        }
        Some((u64::from(hi) << 32) | u64::from(lo))
    }

    #[cfg(not(target_arch = "x86_64"))]
    fn xinuse() -> Option<u64> {
        None
    }

    #[test]
    fn ekf_slam_and_the_smoother_leave_the_upper_simd_state_clean() {
        let Some(start) = xinuse() else {
            eprintln!("skipped: this CPU cannot report XINUSE");
            return;
        };
        // control: one bare 64 × 64 product (faer's large-matrix kernels)
        let a = Mat::<f64>::from_fn(64, 64, |i, j| (i + 2 * j) as f64);
        let mut c = Mat::<f64>::zeros(64, 64);
        matmul(
            c.as_mut(),
            Accum::Replace,
            a.as_ref(),
            a.transpose(),
            1.0,
            Par::Seq,
        );
        let bare = xinuse().unwrap();
        eprintln!("XINUSE at start {start:#b}, after a bare faer product {bare:#b}");
        if bare & UPPER == 0 {
            eprintln!("note: faer's product left the state clean on this CPU");
        }
        clear_upper_state();
        assert_eq!(xinuse().unwrap() & UPPER, 0, "clear_upper_state");

        // EKF-SLAM over a simulated log: the joint state grows to dozens of
        // landmarks, so its updates take faer's large-matrix path
        let log = simulate(&Map::builtin(), &SimConfig::paper(), 3).unwrap();
        let out = run_ekf(&log).unwrap();
        assert!(out.path.iter().all(|p| p.iter().all(|v| v.is_finite())));
        let after_ekf = xinuse().unwrap();
        assert_eq!(after_ekf & UPPER, 0, "after EKF-SLAM: {after_ekf:#b}");

        let _ = smooth(&log, &SolverOptions::default()).unwrap();
        let after_smoother = xinuse().unwrap();
        assert_eq!(
            after_smoother & UPPER,
            0,
            "after the smoother: {after_smoother:#b}"
        );
    }
}
