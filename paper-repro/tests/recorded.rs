//! An experiment on recorded data (`configs/victoria-park-quick.toml`, the
//! first 120 s of the Victoria Park log): every output, the metric against an
//! independent recomputation, the association counts, thread-count
//! independence, and bad input naming its field. The data is read from
//! `../shared/data/victoria-park`; without it each test prints a message
//! and returns.

mod common;

use common::{command, read, tmp};
use metapf::metrics::align::aligned_error;
use paper_repro::config::ConfigSource;
use paper_repro::record::{Overrides, RunRecord, Series, read_jsonl};
use paper_repro::report::RUN_INFO_MARKER;
use paper_repro::{RunOptions, run};
use std::path::{Path, PathBuf};

fn data_dir() -> Option<PathBuf> {
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/data/victoria-park"
    ));
    if dir.join("inputs.dat").exists() {
        Some(dir.to_path_buf())
    } else {
        eprintln!(
            "skipping: Victoria Park data not found at {}",
            dir.display()
        );
        None
    }
}

fn options(out: &Path, data: &Path, threads: usize) -> RunOptions {
    RunOptions {
        config: ConfigSource::parse("victoria-park-quick"),
        overrides: Overrides {
            data: Some(data.display().to_string()),
            ..Overrides::default()
        },
        out: out.to_path_buf(),
        threads: Some(threads),
        shard: None,
        quiet: true,
        resume: false,
    }
}

fn records(dir: &Path) -> Vec<RunRecord> {
    read_jsonl::<RunRecord>(&dir.join("runs.jsonl")).unwrap()
}

