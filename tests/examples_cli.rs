//! The examples' shared command-line pieces (`examples/common/cli.rs`):
//! `--optimizer NAME|FILE` and the count parser behind `--runs`,
//! `--particles`, `--steps`.

#[path = "../examples/common/cli.rs"]
mod cli;

use metapf::Error;

#[test]
fn counts_refuse_zero_and_junk() {
    assert_eq!(cli::positive("1"), Ok(1));
    assert_eq!(cli::positive("250"), Ok(250));
    assert_eq!(cli::positive("0"), Err("must be at least 1".to_string()));
    assert!(cli::positive("-3").unwrap_err().contains("`-3`"));
    assert!(cli::positive("ten").unwrap_err().contains("`ten`"));
}

#[test]
fn optimizer_takes_a_preset_name_or_a_file() {
    assert!(cli::optimizer("none").unwrap().is_none());
    assert_eq!(cli::optimizer("pso").unwrap().unwrap().name(), "PSO");
    match cli::optimizer("annealing") {
        Err(Error::InvalidConfig { field, reason }) => {
            assert_eq!(field, "optimizer");
            assert!(reason.contains("de-fastslam"), "{reason}");
        }
        other => panic!("{other:?}"),
    }

    let dir = std::env::temp_dir().join(format!("metapf-examples-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("de.toml");
    std::fs::write(&good, "type = \"de\"\nnp = 12\n").unwrap();
    let de = cli::optimizer(good.to_str().unwrap()).unwrap().unwrap();
    assert_eq!(de.name(), "DE/rand/1");
    // a config error inside the file names the file, the field and the value
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "type = \"de\"\nf = nan\n").unwrap();
    let e = cli::optimizer(bad.to_str().unwrap()).unwrap_err();
    let shown = e.to_string();
    assert!(matches!(e, Error::File { .. }), "{e:?}");
    assert!(
        shown.contains("bad.toml") && shown.contains("`f`") && shown.contains("NaN"),
        "{shown}"
    );
    // a missing file is a file error, not an unknown preset
    let missing = dir.join("missing.toml");
    assert!(matches!(
        cli::optimizer(missing.to_str().unwrap()),
        Err(Error::File { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_error_is_a_failing_exit_status() {
    use std::process::ExitCode;
    assert_eq!(cli::exit(Ok::<(), Error>(())), ExitCode::SUCCESS);
    let e = Error::config("particles", "must be at least 1");
    assert_eq!(cli::exit(Err(e)), ExitCode::FAILURE);
}

#[test]
fn sizes_beyond_the_machine_are_refused_naming_the_option() {
    // `ungm --runs 1e9`, `largemap --landmarks 1e11`: lower bounds of
    // their memory, far beyond any machine
    let e = metapf::memory::fits(
        "--runs",
        1_000_000_000_000u128,
        16_000_000_000_000_000,
        "16 bytes a run",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("--runs") && e.contains("16.0 PB") && e.contains("this machine's"),
        "{e}"
    );
    assert!(metapf::memory::fits("--runs", 20, 20 * 16, "16 bytes a run").is_ok());
    assert!(metapf::memory::machine_memory() > 0);
}

#[test]
fn a_course_with_no_length_is_refused() {
    use metapf::slam::maps::map::Map;
    use metapf::slam::simulation::sim::{SimConfig, simulate};
    use nalgebra::Vector2;
    let map = Map::new(vec![Vector2::new(10.0, 10.0)], vec![Vector2::zeros()]).unwrap();
    let log = simulate(&map, &SimConfig::paper(), 1).unwrap();
    let e = cli::course_has_length(&log, "one.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("one.csv") && e.contains("no length"), "{e}");
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 1).unwrap();
    cli::course_has_length(&log, "builtin").unwrap();
}

#[test]
fn a_json_optimizer_with_a_duplicate_key_is_refused() {
    assert!(cli::no_duplicate_keys(r#"{"type":"de","np":12,"f":0.5}"#).is_ok());
    let e = cli::no_duplicate_keys(r#"{"type":"de","np":12,"np":40}"#).unwrap_err();
    assert!(e.contains("duplicate key `np`"), "{e}");
    let e = cli::no_duplicate_keys(r#"{"a":{"b":1,"b":2}}"#).unwrap_err();
    assert!(e.contains("`a.b`"), "{e}");
    let dir = std::env::temp_dir().join(format!("metapf-examples-dup-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("de.json");
    std::fs::write(&p, r#"{"type":"de","np":12,"np":40}"#).unwrap();
    let e = cli::optimizer(p.to_str().unwrap()).unwrap_err().to_string();
    assert!(
        e.contains("de.json") && e.contains("duplicate key `np`"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
