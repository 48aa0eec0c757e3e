//! Four `f64` lanes at once ([`F64x4`], the `wide` crate's type) with the
//! few functions the eq. 21 objective needs: `atan2` and the angle wrap.
//!
//! Every function here is built from `+ − × ÷ √`, comparisons, `abs` and
//! lane selection only — no fused multiply-add and no rounding
//! instruction — so each lane's result is the IEEE result of one fixed
//! sequence of operations: the same bits on SSE2, AVX, AVX-512 or NEON,
//! whatever vector width the build picks, and the same as the one-lane
//! (scalar) use of the same function.
//!
//! [`atan2`] is the rational approximation of Cephes' `atan` (Moshier), on
//! the first octant after the usual reductions; its error against
//! `f64::atan2` is bounded in units in the last place by a test over the
//! whole circle and at the branch cuts (see the tests and TESTING.md).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

/// Four `f64` lanes.
pub type F64x4 = wide::f64x4;

/// Cephes' reduction threshold: for `t ≤ 0.66` the rational form is used
/// on `t` itself, above it on `(t − 1)/(t + 1) ∈ (−0.21, 0]` through
/// `atan t = π/4 + atan((t − 1)/(t + 1))`.
const SMALL: f64 = 0.66;
/// The low part of `π/4` (`π/4 − FRAC_PI_4`), added after the reduction.
const PI_4_LO: f64 = 3.061_616_997_868_383e-17;

// atan(z) ≈ z + z·z²·P(z²)/Q(z²) for |z| ≤ 0.66 (Cephes atan.c).
const P: [f64; 5] = [
    -8.750_608_600_031_904e-1,
    -1.615_753_718_733_365e1,
    -7.500_855_792_314_705e1,
    -1.228_866_684_490_136_2e2,
    -6.485_021_904_942_026e1,
];
const Q: [f64; 5] = [
    2.485_846_490_142_306_3e1,
    1.650_270_098_316_988_6e2,
    4.328_810_604_912_903e2,
    4.853_903_996_359_137e2,
    1.945_506_571_482_614e2,
];

#[inline(always)]
fn splat(v: f64) -> F64x4 {
    F64x4::splat(v)
}

/// `atan2(y, x)` lane by lane, in `[−π, π]`, for finite inputs; signed
/// zeros as `f64::atan2` treats them (`atan2(±0, −0) = ±π`,
/// `atan2(±0, +0) = ±0`). Within a few ULPs of `f64::atan2` (measured by
/// the tests).
#[inline]
pub fn atan2(y: F64x4, x: F64x4) -> F64x4 {
    let (ax, ay) = (x.abs(), y.abs());
    // the first octant: t = min/max ∈ [0, 1]
    let swap = ay.simd_gt(ax);
    let hi = swap.select(ay, ax);
    let lo = swap.select(ax, ay);
    let zero = splat(0.0);
    let t = hi.simd_eq(zero).select(zero, lo / hi);
    // t > 0.66: atan t = π/4 + atan((t − 1)/(t + 1))
    let big = t.simd_gt(splat(SMALL));
    let z = big.select((t - splat(1.0)) / (t + splat(1.0)), t);
    let zz = z * z;
    let mut p = splat(P[0]);
    for c in &P[1..] {
        p = p * zz + splat(*c);
    }
    let mut q = zz + splat(Q[0]);
    for c in &Q[1..] {
        q = q * zz + splat(*c);
    }
    let mut a = z + z * zz * (p / q);
    a = big.select(splat(FRAC_PI_4) + (a + splat(PI_4_LO)), a);
    // back to the quadrant
    a = swap.select(splat(FRAC_PI_2) - a, a);
    a = x.is_sign_negative().select(splat(PI) - a, a);
    y.is_sign_negative().select(-a, a)
}

