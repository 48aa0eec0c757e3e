//! The block move keeps its target: applied to exact samples of a
//! linear-Gaussian chain's smoothing distribution, the moved samples are
//! still distributed as the smoother says (χ² test on standardised
//! projections), for each of the kernel's proposals; and the same test
//! rejects a move that targets a slightly wrong distribution.

use metapf::kalman::kalman_filter;
use metapf::model::library::LinearGaussian;
use metapf::moves::{BlockMove, BlockTarget};
use metapf::rng::{Rng, stream};
use nalgebra::{DMatrix, DVector};
use rand::RngExt;
use rand_distr::StandardNormal;

/// `x_0 ~ N(0, σ0²)`, `x_k = a x_{k−1} + N(0, σx²)`, `y_k = x_k + N(0, σy²)`:
/// the block is `x_0 … x_{L−1}` given `y_0 … y_{L−1}`.
struct Chain {
    m: LinearGaussian,
    ys: Vec<f64>,
    n: usize,
}

fn log_n(x: f64, mean: f64, sd: f64) -> f64 {
    let z = (x - mean) / sd;
    -0.5 * z * z - sd.ln()
}

impl Chain {
    fn log_prior(&self, b: &[f64]) -> f64 {
        let m = &self.m;
        log_n(b[0], 0.0, m.sigma0)
            + (1..b.len())
                .map(|k| log_n(b[k], m.a * b[k - 1], m.sigma_x))
                .sum::<f64>()
    }
}

impl BlockTarget for Chain {
    fn len(&self) -> usize {
        self.n
    }
    fn dim(&self) -> usize {
        self.ys.len()
    }
    fn log_target(&self, _: usize, b: &[f64]) -> f64 {
        self.log_prior(b)
            + b.iter()
                .zip(&self.ys)
                .map(|(x, y)| log_n(*y, *x, self.m.sigma_y))
                .sum::<f64>()
    }
    /// The exact prior covariance: `η_0 = σ0 ξ_0`, `η_k = a η_{k−1} + σx ξ_k`.
    fn prior_jitter(&self, _: usize, rng: &mut Rng, out: &mut [f64]) -> bool {
        let mut e = 0.0;
        for (k, o) in out.iter_mut().enumerate() {
            let s = if k == 0 {
                self.m.sigma0
            } else {
                self.m.sigma_x
            };
            e = self.m.a * e * (k > 0) as u8 as f64 + s * rng.sample::<f64, _>(StandardNormal);
            *o = e;
        }
        true
    }
    fn has_prior_jitter(&self) -> bool {
        true
    }
    fn has_independent_proposal(&self) -> bool {
        true
    }
    /// The prior as an independent proposal.
    fn propose_independent(&self, i: usize, rng: &mut Rng, out: &mut [f64]) -> Option<(f64, f64)> {
        self.prior_jitter(i, rng, out);
        Some((self.log_target(i, out), self.log_prior(out)))
    }
    fn independent_log_density(&self, _: usize, b: &[f64]) -> f64 {
        self.log_prior(b)
    }
}

fn chain(n: usize, sigma_y: f64) -> Chain {
    Chain {
        m: LinearGaussian {
            a: 0.9,
            sigma_x: 0.5,
            sigma_y,
            sigma0: 1.0,
        },
        ys: vec![0.4, 1.1, 0.7, -0.2, 0.3],
        n,
    }
}

/// The smoothing means and variances by the Rauch–Tung–Striebel pass over
/// metapf's Kalman filter.
fn rts(c: &Chain) -> (Vec<f64>, Vec<f64>) {
    let kf = kalman_filter(&c.m, &c.ys).unwrap();
    let (mut m, mut p) = (kf.means.clone(), kf.variances.clone());
    for t in (0..m.len() - 1).rev() {
        let pred = c.m.a * c.m.a * kf.variances[t] + c.m.sigma_x * c.m.sigma_x;
        let g = c.m.a * kf.variances[t] / pred;
        m[t] = kf.means[t] + g * (m[t + 1] - c.m.a * kf.means[t]);
        p[t] = kf.variances[t] + g * g * (p[t + 1] - pred);
    }
    (m, p)
}

/// The joint smoothing Gaussian from the chain's precision matrix.
fn joint(c: &Chain) -> (DVector<f64>, DMatrix<f64>) {
    let l = c.ys.len();
    let (a, qx, qy, q0) = (
        c.m.a,
        c.m.sigma_x.powi(-2),
        c.m.sigma_y.powi(-2),
        c.m.sigma0.powi(-2),
    );
    let mut lam = DMatrix::zeros(l, l);
    for k in 0..l {
        lam[(k, k)] = qy + if k == 0 { q0 } else { qx } + if k + 1 < l { a * a * qx } else { 0.0 };
        if k + 1 < l {
            lam[(k, k + 1)] = -a * qx;
            lam[(k + 1, k)] = -a * qx;
        }
    }
    let h = DVector::from_iterator(l, c.ys.iter().map(|y| y * qy));
    let cov = lam.try_inverse().unwrap();
    (&cov * h, cov)
}

/// Deciles of the standard normal (Φ⁻¹(0.1), …, Φ⁻¹(0.9)).
const DECILES: [f64; 9] = [
    -1.281_551_6,
    -0.841_621_2,
    -0.524_400_5,
    -0.253_347_1,
    0.0,
    0.253_347_1,
    0.524_400_5,
    0.841_621_2,
    1.281_551_6,
];

