//! Tables, figures and report from synthetic run records (no filter runs):
//! checks the numbers the tables print against hand-computed statistics.

use paper_repro::config::{ConfigSource, Experiment};
use paper_repro::jobs::job_list;
use paper_repro::record::{Machine, MapData, Overrides, RunInfo, RunRecord, Series, write_jsonl};
use std::path::PathBuf;

const CFG: &str = r#"
name = "synthetic"
description = "synthetic records"
runs = 3
particles = [10, 30]
sim = { preset = "paper" }
[figures]
particles = 10
[sweep]
particles = [5, 10]
runs = 2
[[algorithms]]
name = "Base"
paper_robot_rmse = [2.0, 1.0]
paper_landmark_rmse = [1.0, 0.5]
[[algorithms]]
name = "Better"
paper_robot_rmse = [1.0, 0.5]
"#;

fn out_dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn record(alg: &str, p: usize, k: usize, rmse: f64) -> RunRecord {
    RunRecord {
        algorithm: alg.into(),
        particles: p,
        run: k,
        data_seed: k as u64,
        filter_seed: 0,
        optimizer: None,
        robot_rmse: rmse,
        landmark_rmse: rmse / 2.0,
        map_size: 3,
        nees_mean: Some(3.0),
        nees_median: Some(2.5),
        nees_undefined: 0,
        nees_in_band: None,
        ess_mean: Some(p as f64 * 0.8),
        ess_min: Some(1.0),
        resamples: 4,
        unique_mean: Some(p as f64 / 2.0),
        unique_min: Some(1),
        pose_spread_mean: Some(0.1),
        distinct_ancestors: (1..=50).map(|l| (p as f64 / l as f64).max(1.0)).collect(),
        common_ancestor_share: Some(0.5),
        block_move: None,
        robot_max_pe: None,
        landmark_max_pe: None,
        generations_mean: None,
        generations_max: None,
        last_improvement_mean: None,
        strategy: (alg == "Better").then(|| "best/1".to_string()),
        selected_at: None,
        association: None,
        max_error: None,
        cpu_s: None,
        wall_time_s: 0.5,
    }
}

/// Writes `records` and `series` into a fresh directory and renders them.
fn render(
    name: &str,
    exp: &Experiment,
    cfg: &str,
    records: &[RunRecord],
    series: &[Series],
) -> PathBuf {
    let jobs = job_list(exp);
    let dir = out_dir(name);
    write_jsonl(&dir.join("runs.jsonl"), records).unwrap();
    write_jsonl(&dir.join("series.jsonl"), series).unwrap();
    let info = RunInfo {
        config_source: exp.source.label(),
        config_toml: cfg.into(),
        overrides: Overrides::default(),
        map: MapData {
            source: "test".into(),
            landmarks: vec![[1.0, 1.0], [3.0, 0.0]],
            waypoints: vec![[2.0, 1.0]],
            data_sha256: None,
        },
        shard: None,
        jobs_total: jobs.len(),
        jobs_run: jobs.len(),
        jobs_resumed: 0,
        threads: 1,
        elapsed_s: 1.0,
        cpu_s: Some(2.0),
        machine: Machine::current(),
        metapf_version: "test".into(),
    };
    paper_repro::render(&dir, exp, &[info], jobs.len()).unwrap();
    dir
}

