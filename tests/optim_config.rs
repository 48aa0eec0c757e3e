//! Presets hold the paper's values; every optimiser and strategy config
//! round-trips through TOML and JSON to the same results; bad configs are
//! errors naming their field.
#![allow(clippy::needless_range_loop)]

mod optim_common;

use metapf::Error;
use metapf::optim::algorithms::de::strategy::*;
use metapf::optim::algorithms::de::{
    DeConfig, MdeConfig, PhaseUnit, SelectionScore, StrategyEntry,
};
use metapf::optim::algorithms::demc::{DeMcConfig, Epsilon};
use metapf::optim::algorithms::ga::{Crossover, GaConfig};
use metapf::optim::algorithms::pso::PsoConfig;
use metapf::optim::config::{
    from_file, from_json_str, from_toml_str, to_json_string, to_toml_string,
};
use metapf::optim::{
    EarlyStop, Param, Scope, WeightOptimizer, minimize, objective::Rastrigin, presets,
};
use optim_common::{Bowls, WithPrior, run_once};

#[test]
fn de_fastslam_preset_is_the_papers() {
    let de = presets::de_fastslam();
    assert_eq!(de.strategy.name(), "DE/rand/1");
    assert_eq!(de.f, Param::Fixed(0.4));
    assert_eq!(de.cr, Param::Fixed(0.8));
    assert_eq!((de.np, de.g_max), (10, 1000));
    assert_eq!(de.early_stop, None);
    assert_eq!(de.scope, Scope::PerParticle);
}

#[test]
fn mde_fastslam2_preset_is_the_papers() {
    let m = presets::mde_fastslam2();
    let names: Vec<String> = m.strategies.iter().map(|e| e.strategy.name()).collect();
    assert_eq!(names, ["DE/best/1", "DE/best/1/LDIF", "DE/mean/HDIF-LDIF"]); // 18a, 18b, 18c
    let f1 = Param::Pool(vec![0.1, 0.2, 0.3, 0.4, 0.5]);
    let f2 = Param::Pool(vec![0.3, 0.4, 0.5, 0.6, 0.7]);
    let cr1 = Param::Pool(vec![0.8, 0.85, 0.9, 0.95, 1.0]);
    let cr2 = Param::Pool(vec![0.4, 0.5, 0.6, 0.7, 0.8]);
    assert_eq!((&m.strategies[0].f, &m.strategies[0].cr), (&f1, &cr1));
    assert_eq!((&m.strategies[1].f, &m.strategies[1].cr), (&f1, &cr1));
    assert_eq!((&m.strategies[2].f, &m.strategies[2].cr), (&f2, &cr2));
    let ranking = serde_json::to_value(&m.strategies[1].strategy).unwrap()["ranking"].clone();
    assert_eq!(ranking, "pair-mean");
    assert_eq!((m.np, m.g_max, m.selection_phase), (10, 1000, 50));
    assert_eq!(m.phase_unit, PhaseUnit::Generations);
    assert_eq!(m.score, SelectionScore::Improvement);
    assert_eq!(m.scope, Scope::PerParticle);
    // the struct defaults are the presets, so a config saying only `type` gets them
    let bare = from_toml_str("type = \"mde\"").unwrap();
    assert_eq!(
        to_json_string(bare.as_ref()).unwrap(),
        to_json_string(&m).unwrap()
    );
    let bare = from_toml_str("type = \"de\"").unwrap();
    assert_eq!(
        to_json_string(bare.as_ref()).unwrap(),
        to_json_string(&presets::de_fastslam()).unwrap()
    );
}

#[test]
fn by_name_knows_every_builtin_and_lists_them_otherwise() {
    let expect = [
        ("none", "none"),
        ("de-fastslam", "DE/rand/1"),
        (
            "mde-fastslam2",
            "MDE{DE/best/1, DE/best/1/LDIF, DE/mean/HDIF-LDIF}",
        ),
        ("pso", "PSO"),
        ("ga", "GA"),
        ("de-mc", "DE-MC"),
    ];
    for (name, display) in expect {
        let o = presets::by_name(name).unwrap();
        assert_eq!(o.name(), display);
        o.validate().unwrap();
    }
    match presets::by_name("annealing") {
        Err(Error::InvalidConfig { field, reason }) => {
            assert_eq!(field, "optimizer");
            for (name, _) in expect {
                assert!(reason.contains(name), "{reason}");
            }
        }
        other => panic!("{other:?}"),
    }
}

