//! The external crate's three optimisers pass metapf's conformance kit and run in
//! the UNGM filter, in FastSLAM 2.0 and in paper-repro from a TOML config.

use external_optimizer::{Annealing, OnePlusLambda, RandToBest2};
use metapf::optim::config::from_toml_str;
use metapf::optim::testing::check_optimizer;
use metapf::prelude::*;
use metapf::rng::purpose;

fn rand_to_best2() -> DeConfig {
    DeConfig { strategy: Box::new(RandToBest2 {}), np: 8, g_max: 5, ..Default::default() }
}

#[test]
fn all_three_pass_the_conformance_kit() {
    check_optimizer(
        &Annealing::default(),
        &[("type = \"sa\"\ncooling = 1.5", "cooling"), ("type = \"sa\"\nsteps = 0", "steps")],
    );
    check_optimizer(
        &rand_to_best2(),
        &[("type = \"de\"\nnp = 5\nstrategy = { type = \"rand-to-best/2\" }", "np")],
    );
    let scoped = DeConfig { scope: Scope::ParticleSet, ..rand_to_best2() };
    check_optimizer(&scoped, &[]);
    check_optimizer(
        &OnePlusLambda::default(),
        &[
            ("type = \"one-plus-lambda\"\nsigma = 0", "sigma"),
            ("type = \"one-plus-lambda\"\nnp = 1", "np"),
            ("type = \"one-plus-lambda\"\ng_max = 0", "g_max"),
        ],
    );
    check_optimizer(&OnePlusLambda { scope: Scope::ParticleSet, ..Default::default() }, &[]);
}

#[test]
fn all_three_run_in_the_ungm_filter_from_toml() {
    let (model, mut rng) = (Ungm::default(), stream(5, &[purpose::DATA]));
    let (_, ys) = model.simulate(20, &mut rng);
    for toml in [
        "type = \"sa\"\nsteps = 10",
        "type = \"de\"\ng_max = 4\nstrategy = { type = \"rand-to-best/2\" }",
        "type = \"one-plus-lambda\"\ng_max = 4",
    ] {
        let opt = from_toml_str(toml).unwrap();
        let mut pf =
            FilterBuilder::new(Ungm::default()).particles(40).seed(9).optimizer(opt).build().unwrap();
        let (steps, est) = pf.run(&ys, |x| *x).unwrap();
        assert_eq!(est.len(), ys.len());
        assert!(est.iter().all(|x| x.is_finite()), "{toml}");
        let moved: usize = steps.iter().filter_map(|s| s.optimizer.as_ref()).map(|r| r.moved).sum();
        assert!(moved > 0, "{toml}: no particle moved in 20 steps");
    }
}

