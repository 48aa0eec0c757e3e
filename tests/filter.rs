//! The generic filter: agreement with the exact Kalman filter, Monte Carlo
//! error that shrinks with N, thread-count independence, and bad input that
//! is reported and leaves the filter unchanged.

use metapf::filter::{FilterBuilder, ParticleFilter, StepReport};
use metapf::kalman::kalman_filter;
use metapf::model::StateModel;
use metapf::model::library::LinearGaussian;
use metapf::optim::NoOptimizer;
use metapf::resample::ResamplerKind;
use metapf::rng::{Rng, purpose, stream};
use metapf::{Error, Result};

const T: usize = 100;

fn data(seed: u64) -> Vec<f64> {
    LinearGaussian::default()
        .simulate(T, &mut stream(seed, &[purpose::DATA]))
        .1
}

fn run_lg(n: usize, seed: u64, ys: &[f64]) -> (Vec<StepReport>, Vec<f64>, f64) {
    let mut pf = FilterBuilder::new(LinearGaussian::default())
        .particles(n)
        .seed(seed)
        .build()
        .unwrap();
    let (diags, means) = pf.run(ys, |x| *x).unwrap();
    (diags, means, pf.log_likelihood())
}

/// At N = 10^4 the bootstrap filter's means and log-likelihood agree with
/// the exact Kalman filter within their Monte Carlo error.
#[test]
fn bootstrap_matches_kalman_at_ten_thousand_particles() {
    let model = LinearGaussian::default();
    let ys = data(11);
    let kf = kalman_filter(&model, &ys).unwrap();
    let (diags, means, ll) = run_lg(10_000, 3, &ys);
    // Mean: a weighted sample with effective size ESS_t estimates E[x_t|y]
    // with standard error ≈ sqrt(P_t / ESS_t) (Kong's approximation; the
    // filter reports ESS_t before resampling, here ≈ 0.2 N). Resampling
    // noise and error inherited from earlier steps could inflate that, but
    // this model forgets fast (a = 0.9, the observation is ~25x more precise
    // than the prediction): measured over 20 seeds, z_t = error /
    // sqrt(P_t / ESS_t) has an RMS of 0.7 and max_t |z_t| never exceeded
    // 2.5. A bound of 4 is ~5.7 of those sds, and still fails for an error
    // of 0.02 (10 standard errors of a correct filter).
    let mut max_z: f64 = 0.0;
    for t in 0..T {
        let se = (kf.variances[t] / diags[t].ess).sqrt();
        max_z = max_z.max((means[t] - kf.means[t]).abs() / se);
    }
    assert!(max_z < 4.0, "max normalised mean error {max_z}");
    // Log-likelihood: log p̂(y_t|y_{0:t-1}) is the log of an average of
    // likelihood weights whose relative variance is ≈ 1/ESS_t, so
    // Var(log p̂(y_{0:T-1})) ≈ Σ_t 1/ESS_t (delta method, steps roughly
    // independent); sd ≈ 0.28 here. Over 20 seeds |error| / sd stayed below
    // 1.4; allow 4.
    let sd: f64 = diags.iter().map(|d| 1.0 / d.ess).sum::<f64>().sqrt();
    let err = (ll - kf.log_likelihood).abs();
    assert!(
        err < 4.0 * sd,
        "loglik {ll} vs exact {} (err {err}, sd {sd})",
        kf.log_likelihood
    );
    // the bounds are tight enough to mean something: sd of the mean error
    // is a few thousandths, of the log-likelihood a few tenths at most
    assert!(sd < 0.5, "sd {sd}");
}

/// Ten times more particles: the RMS error against the Kalman means (over
/// 8 seeds x 100 steps) falls by ~1/sqrt(10) = 0.32; require below 0.6.
/// With 800 (correlated) squared errors per RMS, each RMS is known to
/// within ~15%, so 0.32 cannot drift up to 0.6 by chance.
#[test]
fn error_shrinks_with_ten_times_more_particles() {
    let model = LinearGaussian::default();
    let rms = |n: usize| {
        let mut sq = 0.0;
        for seed in 0..8u64 {
            let ys = data(100 + seed);
            let kf = kalman_filter(&model, &ys).unwrap();
            let (_, means, _) = run_lg(n, 1000 + seed, &ys);
            sq += means
                .iter()
                .zip(&kf.means)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>();
        }
        (sq / (8 * T) as f64).sqrt()
    };
    let (small, large) = (rms(1_000), rms(10_000));
    assert!(
        large < 0.6 * small,
        "RMS error {small} at N = 1000, {large} at N = 10000"
    );
}

