//! Every example's default command succeeds (exit status 0). Victoria Park
//! runs its default filter list (EKF-SLAM included) on the first 60 s of the
//! log, the full run taking minutes; it is skipped, with a message, when
//! the data set is not at `../shared/data/victoria-park`.
//!
//! The examples are the binaries `cargo test` builds beside this test
//! (`target/<profile>/examples/`); run this test through `cargo test` (a
//! `--test example_defaults` alone does not build them, and the test says
//! so).

use std::path::PathBuf;
use std::process::Command;

fn example(name: &str) -> PathBuf {
    // target/<profile>/deps/example_defaults-<hash> -> target/<profile>/examples/<name>
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().parent().unwrap().join("examples");
    let p = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    assert!(
        p.is_file(),
        "{} is not built: run `cargo test` (which builds the examples) or `cargo build --examples` \
         with the same profile",
        p.display()
    );
    p
}

fn succeeds(name: &str, args: &[&str]) {
    let out = Command::new(example(name))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{name} {args:?}: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn every_example_default_command_succeeds() {
    for name in [
        "bearings_only",
        "custom_optimizer",
        "fastslam",
        "largemap",
        "linear_gaussian",
        "strategies",
        "ungm",
    ] {
        succeeds(name, &[]);
    }
}

#[test]
fn victoria_park_default_filters_succeed_on_a_minute_of_the_log() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/victoria-park");
    if !data.join("measurements.dat").is_file() {
        eprintln!("skipped: no Victoria Park data at {}", data.display());
        return;
    }
    let out = Command::new(example("victoria_park"))
        .args(["--seconds", "60"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    // every filter of the default list ran, EKF-SLAM included
    let summary = stdout.lines().last().unwrap();
    for key in ["dr", "fs1", "fs2", "de", "mde", "ekf"] {
        assert!(summary.contains(&format!(" {key}_rmse=")), "{summary}");
    }
}

/// `victoria_park --svg` into a directory that does not exist fails before
/// any filter runs (and before the data are read), naming the path.
#[test]
fn victoria_park_refuses_an_unwritable_svg_up_front() {
    let out = Command::new(example("victoria_park"))
        .args(["--svg", "/no/such/dir/paths.svg", "--data", "/no/such/data"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--svg /no/such/dir/paths.svg"), "{err}");
    assert!(!String::from_utf8_lossy(&out.stdout).contains("Victoria Park"));
}