#[test]
fn tables_and_report_from_synthetic_records() {
    let exp = Experiment::from_toml(
        ConfigSource::Builtin("synthetic".into()),
        CFG,
        &Overrides::default(),
    )
    .unwrap();
    let jobs = job_list(&exp);
    // RMSE: Base = 2 + k, Better = 1 + k/2 (+ particles/100)
    let records: Vec<RunRecord> = jobs
        .iter()
        .map(|j| {
            let name = &exp.algorithms[j.algorithm].name;
            let base = if j.algorithm == 0 {
                2.0 + j.run as f64
            } else {
                1.0 + j.run as f64 / 2.0
            };
            record(name, j.particles, j.run, base + j.particles as f64 / 100.0)
        })
        .collect();
    let series: Vec<Series> = jobs
        .iter()
        .filter(|j| j.series)
        .map(|j| Series {
            algorithm: exp.algorithms[j.algorithm].name.clone(),
            particles: j.particles,
            run: j.run,
            t: vec![0.0, 1.0, 2.0],
            truth: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 1.0]],
            estimate: vec![[0.0, 0.1], [1.1, 0.0], [2.0, 1.2]],
            pe: vec![[0.0, 0.1], [0.1, 0.0], [0.0, 0.2]],
            landmarks: vec![Some([1.0, 1.0]), None],
            landmark_pe: vec![Some([0.1, 0.2]), None],
        })
        .collect();
    assert_eq!(series.len(), 2);
    let dir = render("synthetic", &exp, CFG, &records, &series);

    // Table 2: Base at 10 particles: runs 0..3 -> 2.1, 3.1, 4.1: mean 3.1, std 1, CI ± t(0.975,2)/sqrt(3)
    let mut rdr = csv::Reader::from_path(dir.join("table2.csv")).unwrap();
    let header = rdr.headers().unwrap().clone();
    assert_eq!(&header[0], "algorithm");
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 4);
    let base10 = &rows[0];
    assert_eq!((&base10[0], &base10[1], &base10[2]), ("Base", "10", "3"));
    let num = |r: &csv::StringRecord, i: usize| r[i].parse::<f64>().unwrap();
    assert!((num(base10, 3) - 3.1).abs() < 1e-6);
    assert!((num(base10, 4) - 1.0).abs() < 1e-6);
    let half = 4.302653 / 3f64.sqrt();
    assert!(
        (num(base10, 5) - (3.1 - half)).abs() < 1e-5
            && (num(base10, 6) - (3.1 + half)).abs() < 1e-5
    );
    assert!((num(base10, 7) - 2.0).abs() < 1e-12 && (num(base10, 8) - 1.55).abs() < 1e-6);
    // Table 3: Better has no paper value: empty cells
    let t3: Vec<csv::StringRecord> = csv::Reader::from_path(dir.join("table3.csv"))
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(&t3[2][0], "Better");
    assert_eq!((&t3[2][7], &t3[2][8]), ("", ""));

    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    assert!(report.contains("lowest first: Better"), "{report}");
    assert!(report.contains("is reproduced"));
    for f in [
        "fig1_map.svg",
        "fig2_paths.svg",
        "fig3_robot_pe.svg",
        "fig4_landmark_pe.svg",
        "fig5_rmse_vs_particles.svg",
    ] {
        let s = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(s.starts_with("<svg"), "{f}");
    }
    let metrics = std::fs::read_to_string(dir.join("metrics.md")).unwrap();
    assert!(metrics.contains("best/1×3"), "{metrics}");
}

const CLAIMS: &str = r#"
name = "claims"
runs = 4
particles = [10, 30]
sim = { preset = "paper" }
[[algorithms]]
name = "Base"
paper_robot_rmse = [2.0, 1.0]
[[algorithms]]
name = "Opt"
paper_robot_rmse = [1.0, 1.0]
[algorithms.optimizer]
preset = "de-fastslam"
"#;