/// The χ² statistic (9 degrees of freedom) of the standardised values `z`
/// against ten equiprobable normal bins.
fn chi2(z: &[f64]) -> f64 {
    let mut n = [0usize; 10];
    for v in z {
        n[DECILES.iter().filter(|d| v > d).count()] += 1;
    }
    let e = z.len() as f64 / 10.0;
    n.iter().map(|&k| (k as f64 - e).powi(2) / e).sum()
}

/// χ²₉'s upper 10⁻⁴ quantile: each projection's test has level 10⁻⁴.
const THRESHOLD: f64 = 33.72;

/// Exact samples, moved by `m` under `mover`'s target, tested against
/// `exact`'s distribution on every marginal, the sum and the consecutive
/// differences: the largest statistic.
fn moved_statistic(m: &BlockMove, mover: &Chain, exact: &Chain, seed: u64) -> f64 {
    let n = mover.n;
    let l = exact.ys.len();
    let (mean, cov) = joint(exact);
    let chol = cov.clone().cholesky().unwrap().l();
    let mut rng = stream(seed, &[]);
    let mut blocks = Vec::with_capacity(n * l);
    for _ in 0..n {
        let xi = DVector::from_fn(l, |_, _| rng.sample::<f64, _>(StandardNormal));
        blocks.extend((&mean + &chol * xi).iter());
    }
    let mut lp: Vec<f64> = blocks.chunks(l).map(|b| mover.log_target(0, b)).collect();
    for step in 0..3 {
        let s = m.apply(mover, 1, &mut blocks, &mut lp, seed, step).unwrap();
        assert!(s.accepted > 0, "{s:?}");
    }
    let mut projections: Vec<DVector<f64>> = (0..l)
        .map(|k| DVector::from_fn(l, |j, _| (j == k) as u8 as f64))
        .collect();
    projections.push(DVector::from_element(l, 1.0));
    for k in 0..l - 1 {
        projections.push(DVector::from_fn(l, |j, _| {
            (j == k) as u8 as f64 - (j == k + 1) as u8 as f64
        }));
    }
    projections
        .iter()
        .map(|c| {
            let sd = (c.transpose() * &cov * c)[0].sqrt();
            let mc = c.dot(&mean);
            let z: Vec<f64> = blocks
                .chunks(l)
                .map(|b| (c.dot(&DVector::from_column_slice(b)) - mc) / sd)
                .collect();
            chi2(&z)
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_reference_is_the_kalman_smoother() {
    let c = chain(0, 0.6);
    let (m, p) = rts(&c);
    let (mean, cov) = joint(&c);
    for k in 0..c.ys.len() {
        assert!(
            (m[k] - mean[k]).abs() < 1e-12,
            "{k}: {} vs {}",
            m[k],
            mean[k]
        );
        assert!(
            (p[k] - cov[(k, k)]).abs() < 1e-12,
            "{k}: {} vs {}",
            p[k],
            cov[(k, k)]
        );
    }
}

#[test]
fn each_proposal_keeps_the_smoothing_distribution() {
    let c = chain(20_000, 0.6);
    let kernels = [
        (
            "DE-MC + diagonal jitter",
            BlockMove {
                lag: 5,
                sweeps: 2,
                gamma: None,
                jitter: vec![0.1],
                prior_jitter: 0.0,
                independent: 0.0,
            },
        ),
        (
            "random walk on the prior's covariance",
            BlockMove {
                lag: 5,
                sweeps: 2,
                gamma: Some(0.0),
                jitter: vec![0.0],
                prior_jitter: 0.5,
                independent: 0.0,
            },
        ),
        (
            "independent (prior) proposal mixed with DE-MC",
            BlockMove {
                lag: 5,
                sweeps: 2,
                gamma: None,
                jitter: vec![0.0],
                prior_jitter: 0.2,
                independent: 0.5,
            },
        ),
    ];
    for (k, (name, m)) in kernels.iter().enumerate() {
        let stat = moved_statistic(m, &c, &c, 11 + k as u64);
        eprintln!("{name}: largest χ²₉ over 11 projections {stat:.2} (threshold {THRESHOLD})");
        assert!(stat < THRESHOLD, "{name}: {stat}");
    }
}

#[test]
fn the_test_rejects_a_move_to_a_slightly_wrong_target() {
    // The move targets σy = 0.75 instead of 0.6: the χ² test must see it.
    let (exact, wrong) = (chain(20_000, 0.6), chain(20_000, 0.75));
    let m = BlockMove {
        lag: 5,
        sweeps: 4,
        gamma: Some(0.0),
        jitter: vec![0.0],
        prior_jitter: 0.5,
        independent: 0.0,
    };
    let stat = moved_statistic(&m, &wrong, &exact, 5);
    eprintln!("wrong target: largest χ²₉ {stat:.2} (threshold {THRESHOLD})");
    assert!(stat > THRESHOLD, "{stat}");
}

#[test]
fn same_seed_same_blocks_and_refusals_name_the_field() {
    let c = chain(50, 0.6);
    let m = BlockMove {
        independent: 0.3,
        jitter: vec![0.05],
        ..BlockMove::default()
    };
    let run = || {
        let mut b: Vec<f64> = (0..250).map(|k| (k as f64 * 0.37).sin()).collect();
        let mut lp: Vec<f64> = b.chunks(5).map(|x| c.log_target(0, x)).collect();
        let s = m.apply(&c, 1, &mut b, &mut lp, 3, 0).unwrap();
        (b, lp, s)
    };
    assert_eq!(run(), run());
    let mut b = vec![0.0; 10];
    let e = m
        .apply(&chain(2, 0.6), 1, &mut b, &mut [0.0; 2], 3, 0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at least 3 particles"), "{e}");
}