/// Wraps each lane to `(−π, π]`, as [`super::wrap_angle`] does, by at most
/// two additions or subtractions of `2π` (enough for `|v| ≤ 5π`, the range
/// eq. 21's innovations reach with wrapped inputs); when a lane lies
/// outside that range all four are wrapped by [`super::wrap_angle`].
#[inline]
pub fn wrap_angle(v: F64x4) -> F64x4 {
    let (pi, tau) = (splat(PI), splat(TAU));
    if !v.abs().simd_le(splat(5.0 * PI)).all() {
        return F64x4::new(v.to_array().map(super::wrap_angle));
    }
    let mut w = v;
    for _ in 0..2 {
        w = w.simd_gt(pi).select(w - tau, w);
        w = w.simd_le(-pi).select(w + tau, w);
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::stream;
    use rand::RngExt;

    /// Distance in units in the last place between two finite values of
    /// the same sign (the ordering of their bit patterns).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        let key = |v: f64| {
            let b = v.to_bits() as i64;
            if b < 0 { i64::MIN - b } else { b }
        };
        key(a).abs_diff(key(b))
    }

    fn lane0(f: F64x4) -> f64 {
        f.to_array()[0]
    }

    /// The worst error in ULPs over `pairs`, each evaluated in all four
    /// lanes at once and alone (splatted): lanes must not interact.
    fn worst(pairs: &[(f64, f64)]) -> (u64, (f64, f64)) {
        let mut out = (0, (0.0, 0.0));
        for c in pairs.chunks(4) {
            let mut ys = [1.0; 4];
            let mut xs = [1.0; 4];
            for (k, &(y, x)) in c.iter().enumerate() {
                ys[k] = y;
                xs[k] = x;
            }
            let v = atan2(F64x4::new(ys), F64x4::new(xs)).to_array();
            for (k, &(y, x)) in c.iter().enumerate() {
                let alone = lane0(atan2(splat(y), splat(x)));
                assert_eq!(
                    v[k].to_bits(),
                    alone.to_bits(),
                    "lanes interact at ({y}, {x})"
                );
                let e = ulps(v[k], y.atan2(x));
                if e > out.0 {
                    out = (e, (y, x));
                }
            }
        }
        out
    }

    /// The whole circle at radii from 1e-300 to 1e300: at most 2 ULPs
    /// from `f64::atan2` (measured worst: see TESTING.md).
    #[test]
    fn atan2_is_within_two_ulps_over_the_circle() {
        let mut rng = stream(7, &[1]);
        let pairs: Vec<(f64, f64)> = (0..400_000)
            .map(|_| {
                let a: f64 = rng.random_range(-PI..PI);
                let r = 10f64.powf(rng.random_range(-300.0..300.0));
                (r * a.sin(), r * a.cos())
            })
            .collect();
        let (e, at) = worst(&pairs);
        eprintln!("atan2: worst {e} ULPs at {at:?}");
        assert!(e <= 2, "{e} ULPs at {at:?}");
    }

    /// Near and on the axes, the diagonals (the octant swap), the
    /// reduction threshold and the branch cut along the negative x axis.
    #[test]
    fn atan2_at_the_cuts_and_seams() {
        let mut pairs = vec![];
        for x in [-3.0, -1.0, -1e-300, 1e-300, 1.0, 3.0] {
            for y in [0.0, -0.0, 1e-308, -1e-308, 5e-324, -5e-324, 1e-17, -1e-17] {
                pairs.push((y, x));
                pairs.push((x, y));
            }
        }
        for s in [1.0, -1.0] {
            for k in -200..=200 {
                let d = 1.0 + k as f64 * f64::EPSILON;
                pairs.push((s * d, 1.0)); // the diagonal |y| = |x|
                pairs.push((s * d, -1.0));
                pairs.push((s * SMALL * d, 1.0)); // the reduction threshold
                pairs.push((s * d * 1e-8, -1.0)); // the cut, from both sides
            }
        }
        let (e, at) = worst(&pairs);
        eprintln!("atan2: worst {e} ULPs at {at:?}");
        assert!(e <= 2, "{e} ULPs at {at:?}");
        // exact where atan2 is exact
        for (y, x, want) in [
            (0.0, 1.0, 0.0),
            (-0.0, 1.0, -0.0),
            (0.0, -1.0, PI),
            (-0.0, -1.0, -PI),
            (0.0, 0.0, 0.0),
            (-0.0, 0.0, -0.0),
            (0.0, -0.0, PI),
            (-0.0, -0.0, -PI),
            (1.0, 0.0, FRAC_PI_2),
            (-1.0, 0.0, -FRAC_PI_2),
        ] {
            let got = lane0(atan2(splat(y), splat(x)));
            assert_eq!(got.to_bits(), want.to_bits(), "atan2({y}, {x}) = {got}");
        }
    }

    #[test]
    fn wrap_agrees_with_the_scalar_wrap() {
        let mut rng = stream(7, &[2]);
        for _ in 0..100_000 {
            let v: [f64; 4] = std::array::from_fn(|_| rng.random_range(-5.0 * PI..5.0 * PI));
            let w = wrap_angle(F64x4::new(v)).to_array();
            for (a, b) in v.iter().zip(w) {
                assert!(b > -PI && b <= PI, "{a} → {b}");
                let s = super::super::wrap_angle(*a);
                // same angle: within rounding of the 2π steps
                assert!(
                    (s - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(1.0),
                    "{a}: {s} vs {b}"
                );
            }
        }
        let far = F64x4::new([100.0, -1e6, 3.0, PI]).to_array();
        let w = wrap_angle(F64x4::new(far)).to_array();
        for (a, b) in far.iter().zip(w) {
            assert_eq!(b.to_bits(), super::super::wrap_angle(*a).to_bits(), "{a}");
        }
        let edge = wrap_angle(F64x4::new([PI, -PI, 3.0 * PI, -3.0 * PI])).to_array();
        assert_eq!(edge, [PI, PI, PI, PI]);
    }
}