/// One config of every optimiser type, every strategy, non-default values.
fn zoo() -> Vec<Box<dyn WeightOptimizer>> {
    let mut strategies = builtin();
    strategies.extend(
        [DifferenceRanking::Leading, DifferenceRanking::Literal]
            .map(|ranking| Box::new(Best1Ldif { ranking }) as Box<dyn MutationStrategy>),
    );
    let mut zoo: Vec<Box<dyn WeightOptimizer>> = Vec::new();
    for (k, s) in strategies.iter().enumerate() {
        zoo.push(Box::new(DeConfig {
            strategy: s.clone(),
            f: Param::Pool(vec![0.3, 0.6]),
            cr: Param::Fixed(0.7),
            np: 8,
            g_max: 15,
            early_stop: Some(EarlyStop {
                tolerance: 1e-12,
                patience: 50,
            }),
            scope: if k % 2 == 0 {
                Scope::PerParticle
            } else {
                Scope::ParticleSet
            },
            exact_exit: k % 3 != 0,
        }));
    }
    zoo.push(Box::new(MdeConfig {
        strategies: strategies
            .iter()
            .map(|s| StrategyEntry {
                strategy: s.clone(),
                f: Param::f2(),
                cr: Param::cr2(),
            })
            .collect(),
        np: 9,
        g_max: 20,
        selection_phase: 5,
        phase_unit: PhaseUnit::FilterSteps,
        score: SelectionScore::SuccessRate,
        ..presets::mde_fastslam2()
    }));
    zoo.push(Box::new(MdeConfig {
        g_max: 30,
        selection_phase: 0,
        scope: Scope::ParticleSet,
        ..presets::mde_fastslam2()
    }));
    zoo.push(Box::new(PsoConfig {
        np: 7,
        g_max: 25,
        inertia: 0.6,
        velocity_clamp: 0.3,
        ..Default::default()
    }));
    zoo.push(Box::new(PsoConfig {
        g_max: 25,
        scope: Scope::ParticleSet,
        ..Default::default()
    }));
    zoo.push(Box::new(GaConfig {
        np: 12,
        g_max: 25,
        crossover: Crossover::Sbx { eta: 10.0 },
        mutation_rate: Some(0.4),
        elitism: 2,
        ..Default::default()
    }));
    zoo.push(Box::new(GaConfig {
        g_max: 25,
        tournament: 3,
        scope: Scope::ParticleSet,
        ..Default::default()
    }));
    zoo.push(Box::new(DeMcConfig {
        sweeps: 3,
        gamma: Some(0.9),
        epsilon: Epsilon::Absolute(1e-3),
    }));
    zoo.push(Box::new(DeMcConfig::default()));
    zoo.push(presets::by_name("none").unwrap());
    zoo
}

#[test]
fn every_config_round_trips_to_the_same_results() {
    let problem = WithPrior(Bowls::new(12, 3, 5), |g| {
        -0.5 * g.iter().map(|v| v * v).sum::<f64>()
    });
    let start = problem.0.starts.clone();
    for opt in zoo() {
        let toml = to_toml_string(opt.as_ref()).unwrap();
        let json = to_json_string(opt.as_ref()).unwrap();
        let from_toml = from_toml_str(&toml).unwrap_or_else(|e| panic!("{e}\n{toml}"));
        let from_json = from_json_str(&json).unwrap();
        assert_eq!(
            to_json_string(from_toml.as_ref()).unwrap(),
            json,
            "TOML round trip changes {}",
            opt.name()
        );
        assert_eq!(to_json_string(from_json.as_ref()).unwrap(), json);
        // same results under the same seed, over two steps (state included)
        let mut a = opt.clone();
        let mut b = from_toml;
        let mut c = from_json;
        for step in 0..2 {
            let ra = run_once(a.as_mut(), &problem, &start, 77, step);
            let rb = run_once(b.as_mut(), &problem, &start, 77, step);
            let rc = run_once(c.as_mut(), &problem, &start, 77, step);
            assert_eq!(ra.bits(), rb.bits(), "{}", opt.name());
            assert_eq!(ra.bits(), rc.bits(), "{}", opt.name());
            assert_eq!(ra.report, rb.report);
        }
        // and as minimisers
        if opt.searcher().is_some() {
            let again = from_json_str(&json).unwrap();
            let x = minimize(opt.as_ref(), &Rastrigin, &[(-5.12, 5.12); 4], 3, 2_000).unwrap();
            let y = minimize(again.as_ref(), &Rastrigin, &[(-5.12, 5.12); 4], 3, 2_000).unwrap();
            assert_eq!(x, y, "{}", opt.name());
        }
    }
}

