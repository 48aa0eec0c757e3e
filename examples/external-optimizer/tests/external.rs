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
    for name in ["SA-FastSLAM", "DE rand-to-best/2", "(1+7)-ES-FastSLAM"] {
        assert!(runs.lines().any(|l| l.contains(name) && l.contains("\"robot_rmse\":")), "{name} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}
