//! The DE-MC move against a reference written from its definition
//! (`optim::algorithms::demc`'s module docs), step by step and on one
//! thread: same streams, same draws, the same genomes, objectives and report
//! to the bit. Also its settings checks, field by field.
#![allow(clippy::needless_range_loop)]

use metapf::Error;
use metapf::num::wrap_angle;
use metapf::optim::algorithms::demc::{DeMcConfig, Epsilon};
use metapf::optim::{GenomeProblem, Population, StepContext, Termination, WeightOptimizer};
use metapf::rng::{purpose, stream};
use rand::RngExt;
use rand_distr::StandardNormal;

/// Three genes, the second an angle. Prior N(0, diag(4, 1, 1)) on the
/// unwrapped values; the objective a quadratic around (1, 2.5, −1), NaN
/// where the first gene exceeds 3 (a region the target excludes).
struct Bumpy {
    n: usize,
}

impl GenomeProblem for Bumpy {
    fn dim(&self) -> usize {
        3
    }
    fn len(&self) -> usize {
        self.n
    }
    fn objective(&self, i: usize, g: &[f64]) -> f64 {
        if g[0] > 3.0 {
            return f64::NAN;
        }
        let scale = 1.0 + 0.1 * i as f64;
        scale
            * ((g[0] - 1.0).powi(2)
                + 2.0 * wrap_angle(g[1] - 2.5).powi(2)
                + 0.5 * (g[2] + 1.0).powi(2))
    }
    fn bounds(&self, _i: usize, lo: &mut [f64], hi: &mut [f64]) {
        lo.fill(-5.0);
        hi.fill(5.0);
    }
    fn is_angle(&self, j: usize) -> bool {
        j == 1
    }
    fn log_prior(&self, _i: usize, g: &[f64]) -> Option<f64> {
        Some(-0.125 * g[0] * g[0] - 0.5 * g[1] * g[1] - 0.5 * g[2] * g[2])
    }
}

/// Start: particle k at a spread of points; every fifth in the NaN region.
fn start(n: usize) -> Vec<f64> {
    let mut g = Vec::with_capacity(3 * n);
    for k in 0..n {
        let t = k as f64;
        let x = if k % 5 == 4 {
            3.5 + 0.1 * t
        } else {
            -2.0 + 0.37 * t
        };
        g.extend_from_slice(&[x, wrap_angle(0.9 * t - 2.0), (0.61 * t).sin() * 2.0]);
    }
    g
}

struct Outcome {
    genomes: Vec<f64>,
    objectives: Vec<f64>,
    accepted: usize,
    moved: usize,
}