#[test]
fn config_files_load_by_extension() {
    let dir = std::env::temp_dir().join(format!("metapf-optim-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let t = dir.join("mde.toml");
    std::fs::write(&t, to_toml_string(&presets::mde_fastslam2()).unwrap()).unwrap();
    assert_eq!(
        from_file(&t).unwrap().name(),
        presets::mde_fastslam2().name()
    );
    let j = dir.join("pso.json");
    std::fs::write(&j, "{\"type\": \"pso\", \"np\": 5}").unwrap();
    assert_eq!(from_file(&j).unwrap().name(), "PSO");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "type = ").unwrap();
    assert!(matches!(from_file(&bad), Err(Error::File { .. })));
    assert!(matches!(
        from_file(dir.join("missing.toml")),
        Err(Error::File { .. })
    ));
    assert!(matches!(
        from_file(dir.join("x.yaml")),
        Err(Error::File { .. })
    ));
    let invalid = dir.join("invalid.json");
    std::fs::write(&invalid, "{\"type\": \"de\", \"g_max\": 0}").unwrap();
    // a parsed config that is wrong: the file's name and the field path
    let e = from_file(&invalid).unwrap_err();
    assert!(
        matches!(&e, Error::File { path, .. } if path.ends_with("invalid.json")),
        "{e:?}"
    );
    assert!(e.to_string().contains("invalid config `g_max`"), "{e}");
    let cause = std::error::Error::source(&e).and_then(|c| c.downcast_ref::<Error>());
    assert!(
        matches!(cause, Some(Error::InvalidConfig { field, .. }) if field == "g_max"),
        "{cause:?}"
    );
    let nested = dir.join("nested.toml");
    std::fs::write(&nested, "type = \"mde\"\n[[strategies]]\ncr = 1.5\n").unwrap();
    let shown = from_file(&nested).unwrap_err().to_string();
    assert!(
        shown.contains("nested.toml") && shown.contains("`strategies[0].cr`"),
        "{shown}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn field_of(toml: &str) -> (String, String) {
    match from_toml_str(toml) {
        Err(Error::InvalidConfig { field, reason }) => (field, reason),
        other => panic!("expected InvalidConfig for {toml:?}, got {other:?}"),
    }
}

#[test]
fn bad_configs_name_their_field() {
    // unknown optimiser type: the known ones are listed
    let (f, r) = field_of("type = \"simulated-annealing\"");
    assert_eq!(f, "type");
    for known in ["de", "mde", "pso", "ga", "de-mc", "none"] {
        assert!(r.contains(&format!("`{known}`")), "{r}");
    }
    // unknown strategy type, nested
    let (f, r) = field_of(
        "type = \"mde\"\n[[strategies]]\nstrategy = { type = \"best/1\" }\n[[strategies]]\nstrategy = { type = \"rand/3\" }",
    );
    assert_eq!(f, "strategies[1].strategy.type");
    assert!(r.contains("`rand/2`") && r.contains("`best/1-ldif`"), "{r}");
    // NP too small for the strategy (needs NP >= k+1)
    let (f, r) = field_of("type = \"de\"\nnp = 5\nstrategy = { type = \"rand/2\" }");
    assert_eq!(f, "np");
    assert!(r.contains("NP >= 6"), "{r}");
    let (f, r) = field_of("type = \"mde\"\nnp = 5");
    assert_eq!(f, "np");
    assert!(r.contains("strategies[2]"), "{r}"); // 18c needs NP >= 6
    // F outside [0, 2]
    assert_eq!(field_of("type = \"de\"\nf = 2.5").0, "f");
    assert_eq!(field_of("type = \"de\"\nf = -0.1").0, "f");
    assert_eq!(
        field_of("type = \"mde\"\n[[strategies]]\n[[strategies]]\nf = [0.5, 2.1]").0,
        "strategies[1].f[1]"
    );
    // CR outside [0, 1]
    assert_eq!(field_of("type = \"de\"\ncr = 1.01").0, "cr");
    let toml = "type = \"mde\"\n[[strategies]]\n[[strategies]]\n[[strategies]]\ncr = 1.5";
    assert_eq!(
        field_of(toml),
        (
            "strategies[2].cr".to_string(),
            "must be in [0, 1], got 1.5".to_string()
        )
    );
    // an empty pool
    assert_eq!(field_of("type = \"de\"\ncr = []").0, "cr");
    assert_eq!(
        field_of("type = \"mde\"\n[[strategies]]\nf = []").0,
        "strategies[0].f"
    );
    // G_max 0
    for t in ["de", "mde", "pso", "ga"] {
        assert_eq!(field_of(&format!("type = \"{t}\"\ng_max = 0")).0, "g_max");
    }
    // no strategies at all
    assert_eq!(field_of("type = \"mde\"\nstrategies = []").0, "strategies");
    // misspelt fields and wrong value types are named too
    assert_eq!(field_of("type = \"de\"\ng_mx = 10").0, "g_mx");
    assert_eq!(field_of("type = \"de\"\nnp = \"ten\"").0, "np");
    assert_eq!(field_of("type = \"de\"\nscope = \"all\"").0, "scope");
    assert_eq!(
        field_of("type = \"mde\"\nphase_unit = \"epochs\"").0,
        "phase_unit"
    );
    assert_eq!(field_of("np = 10").0, "type");
    // other optimisers' own fields
    assert_eq!(
        field_of("type = \"pso\"\nvelocity_clamp = 0").0,
        "velocity_clamp"
    );
    assert_eq!(field_of("type = \"ga\"\nelitism = 10").0, "elitism");
    assert_eq!(
        field_of("type = \"ga\"\ncrossover = { kind = \"sbx\", eta = -1 }").0,
        "crossover.eta"
    );
    assert_eq!(field_of("type = \"de-mc\"\nsweeps = 0").0, "sweeps");
    assert_eq!(
        field_of("type = \"de-mc\"\nepsilon = { relative = -1 }").0,
        "epsilon.relative"
    );
    assert_eq!(
        field_of("type = \"de\"\nearly_stop = { tolerance = 0.0, patience = 0 }").0,
        "early_stop.patience"
    );
    // syntax errors and JSON
    assert!(matches!(
        from_toml_str("type = "),
        Err(Error::InvalidConfig { .. })
    ));
    assert!(
        matches!(from_json_str("{\"type\": \"de\", \"cr\": 7}"), Err(Error::InvalidConfig { field, .. }) if field == "cr")
    );
    assert!(
        matches!(from_json_str("[1, 2]"), Err(Error::InvalidConfig { field, .. }) if field == "type")
    );
}

/// PSO's own checks at their edges: a swarm needs two members, and each
/// coefficient must be finite and non-negative (0 allowed).
#[test]
fn pso_refuses_a_lone_member_and_negative_or_nan_coefficients() {
    let (f, r) = field_of("type = \"pso\"\nnp = 1");
    assert_eq!(f, "np");
    assert!(r.contains("at least 2"), "{r}");
    assert!(from_toml_str("type = \"pso\"\nnp = 2").is_ok());
    for c in ["inertia", "cognitive", "social"] {
        assert_eq!(field_of(&format!("type = \"pso\"\n{c} = -0.5")).0, c);
        assert_eq!(field_of(&format!("type = \"pso\"\n{c} = nan")).0, c);
        assert_eq!(field_of(&format!("type = \"pso\"\n{c} = inf")).0, c);
        assert!(from_toml_str(&format!("type = \"pso\"\n{c} = 0.0")).is_ok());
    }
}

/// GA's own checks at their edges: two rows at least, a mutation step
/// that is finite and non-negative, a BLX α ≥ 0 and an SBX η > 0.
#[test]
fn ga_refuses_a_lone_row_and_bad_operator_parameters() {
    let (f, r) = field_of("type = \"ga\"\nnp = 1\nelitism = 0");
    assert_eq!(f, "np");
    assert!(r.contains("at least 2"), "{r}");
    assert!(from_toml_str("type = \"ga\"\nnp = 2").is_ok());
    for v in ["-0.1", "nan", "inf"] {
        assert_eq!(
            field_of(&format!("type = \"ga\"\nmutation_sd = {v}")).0,
            "mutation_sd"
        );
        let blx = format!("type = \"ga\"\ncrossover = {{ kind = \"blx\", alpha = {v} }}");
        assert_eq!(field_of(&blx).0, "crossover.alpha");
    }
    assert!(from_toml_str("type = \"ga\"\nmutation_sd = 0.0").is_ok());
    assert!(from_toml_str("type = \"ga\"\ncrossover = { kind = \"blx\", alpha = 0.0 }").is_ok());
    let sbx0 = "type = \"ga\"\ncrossover = { kind = \"sbx\", eta = 0.0 }";
    assert_eq!(field_of(sbx0).0, "crossover.eta");
}

#[test]
fn field_paths_do_not_depend_on_key_order_and_nan_is_named() {
    // TOML `nan` reaches validation as NaN and is reported with its field
    assert_eq!(
        field_of("type = \"de\"\nf = nan"),
        ("f".to_string(), "must be in [0, 2], got NaN".to_string())
    );
    assert_eq!(
        field_of("type = \"mde\"\n[[strategies]]\ncr = [0.5, nan]").0,
        "strategies[0].cr[1]"
    );
    // the tag after the other keys: the path is still found
    let (f, r) = field_of("np = \"ten\"\ntype = \"de\"");
    assert_eq!(f, "np");
    assert!(r.contains("expected usize"), "{r}");
    assert_eq!(
        field_of("type = \"mde\"\n[[strategies]]\nstrategy = { f = 3, type = \"rand/3\" }").0,
        "strategies[0].strategy.type"
    );
    // JSON takes the same path, whatever the key order
    for json in [
        r#"{"type": "mde", "strategies": [{}, {"f": "x"}]}"#,
        r#"{"strategies": [{}, {"f": "x"}], "type": "mde"}"#,
    ] {
        match from_json_str(json) {
            Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "strategies[1].f"),
            other => panic!("{other:?}"),
        }
    }
    // a syntax error gives its line
    match from_toml_str("type = \"de\"\nnp = ") {
        Err(Error::InvalidConfig { field, reason }) => {
            assert_eq!(field, "toml");
            assert!(reason.starts_with("line 2: "), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn an_unknown_type_names_the_registered_tags_and_asks_for_the_crate() {
    use metapf::optim::config::from_toml_str;
    for (toml, field) in [
        ("type = \"rrhc\"", "type"),
        (
            "type = \"de\"\nstrategy = { type = \"rand-to-nowhere/1\" }",
            "strategy",
        ),
    ] {
        let e = from_toml_str(toml).unwrap_err();
        let Error::InvalidConfig { field: f, reason } = &e else {
            panic!("{toml}: {e}");
        };
        assert!(f.starts_with(field), "{toml}: field {f}");
        assert!(reason.contains("unknown variant"), "{reason}");
        // the registry's own tags are listed ...
        let known = if field == "type" { "`mde`" } else { "`best/1`" };
        assert!(reason.contains(known), "{reason}");
        // ... and the likely cause named
        assert!(
            reason.contains("must be linked into this binary"),
            "{reason}"
        );
    }
}
