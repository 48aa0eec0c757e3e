//! Exact reference filters (the Kalman filter) used to check the particle
//! filters.
//!
//! For the scalar [`LinearGaussian`] model the filtering distributions
//! `p(x_t | y_{0:t})` are Gaussian and the marginal likelihood
//! `p(y_{0:T-1})` has a closed form, so a particle filter's means and
//! log-likelihood estimate can be compared against exact numbers.

use crate::error::{Error, Result};
use crate::model::library::{LinearGaussian, log_normal_pdf};

/// The exact filtering output of [`kalman_filter`].
#[derive(Debug, Clone, PartialEq)]
pub struct KalmanOutput {
    /// `E[x_t | y_{0:t}]`, one per observation.
    pub means: Vec<f64>,
    /// `Var[x_t | y_{0:t}]`, one per observation.
    pub variances: Vec<f64>,
    /// The exact `log p(y_{0:T-1}) = Σ_t log N(y_t; m_t⁻, P_t⁻ + σy²)`.
    pub log_likelihood: f64,
}

/// The Kalman filter for [`LinearGaussian`], with the same time convention
/// as the particle filter: `y_0` observes `x_0 ~ N(0, σ0²)` and the
/// transition is applied before every later observation.
///
/// Predict (`t ≥ 1`): `m⁻ = a m`, `P⁻ = a² P + σx²` (at `t = 0`: `m⁻ = 0`,
/// `P⁻ = σ0²`). Update: `S = P⁻ + σy²`, `K = P⁻ / S`, `m = m⁻ + K (y − m⁻)`,
/// `P = (1 − K)² P⁻ + K² σy²` (Joseph form: stays positive under rounding).
/// The log-likelihood adds `log N(y_t; m⁻, S)` at each step.
///
/// Errors on a non-finite observation (naming its index) or a model whose
/// noise standard deviations are not positive and finite.
///
/// ```
/// use metapf::kalman::kalman_filter;
/// use metapf::model::library::LinearGaussian;
/// let kf = kalman_filter(&LinearGaussian::default(), &[0.5, 0.2]).unwrap();
/// assert_eq!(kf.means.len(), 2);
/// assert!(kf.variances.iter().all(|&p| p > 0.0 && p < 0.04)); // below σy²
/// assert!(kalman_filter(&LinearGaussian::default(), &[f64::NAN]).is_err());
/// ```
pub fn kalman_filter(model: &LinearGaussian, ys: &[f64]) -> Result<KalmanOutput> {
    for (field, v) in [
        ("sigma_x", model.sigma_x),
        ("sigma_y", model.sigma_y),
        ("sigma0", model.sigma0),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::config(
                field,
                format!("must be positive and finite, got {v}"),
            ));
        }
    }
    if !model.a.is_finite() {
        return Err(Error::config(
            "a",
            format!("must be finite, got {}", model.a),
        ));
    }
    let r = model.sigma_y * model.sigma_y;
    let mut out = KalmanOutput {
        means: Vec::with_capacity(ys.len()),
        variances: Vec::with_capacity(ys.len()),
        log_likelihood: 0.0,
    };
    let (mut m, mut p) = (0.0, model.sigma0 * model.sigma0);
    for (t, &y) in ys.iter().enumerate() {
        if !y.is_finite() {
            return Err(Error::input(
                format!("observation at step {t}"),
                format!("must be finite, got {y}"),
            ));
        }
        if t > 0 {
            m *= model.a;
            p = model.a * model.a * p + model.sigma_x * model.sigma_x;
        }
        let s = p + r;
        out.log_likelihood += log_normal_pdf(y, m, s.sqrt());
        let k = p / s;
        m += k * (y - m);
        p = (1.0 - k) * (1.0 - k) * p + k * k * r;
        out.means.push(m);
        out.variances.push(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One step by hand: a = 0.5, σx = 1, σy = 1, σ0 = 2, y = [1, 3].
    /// t = 0: P⁻ = 4, S = 5, K = 0.8, m = 0.8, P = 0.8;
    ///        log N(1; 0, 5) = -½ ln(2π·5) - 1/10.
    /// t = 1: m⁻ = 0.4, P⁻ = 0.25·0.8 + 1 = 1.2, S = 2.2, K = 6/11,
    ///        m = 0.4 + (6/11)(2.6) = 0.4 + 15.6/11, P = 1.2·(1 − 6/11) = 6/11;
    ///        log N(3; 0.4, 2.2) = -½ ln(2π·2.2) - 2.6²/4.4.
    #[test]
    fn first_steps_match_hand_computation() {
        let model = LinearGaussian {
            a: 0.5,
            sigma_x: 1.0,
            sigma_y: 1.0,
            sigma0: 2.0,
        };
        let kf = kalman_filter(&model, &[1.0, 3.0]).unwrap();
        let two_pi = 2.0 * std::f64::consts::PI;
        assert!((kf.means[0] - 0.8).abs() < 1e-14);
        assert!((kf.variances[0] - 0.8).abs() < 1e-14);
        assert!((kf.means[1] - (0.4 + 15.6 / 11.0)).abs() < 1e-14);
        assert!((kf.variances[1] - 6.0 / 11.0).abs() < 1e-14);
        let ll0 = -0.5 * (two_pi * 5.0).ln() - 0.1;
        let ll1 = -0.5 * (two_pi * 2.2).ln() - 2.6 * 2.6 / 4.4;
        assert!((kf.log_likelihood - (ll0 + ll1)).abs() < 1e-12);
    }

    /// Against batch Gaussian conditioning, with no value that makes a
    /// product equal a sum or a quotient (σ = 1 or 2 would): the model's
    /// joint law of `(x_0..x_{T-1}, y_0..y_{T-1})` is Gaussian with
    /// `Var x_s = a^{2s} σ0² + σx² Σ_{k<s} a^{2k}`,
    /// `Cov(x_s, x_t) = a^{t-s} Var x_s` (s ≤ t), `Cov(y_s, y_t) =
    /// Cov(x_s, x_t) + σy² [s = t]`, `Cov(x_t, y_s) = Cov(x_t, x_s)`; so
    /// `E[x_t | y_{0:t}] = Σ_xy Σ_yy⁻¹ y`, `Var = Var x_t − Σ_xy Σ_yy⁻¹ Σ_yx`
    /// and `log p(y_{0:T-1}) = log N(y; 0, Σ_yy)`.
    #[test]
    fn agrees_with_batch_gaussian_conditioning() {
        use nalgebra::{DMatrix, DVector};
        let model = LinearGaussian {
            a: 0.83,
            sigma_x: 0.7,
            sigma_y: 1.3,
            sigma0: 2.1,
        };
        let ys = [0.4, -1.7, 2.2, 0.9, -0.3, 1.6];
        let kf = kalman_filter(&model, &ys).unwrap();
        let (a, sx2, sy2) = (model.a, model.sigma_x.powi(2), model.sigma_y.powi(2));
        let var = |s: usize| {
            a.powi(2 * s as i32) * model.sigma0.powi(2)
                + sx2 * (0..s).map(|k| a.powi(2 * k as i32)).sum::<f64>()
        };
        let cov = |s: usize, t: usize| {
            let (s, t) = (s.min(t), s.max(t));
            a.powi((t - s) as i32) * var(s)
        };
        for t in 0..ys.len() {
            let n = t + 1;
            let syy = DMatrix::from_fn(n, n, |i, j| cov(i, j) + if i == j { sy2 } else { 0.0 });
            let sxy = DVector::from_fn(n, |i, _| cov(t, i));
            let y = DVector::from_column_slice(&ys[..n]);
            let chol = syy.cholesky().unwrap();
            let mean = sxy.dot(&chol.solve(&y));
            let v = var(t) - sxy.dot(&chol.solve(&sxy));
            assert!((kf.means[t] - mean).abs() < 1e-12, "mean {t}");
            assert!((kf.variances[t] - v).abs() < 1e-12, "variance {t}");
            if n == ys.len() {
                let quad = y.dot(&chol.solve(&y));
                let log_det = 2.0 * chol.l().diagonal().map(f64::ln).sum();
                let ll = -0.5 * (quad + log_det + n as f64 * (2.0 * std::f64::consts::PI).ln());
                assert!(
                    (kf.log_likelihood - ll).abs() < 1e-11,
                    "{} vs {ll}",
                    kf.log_likelihood
                );
            }
        }
    }

    #[test]
    fn each_noise_and_the_coefficient_are_checked() {
        let d = LinearGaussian::default();
        for (field, m) in [
            (
                "sigma_x",
                LinearGaussian {
                    sigma_x: f64::NAN,
                    ..d
                },
            ),
            ("sigma_y", LinearGaussian { sigma_y: -1.0, ..d }),
            (
                "sigma0",
                LinearGaussian {
                    sigma0: f64::INFINITY,
                    ..d
                },
            ),
            ("a", LinearGaussian { a: f64::NAN, ..d }),
        ] {
            let e = kalman_filter(&m, &[1.0]).unwrap_err();
            assert!(
                e.to_string().contains(&format!("`{field}`")),
                "{field}: {e}"
            );
        }
        // a = 0 (no memory) and a negative a are valid models
        for a in [0.0, -0.9] {
            let m = LinearGaussian {
                a,
                ..LinearGaussian::default()
            };
            assert!(kalman_filter(&m, &[1.0, 2.0]).is_ok());
        }
    }

    #[test]
    fn empty_data_has_zero_log_likelihood() {
        let kf = kalman_filter(&LinearGaussian::default(), &[]).unwrap();
        assert!(kf.means.is_empty());
        assert_eq!(kf.log_likelihood, 0.0);
    }

    #[test]
    fn bad_model_and_data_are_named() {
        let bad = LinearGaussian {
            sigma_y: 0.0,
            ..LinearGaussian::default()
        };
        let e = kalman_filter(&bad, &[1.0]).unwrap_err();
        assert!(e.to_string().contains("sigma_y"), "{e}");
        let e = kalman_filter(&LinearGaussian::default(), &[0.0, f64::INFINITY]).unwrap_err();
        assert!(e.to_string().contains("step 1"), "{e}");
    }
}