#[test]
fn recorded_data_runs_end_to_end_with_its_metric_and_counts() {
    let Some(data) = data_dir() else { return };
    let out = tmp("recorded", "quick");
    let out = out.join("out");
    run(&options(&out, &data, 2)).unwrap();
    for f in [
        "REPORT.md",
        "runs.jsonl",
        "series.jsonl",
        "victoria-park.csv",
        "victoria-park.md",
        "fig1_map.svg",
        "fig2_paths.svg",
        "fig3_robot_pe.svg",
        "fig6_rmse_per_run.svg",
        "manifest.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // no true map: no landmark figure, no paper tables
    assert!(!out.join("fig4_landmark_pe.svg").exists());
    assert!(!out.join("table2.csv").exists());

    let recs = records(&out);
    // FastSLAM 2.0 at 5, 10, 20 and MDE at 5, 10: 2 runs each; EKF-SLAM once
    assert_eq!(recs.len(), 3 * 2 + 2 * 2 + 1);
    for r in &recs {
        let a = r.association.expect("every filter reports its association");
        let sum = a.matched + a.new + a.rejected;
        assert!(
            (sum - a.measurements).abs() < 1e-9 * a.measurements,
            "{}",
            r.algorithm
        );
        assert!(a.measurements > 0.0);
        let max = r.max_error.expect("recorded data has a max error");
        assert!(r.robot_rmse > 0.0 && r.robot_rmse <= max, "RMS <= max");
        assert!(r.cpu_s.is_some_and(|c| c > 0.0), "{}", r.algorithm);
        assert!(r.landmark_rmse.is_nan(), "no true map");
        assert_eq!(
            (r.nees_mean, r.nees_median),
            (None, None),
            "no NEES against GPS"
        );
    }
    // the metric, recomputed from the figure runs' series: the aligned
    // path against the reference has the record's RMSE, and aligning it
    // again changes nothing (the fit is already applied)
    let series: Vec<Series> = read_jsonl(&out.join("series.jsonl")).unwrap();
    assert_eq!(series.len(), 2);
    for s in &series {
        let r = recs
            .iter()
            .find(|r| r.algorithm == s.algorithm && r.particles == s.particles && r.run == s.run)
            .unwrap();
        let err: Vec<f64> = s
            .estimate
            .iter()
            .zip(&s.truth)
            .map(|(e, t)| ((e[0] - t[0]).powi(2) + (e[1] - t[1]).powi(2)).sqrt())
            .collect();
        let rmse = (err.iter().map(|e| e * e).sum::<f64>() / err.len() as f64).sqrt();
        assert!(
            (rmse - r.robot_rmse).abs() < 1e-9,
            "{rmse} vs {}",
            r.robot_rmse
        );
        let max = err.iter().copied().fold(0.0, f64::max);
        assert!((max - r.max_error.unwrap()).abs() < 1e-9);
        let v = |p: &[[f64; 2]]| -> Vec<metapf::nalgebra::Vector2<f64>> {
            p.iter()
                .map(|q| metapf::nalgebra::Vector2::new(q[0], q[1]))
                .collect()
        };
        let again = aligned_error(&v(&s.estimate), &v(&s.truth)).unwrap();
        assert!(again.transform.angle.abs() < 1e-9 && again.transform.translation.norm() < 1e-6);
    }
    let report = read(&out.join("REPORT.md"));
    for needle in [
        "### Error against the reference (recorded data)",
        "### At equal CPU cost",
        "### Data association",
        "- Data: the recorded log",
        "No floor on recorded data",
    ] {
        assert!(report.contains(needle), "REPORT lacks {needle:?}");
    }
    assert!(!report.contains("- Simulator:"));
}

#[test]
fn recorded_results_do_not_depend_on_the_thread_count() {
    let Some(data) = data_dir() else { return };
    let base = tmp("recorded", "threads");
    let (one, two) = (base.join("one"), base.join("two"));
    run(&options(&one, &data, 1)).unwrap();
    run(&options(&two, &data, 2)).unwrap();
    // as JSON: NaN (no landmark RMSE) is not equal to itself
    let untimed = |d: &Path| -> Vec<String> {
        records(d)
            .iter()
            .map(|r| serde_json::to_string(&r.without_timing()).unwrap())
            .collect()
    };
    assert_eq!(untimed(&one), untimed(&two));
    assert_eq!(
        read(&one.join("series.jsonl")),
        read(&two.join("series.jsonl"))
    );
    // the report differs only in the timing columns
    let body = |d: &Path| {
        read(&d.join("REPORT.md"))
            .split(RUN_INFO_MARKER)
            .next()
            .unwrap()
            .split("### Error against the reference")
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(body(&one), body(&two));
}

#[test]
fn bad_recorded_input_names_its_field() {
    let base = tmp("recorded", "bad");
    let missing = base.join("no-such-dir");
    let out = base.join("out");
    let o = command(
        &[
            "--config",
            "victoria-park-quick",
            "--data",
            missing.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        &[],
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--data") && err.contains("no-such-dir"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");

    // a map for recorded data, a data set for a simulation: each refused by name
    for (config, flag, value) in [
        ("victoria-park-quick", "--map", "builtin"),
        ("quick", "--data", "x"),
    ] {
        let args = [
            "--config",
            config,
            flag,
            value,
            "--out",
            out.to_str().unwrap(),
        ];
        let o = command(&args, &[]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(flag), "{err}");
    }

    // config files: both [data] and [sim]; an unknown reader; a bad log field
    let quick = common::builtin("victoria-park-quick");
    for (name, text, field) in [
        (
            "both.toml",
            format!("{quick}\n[sim]\npreset = \"paper\"\n"),
            "sim",
        ),
        (
            "reader.toml",
            quick.replace("reader = \"victoria-park\"", "reader = \"kitti\""),
            "data.reader",
        ),
        (
            "field.toml",
            quick.replace("seconds = 120.0", "seconds = 120.0\nrange_max = -1.0"),
            "range_max",
        ),
        (
            "unknown.toml",
            quick.replace("seconds = 120.0", "seconds = 120.0\nsecond = 3"),
            "second",
        ),
    ] {
        let cfg = base.join(name);
        std::fs::write(&cfg, text).unwrap();
        let mut args = vec![
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        let dir;
        if let Some(d) = data_dir() {
            dir = d.display().to_string();
            args.extend(["--data", dir.as_str()]);
        } else if field == "range_max" || field == "second" {
            continue; // checked after the data are found
        }
        let o = command(&args, &[]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(field), "{name}: {err}");
        assert!(!out.exists(), "{name}: nothing written");
    }
}

/// The experiment's identity knows the data by content: the same files
/// under another spelling of the directory give the same identity, a copy
/// with one changed byte another.
#[test]
fn the_identity_follows_the_data_not_its_path() {
    let Some(data) = data_dir() else { return };
    let identity = |dir: &Path| {
        let exp = paper_repro::config::Experiment::load(
            &ConfigSource::parse("victoria-park-quick"),
            &Overrides {
                data: Some(dir.display().to_string()),
                ..Overrides::default()
            },
        )
        .unwrap();
        let p = paper_repro::execute::prepare(&exp).unwrap();
        paper_repro::manifest::Identity::new(&exp, &p.map_data, None, (1, 1)).experiment_sha256
    };
    let here = identity(&data);
    assert_eq!(here, identity(&data.join("..").join("victoria-park")));
    let copy = tmp("recorded", "copy");
    for f in ["inputs.dat", "measurements.dat", "gps.dat"] {
        std::fs::copy(data.join(f), copy.join(f)).unwrap();
    }
    assert_eq!(
        here,
        identity(&copy),
        "a byte-identical copy is the same data"
    );
    let gps = copy.join("gps.dat");
    let mut text = read(&gps);
    text.push('\n');
    std::fs::write(&gps, text).unwrap();
    assert_ne!(here, identity(&copy), "changed data, another experiment");
}