fn run_in_pool(
    threads: usize,
    kind: ResamplerKind,
    ys: &[f64],
) -> (Vec<StepReport>, Vec<f64>, f64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut pf = FilterBuilder::new(LinearGaussian::default())
            .particles(5_000)
            .seed(99)
            .resampler(kind)
            .optimizer(Box::new(NoOptimizer))
            .build()
            .unwrap();
        let (d, m) = pf.run(ys, |x| *x).unwrap();
        (d, m, pf.log_likelihood())
    })
}

/// Same seed, 1 or 2 threads: bit-identical means, log-likelihood and
/// diagnostics, for every resampler.
#[test]
fn same_seed_gives_identical_results_for_any_thread_count() {
    let ys = data(5);
    for name in ResamplerKind::NAMES {
        let kind = ResamplerKind::from_name(name).unwrap();
        let (d1, m1, l1) = run_in_pool(1, kind, &ys);
        let (d2, m2, l2) = run_in_pool(2, kind, &ys);
        assert!(d1.iter().any(|d| d.resampled), "{name}: never resampled");
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&m1), bits(&m2), "{name}: means differ");
        assert_eq!(l1.to_bits(), l2.to_bits(), "{name}: log-likelihood differs");
        assert_eq!(d1, d2, "{name}: diagnostics differ");
    }
    // and a different seed gives different numbers
    let mut pf = FilterBuilder::new(LinearGaussian::default())
        .particles(5_000)
        .seed(100)
        .build()
        .unwrap();
    let (_, m3) = pf.run(&ys, |x| *x).unwrap();
    let (_, m1, _) = run_in_pool(1, ResamplerKind::Systematic, &ys);
    assert_ne!(m1, m3);
}

#[test]
fn zero_particles_is_a_config_error() {
    let e = FilterBuilder::new(LinearGaussian::default())
        .particles(0)
        .build()
        .err()
        .unwrap();
    assert!(
        matches!(&e, Error::InvalidConfig { field, .. } if field == "particles"),
        "{e}"
    );
    let e = metapf::particles::ParticleSet::<f64>::new(vec![]).unwrap_err();
    assert!(e.to_string().contains("particles"), "{e}");
    let e = FilterBuilder::new(LinearGaussian::default())
        .ess_threshold(f64::NAN)
        .build()
        .err()
        .unwrap();
    assert!(e.to_string().contains("ess_threshold"), "{e}");
}

/// Everything observable about a filter, to compare before and after an error.
fn snapshot<M: StateModel<State = f64>>(
    pf: &ParticleFilter<M>,
) -> (Vec<f64>, Vec<f64>, u64, usize) {
    let p = pf.particles().unwrap();
    (
        p.states().to_vec(),
        p.log_weights().to_vec(),
        pf.log_likelihood().to_bits(),
        pf.steps(),
    )
}

#[test]
fn non_finite_observation_is_rejected_and_leaves_filter_unchanged() {
    let mut pf = FilterBuilder::new(LinearGaussian::default())
        .particles(500)
        .seed(1)
        .build()
        .unwrap();
    for y in [0.3, -0.2, 0.5] {
        pf.step(&y).unwrap();
    }
    let before = snapshot(&pf);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = pf.step(&bad).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidInput { what, .. } if what.contains("step 3")),
            "{e}"
        );
        assert_eq!(snapshot(&pf), before);
    }
    // the filter carries on as if the bad observation never came
    let d = pf.step(&0.1).unwrap();
    assert_eq!(d.t, 3);
    assert_eq!(pf.steps(), 4);
    // run() stops at the bad observation with the steps before it committed
    let e = pf.run(&[0.2, f64::NAN, 0.3], |x| *x).unwrap_err();
    assert!(e.to_string().contains("step 5"), "{e}");
    assert_eq!(pf.steps(), 5);
}

/// Linear-Gaussian, except that an observation above 100 is impossible
/// (likelihood zero for every state).
struct Censored(LinearGaussian);

impl StateModel for Censored {
    type State = f64;
    type Obs = f64;
    fn initial(&self, rng: &mut Rng) -> f64 {
        self.0.initial(rng)
    }
    fn transition(&self, t: usize, x: &f64, rng: &mut Rng) -> f64 {
        self.0.transition(t, x, rng)
    }
    fn log_likelihood(&self, t: usize, x: &f64, y: &f64) -> f64 {
        if *y > 100.0 {
            f64::NEG_INFINITY
        } else {
            self.0.log_likelihood(t, x, y)
        }
    }
}