#[test]
fn the_papers_claimed_effect_is_tested_against_the_paired_ci() {
    let exp = Experiment::from_toml(
        ConfigSource::Builtin("claims".into()),
        CLAIMS,
        &Overrides::default(),
    )
    .unwrap();
    // Base = 2 + k; Opt = Base − 0.1 (k + 1): paired differences −0.1 … −0.4,
    // mean −0.25, sd 0.1291 at both particle counts
    let records: Vec<RunRecord> = job_list(&exp)
        .iter()
        .map(|j| {
            let base = 2.0 + j.run as f64;
            let v = if j.algorithm == 0 {
                base
            } else {
                base - 0.1 * (j.run + 1) as f64
            };
            record(&exp.algorithms[j.algorithm].name, j.particles, j.run, v)
        })
        .collect();
    let dir = render("claims", &exp, CLAIMS, &records, &[]);
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let section = &report[report
        .find("### The paper's claimed effects")
        .expect("a claims section")..];
    // 10 particles: the paper halves the error (ratio 0.5): claimed 3.5 × (0.5 − 1)
    // = −1.75 m against −0.25 m measured. Bonferroni for 2 rows: t(1 − 0.0125, 3)
    // = 5.8408 → ± 5.8408 · 0.1291 / 2 = ± 0.3770: [−0.627, +0.127], which
    // excludes −1.75 but not the claim of no change at 30 (ratio 1, claimed 0).
    // Signed-rank: all four differences negative → p = 2/16 = 0.125 against 0;
    // against the claim all four positive (10) or negative (30): 0.125 each,
    // Holm → 0.25 and 0.25.
    let row = |p: usize| {
        section
            .lines()
            .find(|l| l.starts_with(&format!("| Opt ({p}) |")))
            .unwrap_or_else(|| panic!("no row at {p}:\n{section}"))
            .to_string()
    };
    assert_eq!(
        row(10),
        "| Opt (10) | 0.500 | -1.7500 | -0.2500 | [-0.4554, -0.0446] | [-0.5196, +0.0196] | yes | 0.125 | 0.250 |"
    );
    assert_eq!(
        row(30),
        "| Opt (30) | 1.000 | +0.0000 | -0.2500 | [-0.4554, -0.0446] | [-0.5196, +0.0196] | no | 0.125 | 0.250 |"
    );
}

const READING_CLAIMS: &str = r#"
name = "reading-claims"
runs = 4
particles = [10]
sim = { preset = "paper" }
[[algorithms]]
name = "FastSLAM 2.0"
[[algorithms]]
name = "FastSLAM 2.0 | resample always"
slam = { resample = "always" }
[[algorithms]]
name = "DE-FastSLAM | resample always"
slam = { resample = "always" }
[algorithms.optimizer]
preset = "de-fastslam"
[[algorithms]]
name = "DE-FastSLAM | box 1 sigma"
slam = { box_sigmas = 1.0 }
[algorithms.optimizer]
preset = "de-fastslam"
"#;

/// A readings config has no paper values of its own: each row takes the
/// paper's value of its algorithm (paper.toml's DE-FastSLAM at 10 particles,
/// 1.4988 against FastSLAM 2.0's 2.2751), and is paired with the FastSLAM
/// 2.0 row of its own reading where there is one.
#[test]
fn a_readings_row_is_tested_against_the_papers_claim_for_its_algorithm() {
    let exp = Experiment::from_toml(
        ConfigSource::Builtin("reading-claims".into()),
        READING_CLAIMS,
        &Overrides::default(),
    )
    .unwrap();
    // FS2 = 2 + k; FS2 | resample always = 3 + k; DE | resample always = that
    // − 0.1 (k + 1); DE | box = FS2 − 0.2 (k + 1)
    let records: Vec<RunRecord> = job_list(&exp)
        .iter()
        .map(|j| {
            let k = j.run as f64;
            let v = match j.algorithm {
                0 => 2.0 + k,
                1 => 3.0 + k,
                2 => 3.0 + k - 0.1 * (k + 1.0),
                _ => 2.0 + k - 0.2 * (k + 1.0),
            };
            record(&exp.algorithms[j.algorithm].name, j.particles, j.run, v)
        })
        .collect();
    let dir = render("reading-claims", &exp, READING_CLAIMS, &records, &[]);
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let section = &report[report
        .find("### The paper's claimed effects")
        .expect("a claims section")..];
    let cells = |row: &str| -> Vec<String> {
        section
            .lines()
            .find(|l| l.starts_with(&format!("| {row} (10) |")))
            .unwrap_or_else(|| panic!("no row {row}:\n{section}"))
            .replace("\\|", "/")
            .split('|')
            .map(|c| c.trim().to_string())
            .collect()
    };
    let ratio = 1.4988 / 2.2751;
    // its own FS2 row (mean 4.5) for the resampling reading, the plain one
    // (mean 3.5) for the box
    for (row, fs2_mean, measured) in [
        ("DE-FastSLAM \\| resample always", 4.5, -0.25),
        ("DE-FastSLAM \\| box 1 sigma", 3.5, -0.5),
    ] {
        let c = cells(row);
        assert_eq!(c[2], format!("{ratio:.3}"), "{row}");
        assert_eq!(c[3], format!("{:+.4}", fs2_mean * (ratio - 1.0)), "{row}");
        assert_eq!(c[4], format!("{measured:+.4}"), "{row}");
        assert_eq!(c[7], "yes", "{row}: the claim lies far outside");
    }
}