#[test]
fn all_three_run_in_fastslam2_through_paper_repro() {
    let dir = std::env::temp_dir().join(format!("external-optimizer-{}", std::process::id()));
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/sa.toml");
    let code = paper_repro::cli::main_with_args([
        "paper-repro",
        "--config",
        config,
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    let runs = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    for name in ["SA-FastSLAM", "DE rand-to-best/2", "(1+7)-ES-FastSLAM", "Iterated FastSLAM 2.0"] {
        assert!(runs.lines().any(|l| l.contains(name) && l.contains("\"robot_rmse\":")), "{name} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}

mod proposal {
    use external_optimizer::IteratedProposal;
    use metapf::nalgebra::{Matrix2, Matrix3, Vector2};
    use metapf::slam::estimators::fastslam::fs2::ProposalGaussians;
    use metapf::slam::estimators::fastslam::proposal::{
        ObservationContext, PoseProposal, Proposed, RefinedProposal,
    };
    use metapf::slam::log::Measurement;
    use metapf::slam::maps::store::Landmark;
    use metapf::slam::simulation::sensor::observe;
    use metapf::slam::simulation::vehicle::Pose;

    fn scan(truth: &Pose, lms: &[Landmark]) -> Vec<Measurement> {
        let z = |(k, lm): (usize, &Landmark)| {
            let m = observe(truth, &lm.mean);
            Measurement { range: m[0], bearing: m[1], id: Some(k) }
        };
        lms.iter().enumerate().map(z).collect()
    }

    /// Runs `proposal` on the prior `(x0, p0)` as the filter does: what it leaves.
    fn run(
        proposal: &dyn PoseProposal,
        obs: &ObservationContext<'_>,
        x0: Pose,
        p0: Matrix3<f64>,
    ) -> (Pose, Proposed) {
        let (mut x, mut p) = (x0, p0);
        let mut out = Proposed {
            gaussians: ProposalGaussians { prior: (x0, p0), proposal: (x0, p0) },
            ..Default::default()
        };
        proposal.observe(&mut x, &mut p, obs, &mut out);
        assert!(!out.failed && p == Matrix3::zeros());
        (x, out)
    }

    fn landmark(x: f64, y: f64) -> Landmark {
        Landmark::new(Vector2::new(x, y), Matrix2::new(0.04, 0.01, 0.01, 0.09), 0)
    }

    /// A prior pose Gaussian, a scan, its matches and `R`.
    type Setup = ((Pose, Matrix3<f64>), Vec<Measurement>, Vec<(usize, usize)>, Matrix2<f64>);

    /// A wide prior pose Gaussian and the scan of `lms` (keys 0, 1, …) from a pose away from its mean.
    fn setup(lms: &[Landmark]) -> Setup {
        let prior =
            (Pose::new(1.0, -2.0, 0.3), Matrix3::new(0.5, 0.1, 0.02, 0.1, 0.8, -0.03, 0.02, -0.03, 0.02));
        let matched = (0..lms.len()).map(|k| (k, k)).collect();
        (prior, scan(&Pose::new(1.6, -2.7, 0.42), lms), matched, Matrix2::new(0.01, 0.0, 0.0, 3e-4))
    }

    fn context<'a>(
        z: &'a [Measurement],
        matched: &'a [(usize, usize)],
        lms: &'a [Landmark],
        r: &'a Matrix2<f64>,
    ) -> ObservationContext<'a> {
        ObservationContext { z, matched, landmarks: lms, new_features: 0, r, seed: 4, event: 17, particle: 3 }
    }

    /// With one feature, one joint update is FastSLAM 2.0's sequential refinement: the same
    /// proposal Gaussian, the same draw from the same stream and the same weight (to rounding).
    #[test]
    fn one_iteration_on_one_feature_is_fastslam2s_refinement() {
        let lms = [landmark(8.0, 3.0)];
        let ((x0, p0), z, matched, r) = setup(&lms);
        let obs = context(&z, &matched, &lms, &r);
        let (xa, a) = run(&IteratedProposal { iterations: 1 }, &obs, x0, p0);
        let (xb, b) = run(&RefinedProposal, &obs, x0, p0);
        let (ma, ca) = a.gaussians.proposal;
        let (mb, cb) = b.gaussians.proposal;
        assert!((ma - mb).abs().max() < 1e-12 && (ca - cb).abs().max() < 1e-12, "{ma} {ca} vs {mb} {cb}");
        assert!((xa - xb).abs().max() < 1e-9, "{xa} vs {xb}");
        assert!((a.log_weight - b.log_weight).abs() < 1e-8, "{} vs {}", a.log_weight, b.log_weight);
        assert_eq!(a.lin.len(), 1);
    }

    /// The iterations are Gauss–Newton steps to the mode of prior × linearised likelihood: on a
    /// near, strongly nonlinear pair of features they converge (one more step moves the mean by
    /// less than 1e-9), and the converged mean differs from the one-step update.
    #[test]
    fn iterations_converge_to_a_fixed_point() {
        let lms = [landmark(3.0, 0.0), landmark(-1.0, 2.0)];
        let ((x0, p0), z, matched, r) = setup(&lms);
        let obs = context(&z, &matched, &lms, &r);
        let mean = |n| run(&IteratedProposal { iterations: n }, &obs, x0, p0).1.gaussians.proposal.0;
        let (one, ten, eleven) = (mean(1), mean(10), mean(11));
        assert!((ten - eleven).abs().max() < 1e-9, "{ten} vs {eleven}");
        assert!((one - ten).abs().max() > 1e-3, "{one} vs {ten}");
    }

    #[test]
    fn a_zero_iteration_count_is_refused_naming_the_field() {
        let cfg = metapf::slam::config::SlamConfig {
            proposal: Some(Box::new(IteratedProposal { iterations: 0 })),
            ..Default::default()
        };
        match cfg.validate() {
            Err(metapf::Error::InvalidConfig { field, .. }) => assert_eq!(field, "proposal.iterations"),
            other => panic!("{other:?}"),
        }
    }
}

/// This crate's ES and strategy compared in the arena from a config alone:
/// the arena's code knows neither (this test binary links the crate, as
/// `arena-ext` does).
#[test]
fn the_arena_compares_this_crates_optimisers_from_a_config() {
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/arena.toml");
    let text = std::fs::read_to_string(config).unwrap();
    // a smaller run of the same config: fewer functions and instances
    let text = text
        .replace("functions = [1, 2, 3, 4, 5, 6]", "functions = [1, 3]")
        .replace("instances = [1, 2, 3]", "instances = [1]")
        .replace("runs = 3", "runs = 2");
    let dir = std::env::temp_dir().join(format!("ext-arena-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("arena.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = arena::run::run(&arena::run::Options {
        config: arena::config::Source::File(cfg),
        out: dir.join("out"),
        threads: Some(2),
        shard: None,
        quiet: true,
        resume: false,
        exe: None,
    })
    .unwrap();
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    for label in ["DE/rand-to-best/2", "(1+λ)-ES", "rand-to-best/2"] {
        assert!(report.contains(label), "{label} not in the report:\n{report}");
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().filter(|l| l.contains("(1+λ)-ES")).count(), 4); // 2 functions x 2 D
    let _ = std::fs::remove_dir_all(&dir);
}