#[test]
fn all_weights_zero_is_degenerate_and_leaves_filter_unchanged() -> Result<()> {
    let mut pf = FilterBuilder::new(Censored(LinearGaussian::default()))
        .particles(300)
        .seed(2)
        .build()?;
    // impossible at the very first step: no particles yet, still none after
    let e = pf.step(&200.0).unwrap_err();
    assert!(matches!(e, Error::Degenerate { step: 0, .. }), "{e}");
    assert!(pf.particles().is_none() && pf.steps() == 0 && pf.log_likelihood() == 0.0);
    pf.step(&0.1)?;
    pf.step(&0.4)?;
    let before = snapshot(&pf);
    let mean_before = pf.mean(|x| *x).unwrap();
    let e = pf.step(&200.0).unwrap_err();
    assert!(matches!(e, Error::Degenerate { step: 2, .. }), "{e}");
    assert!(e.to_string().contains("step 2"), "{e}");
    assert_eq!(snapshot(&pf), before);
    let mean_after = pf.mean(|x| *x).unwrap();
    assert!(mean_after.is_finite());
    assert_eq!(mean_after.to_bits(), mean_before.to_bits());
    assert!(pf.log_likelihood().is_finite());
    Ok(())
}

/// The filter's log-likelihood is the sum of the per-step increments, and
/// the increments are those of a filter that resamples or not as ESS says.
#[test]
fn log_likelihood_is_sum_of_increments_and_resampling_follows_ess() {
    let ys = data(21);
    let n = 2_000;
    let mut pf = FilterBuilder::new(LinearGaussian::default())
        .particles(n)
        .seed(4)
        .ess_threshold(0.5)
        .build()
        .unwrap();
    let (diags, _) = pf.run(&ys, |x| *x).unwrap();
    let total: f64 = diags.iter().map(|d| d.log_likelihood_increment).sum();
    assert!((total - pf.log_likelihood()).abs() < 1e-9);
    for d in &diags {
        assert!(d.ess >= 1.0 - 1e-9 && d.ess <= n as f64 + 1e-9);
        assert_eq!(d.resampled, d.ess < 0.5 * n as f64, "step {}", d.t);
        if d.resampled {
            assert!(d.unique_ancestors >= 1 && d.unique_ancestors <= n);
        } else {
            assert_eq!(d.unique_ancestors, n);
        }
    }
    // after a resampling step the stored weights are uniform
    let last = diags.last().unwrap();
    let p = pf.particles().unwrap();
    if last.resampled {
        assert!(p.log_weights().iter().all(|&w| w == -(n as f64).ln()));
    }
    // ESS threshold 0: never resample
    let mut never = FilterBuilder::new(LinearGaussian::default())
        .particles(100)
        .ess_threshold(0.0)
        .build()
        .unwrap();
    let (d, _) = never.run(&ys[..10], |x| *x).unwrap();
    assert!(d.iter().all(|d| !d.resampled));
}

/// x_0 is the first uniform of the particle's stream; the likelihood is flat.
struct FirstDraw;

impl StateModel for FirstDraw {
    type State = f64;
    type Obs = f64;
    fn initial(&self, rng: &mut Rng) -> f64 {
        rand::RngExt::random(rng)
    }
    fn transition(&self, _: usize, _: &f64, rng: &mut Rng) -> f64 {
        rand::RngExt::random(rng)
    }
    fn log_likelihood(&self, _: usize, _: &f64, _: &f64) -> f64 {
        0.0
    }
}

/// The documented stream contract: particle i at step t draws from
/// `stream(seed, [PROPOSE, t, i])`, whatever the chunking of the parallel
/// loop (N is not a multiple of the chunk size).
#[test]
fn particle_i_at_step_t_uses_its_own_stream() {
    let (seed, n) = (17, 1_000);
    let mut pf = FilterBuilder::new(FirstDraw)
        .particles(n)
        .seed(seed)
        .ess_threshold(0.0)
        .build()
        .unwrap();
    for t in 0..3u64 {
        pf.step(&0.0).unwrap();
        for (i, x) in pf.particles().unwrap().states().iter().enumerate() {
            let want: f64 =
                rand::RngExt::random(&mut stream(seed, &[purpose::PROPOSE, t, i as u64]));
            assert_eq!(*x, want, "particle {i} at step {t}");
        }
    }
}