const AXES: &str = r#"
name = "axes"
runs = 4
particles = [10]
sim = { preset = "paper" }
[[algorithms]]
name = "Row"
paper_robot_rmse = [1.0]
paper_max_pe = { particles = 10, robot = [1.5, 0.8], landmark = [3.0, 2.0] }
baseline = "Cheap"
[[algorithms]]
name = "Cheap"
particles = [40]
[[algorithms]]
name = "Smoother"
filter = "smoother"
"#;

#[test]
fn per_axis_bounds_and_baselines_are_counted_run_by_run() {
    let exp = Experiment::from_toml(
        ConfigSource::Builtin("axes".into()),
        AXES,
        &Overrides::default(),
    )
    .unwrap();
    let jobs = job_list(&exp);
    // Row's maxima: run k has robot [1.0 + 0.2k, 0.5 + 0.2k]: within [1.5, 0.8] for k = 0, 1
    // (1.0/0.5, 1.2/0.7) but not 2, 3 (0.9, 1.1 in Y); the smoother's are all within.
    // Row's robot RMSE is 2 + k, Cheap's 1.5 + k: the paired difference is +0.5 on every run.
    let records: Vec<RunRecord> = jobs
        .iter()
        .map(|j| {
            let name = exp.algorithms[j.algorithm].name.clone();
            let k = j.run as f64;
            let mut r = record(&name, j.particles, j.run, [2.0, 1.5, 1.0][j.algorithm] + k);
            r.robot_max_pe = Some(match j.algorithm {
                0 => [1.0 + 0.2 * k, 0.5 + 0.2 * k],
                _ => [0.5, 0.3],
            });
            r.landmark_max_pe = Some([2.5, 1.0 + k]);
            r
        })
        .collect();
    let dir = render("axes", &exp, AXES, &records, &[]);
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let line = |needle: &str| {
        report
            .lines()
            .find(|l| l.contains(needle))
            .unwrap_or_else(|| panic!("no line with {needle}:\n{report}"))
            .to_string()
    };
    let own = line("| Row (10) | 1.5 / 0.8 | Row (10), this experiment |");
    // robot: 2 of 4 within, medians of X 1.0,1.2,1.4,1.6 = 1.30 and Y 0.5..1.1 = 0.80;
    // landmark Y 1, 2, 3, 4 against 2.0: 1 of 4 within, median 2.50
    assert!(own.contains("| 2 of 4 | 1.30 / 0.80 |"), "{own}");
    assert!(own.contains("| 1 of 4 | 2.50 / 2.50 |"), "{own}");
    let floor = line("| Row (10) | 1.5 / 0.8 | Smoother |");
    assert!(floor.contains("| 4 of 4 | 0.50 / 0.30 |"), "{floor}");
    // filter time 0.5 s per run on both sides; every run 0.5 m worse
    let pair = line("| Cheap | 40 | 0.5000 | +0.5000 |");
    assert!(pair.starts_with("| Row | 10 | 0.5000 |"), "{pair}");
    assert!(pair.contains("| 0 of 4 |"), "{pair}");
}