/// The move as its module docs define it, written without the crate's code.
fn reference(cfg: &DeMcConfig, p: &Bumpy, genomes: &[f64], seed: u64, step: u64) -> Outcome {
    let (n, d) = (p.n, 3);
    let gamma = cfg.gamma.unwrap_or(2.38 / (2.0 * d as f64).sqrt());
    let target = |i: usize, x: &[f64]| {
        let v = p.log_prior(i, x).unwrap() - p.objective(i, x);
        if v.is_nan() { f64::NEG_INFINITY } else { v }
    };
    let mut x = genomes.to_vec();
    let mut f: Vec<f64> = (0..n).map(|i| p.objective(i, &x[i * d..][..d])).collect();
    let mut rng: Vec<_> = (0..n)
        .map(|i| stream(seed, &[purpose::OPTIMISE, step, i as u64]))
        .collect();
    let mut accepted = 0;
    for _ in 0..cfg.sweeps {
        let snap = x.clone();
        // the jitter's scale per dimension, from the snapshot
        let sd: Vec<f64> = (0..d)
            .map(|j| match cfg.epsilon {
                Epsilon::Absolute(e) => e,
                Epsilon::Relative(e) => {
                    let col: Vec<f64> = (0..n).map(|k| snap[k * d + j]).collect();
                    let mean = col.iter().sum::<f64>() / n as f64;
                    let var = col.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
                    e * var.sqrt()
                }
            })
            .collect();
        for i in 0..n {
            let r = &mut rng[i];
            // r1 uniform over the others, r2 uniform over the others but r1
            let k1 = r.random_range(0..n - 1);
            let r1 = (0..n).filter(|&k| k != i).nth(k1).unwrap();
            let k2 = r.random_range(0..n - 2);
            let r2 = (0..n).filter(|&k| k != i && k != r1).nth(k2).unwrap();
            let mut prop = vec![0.0; d];
            for j in 0..d {
                let mut dx = snap[r1 * d + j] - snap[r2 * d + j];
                if p.is_angle(j) {
                    dx = wrap_angle(dx);
                }
                let noise: f64 = r.sample(StandardNormal);
                let v = x[i * d + j] + (gamma * dx + sd[j] * noise);
                prop[j] = if p.is_angle(j) { wrap_angle(v) } else { v };
            }
            let log_alpha = target(i, &prop) - target(i, &x[i * d..][..d]);
            let u: f64 = r.random();
            if u.ln() < log_alpha {
                x[i * d..][..d].copy_from_slice(&prop);
                f[i] = p.objective(i, &prop);
                accepted += 1;
            }
        }
    }
    let moved = (0..n)
        .filter(|&i| x[i * d..][..d] != genomes[i * d..][..d])
        .count();
    let objectives = f
        .iter()
        .map(|&v| if v.is_nan() { f64::INFINITY } else { v })
        .collect();
    Outcome {
        genomes: x,
        objectives,
        accepted,
        moved,
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn check(cfg: DeMcConfig, n: usize, seed: u64, step: u64) {
    let p = Bumpy { n };
    let s = start(n);
    let want = reference(&cfg, &p, &s, seed, step);
    let mut genomes = s.clone();
    let mut objectives = vec![0.0; n];
    let report = cfg
        .clone()
        .optimize(
            &p,
            Population {
                genomes: &mut genomes,
                objectives: &mut objectives,
            },
            StepContext { seed, step },
        )
        .unwrap();
    let label = format!("{cfg:?}, n = {n}");
    assert_eq!(bits(&genomes), bits(&want.genomes), "genomes, {label}");
    assert_eq!(
        bits(&objectives),
        bits(&want.objectives),
        "objectives, {label}"
    );
    assert_eq!(report.moved, want.moved, "moved, {label}");
    assert_eq!(report.generations, cfg.sweeps, "generations, {label}");
    assert_eq!(
        report.evaluations,
        n * (cfg.sweeps + 1),
        "evaluations, {label}"
    );
    assert_eq!(report.termination, vec![(Termination::Moves, n)], "{label}");
    let rate = report.value("acceptance_rate").expect("acceptance_rate");
    assert_eq!(
        rate,
        want.accepted as f64 / (n * cfg.sweeps) as f64,
        "{label}"
    );
    // the run is not trivial: some proposals are taken, some refused
    assert!(
        want.accepted > 0 && want.accepted < n * cfg.sweeps,
        "{label}: {}",
        want.accepted
    );
}

#[test]
fn the_move_equals_its_definition_to_the_bit() {
    check(DeMcConfig::default(), 12, 3, 0);
    check(
        DeMcConfig {
            sweeps: 4,
            gamma: Some(0.9),
            epsilon: Epsilon::Absolute(0.05),
        },
        9,
        11,
        7,
    );
    check(
        DeMcConfig {
            sweeps: 3,
            gamma: None,
            epsilon: Epsilon::Relative(0.2),
        },
        25,
        5,
        2,
    );
}

/// With three particles each draws the other two: the smallest set allowed.
#[test]
fn three_particles_suffice_and_two_do_not() {
    check(
        DeMcConfig {
            sweeps: 6,
            ..Default::default()
        },
        3,
        1,
        1,
    );
    let p = Bumpy { n: 2 };
    let mut genomes = start(2);
    let before = genomes.clone();
    let mut objectives = vec![0.0; 2];
    let r = DeMcConfig::default().optimize(
        &p,
        Population {
            genomes: &mut genomes,
            objectives: &mut objectives,
        },
        StepContext { seed: 0, step: 0 },
    );
    match r {
        Err(Error::InvalidInput { what, reason }) => {
            assert_eq!(what, "population");
            assert!(
                reason.contains("at least 3") && reason.contains("got 2"),
                "{reason}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(genomes, before, "nothing moved");
}

/// A particle that starts where the target is zero (NaN objective) leaves
/// it at its first finite proposal; none enters it.
#[test]
fn the_excluded_region_is_left_and_never_entered() {
    let n = 20;
    let p = Bumpy { n };
    let mut genomes = start(n);
    let mut objectives = vec![0.0; n];
    DeMcConfig {
        sweeps: 30,
        ..Default::default()
    }
    .optimize(
        &p,
        Population {
            genomes: &mut genomes,
            objectives: &mut objectives,
        },
        StepContext { seed: 2, step: 0 },
    )
    .unwrap();
    let inside = (0..n).filter(|&i| genomes[3 * i] > 3.0).count();
    assert_eq!(inside, 0, "{genomes:?}");
    assert!(objectives.iter().all(|o| o.is_finite()), "{objectives:?}");
}

fn field_of(cfg: DeMcConfig) -> Option<String> {
    match cfg.validate() {
        Ok(()) => None,
        Err(Error::InvalidConfig { field, .. }) => Some(field),
        Err(e) => panic!("{e:?}"),
    }
}

#[test]
fn settings_are_checked_field_by_field() {
    let d = DeMcConfig::default;
    assert_eq!(field_of(d()), None);
    assert_eq!(
        field_of(DeMcConfig { sweeps: 0, ..d() }).as_deref(),
        Some("sweeps")
    );
    for g in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(
            field_of(DeMcConfig {
                gamma: Some(g),
                ..d()
            })
            .as_deref(),
            Some("gamma"),
            "{g}"
        );
    }
    assert_eq!(
        field_of(DeMcConfig {
            gamma: Some(1e-300),
            ..d()
        }),
        None
    );
    for (e, ok) in [
        (0.0, true),
        (0.5, true),
        (-1e-9, false),
        (f64::NAN, false),
        (f64::INFINITY, false),
    ] {
        let rel = field_of(DeMcConfig {
            epsilon: Epsilon::Relative(e),
            ..d()
        });
        let abs = field_of(DeMcConfig {
            epsilon: Epsilon::Absolute(e),
            ..d()
        });
        if ok {
            assert_eq!((rel, abs), (None, None), "{e}");
        } else {
            assert_eq!(rel.as_deref(), Some("epsilon.relative"), "{e}");
            assert_eq!(abs.as_deref(), Some("epsilon.absolute"), "{e}");
        }
    }
    assert_eq!(d().name(), "DE-MC");
    assert!(d().leaves_target_invariant());
}
