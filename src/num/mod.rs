//! Small numerical helpers: log-sum-exp, angle wrapping, and four-lane
//! arithmetic that gives the same bits on every SIMD backend ([`lanes`]).

pub mod lanes;

use std::f64::consts::PI;

/// `log(sum(exp(x)))` computed stably. Returns `-inf` for an empty slice or
/// when every entry is `-inf`; NaN entries propagate as NaN.
///
/// ```
/// let l = metapf::num::log_sum_exp(&[1000.0, 1000.0]);
/// assert!((l - (1000.0 + 2f64.ln())).abs() < 1e-12);
/// ```
pub fn log_sum_exp(x: &[f64]) -> f64 {
    let m = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return if x.iter().any(|v| v.is_nan()) {
            f64::NAN
        } else {
            m
        };
    }
    if !m.is_finite() {
        return m;
    }
    let s: f64 = x.iter().map(|&v| (v - m).exp()).sum();
    m + s.ln()
}

/// Wraps an angle to `(-pi, pi]`.
///
/// ```
/// use std::f64::consts::PI;
/// assert!((metapf::num::wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
/// assert!((metapf::num::wrap_angle(-PI) - PI).abs() < 1e-12);
/// ```
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if a > -PI && a <= PI {
        return a;
    }
    let mut r = a.rem_euclid(2.0 * PI); // [0, 2pi)
    if r > PI {
        r -= 2.0 * PI;
    }
    r
}
