//! The Victoria Park reader, converter and filters on the real data set.
//!
//! The data is read from `../shared/data/victoria-park` relative to the
//! repository; every test that needs it prints a message and returns when it
//! is absent. No number from the data is written here: row counts are
//! compared with a count of the files' non-empty lines.

use std::path::{Path, PathBuf};

use metapf::dataset::victoria::{self, LogConfig, VictoriaPark};
use metapf::slam::log::Event;

fn data_dir() -> Option<PathBuf> {
    let dir = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/victoria-park"
    ));
    if dir.join(victoria::INPUTS).exists() {
        Some(dir.to_path_buf())
    } else {
        eprintln!(
            "skipping: Victoria Park data not found at {}",
            dir.display()
        );
        None
    }
}

fn non_empty_lines(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .count()
}

fn distinct_first_column(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    let mut n = 0;
    let mut last = None;
    for l in text.lines().filter(|l| !l.trim().is_empty()) {
        let t = l.split_whitespace().next().map(str::to_owned);
        if t != last {
            n += 1;
            last = t;
        }
    }
    n
}

#[test]
fn reads_every_row_of_the_real_files() {
    let Some(dir) = data_dir() else { return };
    let vp = VictoriaPark::load(&dir).unwrap();
    assert_eq!(
        vp.odometry.len(),
        non_empty_lines(&dir.join(victoria::INPUTS))
    );
    assert_eq!(
        vp.detections.len(),
        non_empty_lines(&dir.join(victoria::MEASUREMENTS))
    );
    assert_eq!(vp.gps.len(), non_empty_lines(&dir.join(victoria::GPS)));
    assert_eq!(
        vp.scans(),
        distinct_first_column(&dir.join(victoria::MEASUREMENTS))
    );
}

/// A temporary directory with the three files; removed on drop.
struct TempSet(PathBuf);

impl TempSet {
    fn new(name: &str, inputs: &str, measurements: &str, gps: &str) -> TempSet {
        let dir = std::env::temp_dir().join(format!("metapf-vp-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(victoria::INPUTS), inputs).unwrap();
        std::fs::write(dir.join(victoria::MEASUREMENTS), measurements).unwrap();
        std::fs::write(dir.join(victoria::GPS), gps).unwrap();
        TempSet(dir)
    }
}

impl Drop for TempSet {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const INPUTS: &str = "0.000 1.0 0.01\n0.025 1.0 0.01\n0.050 1.0 0.02\n";
const MEAS: &str = "0.010 10.0 1.5 0.3\n0.010 20.0 1.6 0.4\n0.030 30.0 0.5 0.2\n";
const GPS: &str = "0.000 1.0 2.0\n0.020 1.1 2.0\n";

fn load_err(name: &str, inputs: &str, meas: &str, gps: &str) -> String {
    let set = TempSet::new(name, inputs, meas, gps);
    VictoriaPark::load(&set.0).unwrap_err().to_string()
}

#[test]
fn well_formed_small_files_convert() {
    let set = TempSet::new("ok", INPUTS, MEAS, GPS);
    let vp = VictoriaPark::load(&set.0).unwrap();
    assert_eq!(
        (
            vp.odometry.len(),
            vp.detections.len(),
            vp.gps.len(),
            vp.scans()
        ),
        (3, 3, 2, 2)
    );
    let tl = vp.to_timed_log(&LogConfig::default()).unwrap();
    // 0..0.01 control, scan, 0.01..0.025, 0.025..0.03, scan, 0.03..0.05.
    let kinds: Vec<char> = tl
        .log
        .events
        .iter()
        .map(|e| {
            if matches!(e, Event::Control { .. }) {
                'c'
            } else {
                'o'
            }
        })
        .collect();
    assert_eq!(kinds, ['c', 'o', 'c', 'c', 'o', 'c']);
    let dts: Vec<f64> = tl
        .log
        .events
        .iter()
        .filter_map(|e| {
            if let Event::Control { dt, .. } = e {
                Some(*dt)
            } else {
                None
            }
        })
        .collect();
    // The pieces of each odometry interval add up to it.
    assert!((dts[0] + dts[1] - 0.025).abs() < 1e-12 && (dts[2] + dts[3] - 0.025).abs() < 1e-12);
    let Event::Observe { z } = &tl.log.events[1] else {
        panic!()
    };
    assert_eq!(z.len(), 2);
    assert!((z[1].bearing - (1.6 - std::f64::consts::FRAC_PI_2)).abs() < 1e-15);
    assert!(z.iter().all(|m| m.id.is_none()));
    // GPS at 0.0 precedes every event: dropped. The fix at 0.02 s follows the
    // scan at 0.01 s (event 1); the next event ends at 0.025 s.
    assert_eq!(tl.log.truth.len(), 1);
    assert_eq!(tl.log.truth[0].after_event, 1);
    assert!(tl.times[tl.log.truth[0].after_event] <= tl.truth_times[0]);
    assert!(tl.times[tl.log.truth[0].after_event + 1] > tl.truth_times[0]);
    // A tighter gate drops the 30 m detection, and with it the second scan.
    let gated = vp
        .to_slam_log(&LogConfig {
            range_max: 25.0,
            ..LogConfig::default()
        })
        .unwrap();
    assert_eq!(gated.observation_epochs(), 1);
}

#[test]
fn malformed_rows_name_file_line_column_and_text() {
    let e = load_err("text", "0.0 1.0 0.0\n0.025 fast 0.0\n", MEAS, GPS);
    assert!(
        e.contains("inputs.dat")
            && e.contains("line 2")
            && e.contains("column 2 (speed)")
            && e.contains("`fast`"),
        "{e}"
    );
    let e = load_err("cols", INPUTS, "0.01 10.0 1.5 0.3\n\n0.02 10.0 1.5\n", GPS);
    assert!(
        e.contains("measurements.dat") && e.contains("line 3") && e.contains("expected 4 columns"),
        "{e}"
    );
    let e = load_err("time", INPUTS, MEAS, "0.0 1 2\n0.2 1 2\n0.1 1 2\n");
    assert!(
        e.contains("gps.dat") && e.contains("line 3") && e.contains("earlier"),
        "{e}"
    );
    let e = load_err("bearing", INPUTS, "0.01 10.0 3.5 0.3\n", GPS);
    assert!(
        e.contains("line 1") && e.contains("bearing") && e.contains("3.5"),
        "{e}"
    );
    let e = load_err("range", INPUTS, "0.01 -1 1.0 0.3\n", GPS);
    assert!(e.contains("range") && e.contains("-1"), "{e}");
    let e = load_err("inf", "0.0 inf 0.0\n", MEAS, GPS);
    assert!(e.contains("not a finite"), "{e}");
    let missing = std::env::temp_dir().join("metapf-vp-does-not-exist");
    let e = VictoriaPark::load(&missing).unwrap_err().to_string();
    assert!(e.contains("inputs.dat") && e.contains("cannot read"), "{e}");
}

/// The converted real log: time order, the control pieces cover the odometry
/// span exactly, every scan with a detection in the gate is one `Observe`,
/// and every fix points at the last event at or before its time.
#[test]
fn real_log_conversion_is_consistent() {
    let Some(dir) = data_dir() else { return };
    let vp = VictoriaPark::load(&dir).unwrap();
    let cfg = LogConfig::default();
    let tl = vp.to_timed_log(&cfg).unwrap();
    let log = &tl.log;
    assert_eq!(tl.times.len(), log.events.len());
    assert!(tl.times.windows(2).all(|w| w[0] <= w[1]));
    let first = vp.odometry.first().unwrap().t;
    let last = vp.odometry.last().unwrap().t;
    let total: f64 = log
        .events
        .iter()
        .map(|e| {
            if let Event::Control { dt, .. } = e {
                *dt
            } else {
                0.0
            }
        })
        .sum();
    assert!(
        (total - (last - first)).abs() < 1e-6 * (last - first),
        "{total} vs {}",
        last - first
    );
    // Scans with at least one detection inside the gate, up to the last reading.
    let mut scans = 0;
    let mut kept = 0;
    let mut prev = None;
    for d in vp.detections.iter().filter(|d| d.t <= last) {
        let inside = (cfg.range_min..=cfg.range_max).contains(&d.range);
        kept += inside as usize;
        if inside && prev != Some(d.t) {
            scans += 1;
            prev = Some(d.t);
        }
    }
    assert_eq!(log.observation_epochs(), scans);
    let observed: usize = log
        .events
        .iter()
        .map(|e| {
            if let Event::Observe { z } = e {
                z.len()
            } else {
                0
            }
        })
        .sum();
    assert_eq!(observed, kept);
    for e in &log.events {
        if let Event::Observe { z } = e {
            assert!(
                z.iter()
                    .all(|m| m.id.is_none() && m.bearing.abs() <= std::f64::consts::FRAC_PI_2)
            );
        }
    }
    // Every kept fix: the last event at or before it.
    assert!(!log.truth.is_empty() && log.truth.len() <= vp.gps.len());
    for (f, &t) in log.truth.iter().zip(&tl.truth_times) {
        assert!(tl.times[f.after_event] <= t);
        if let Some(next) = tl.times.get(f.after_event + 1) {
            assert!(*next > t);
        }
        assert!(f.heading.is_none());
    }
    // Without spike rejection every fix inside the event span is kept.
    let raw = vp
        .to_timed_log(&LogConfig {
            gps_spike_speed: None,
            ..LogConfig::default()
        })
        .unwrap();
    let inside = vp
        .gps
        .iter()
        .filter(|g| g.t >= tl.times[0] && g.t <= *tl.times.last().unwrap())
        .count();
    assert_eq!(raw.log.truth.len(), inside);
    assert!(raw.log.truth.len() >= log.truth.len());
}

#[test]
fn gps_spikes_are_jumps_away_and_back() {
    use victoria::{GpsFix, gps_spikes};
    let fix = |t: f64, x: f64| GpsFix { t, x, y: 0.0 };
    // 1 m per 0.2 s (5 m/s) with one fix thrown 50 m off and back: a spike.
    let gps = [
        fix(0.0, 0.0),
        fix(0.2, 1.0),
        fix(0.4, 52.0),
        fix(0.6, 3.0),
        fix(0.8, 4.0),
    ];
    assert_eq!(gps_spikes(&gps, 20.0), [false, false, true, false, false]);
    // A step of 50 m that stays is a shift, not a spike: kept.
    let shift = [fix(0.0, 0.0), fix(0.2, 1.0), fix(0.4, 52.0), fix(0.6, 53.0)];
    assert_eq!(gps_spikes(&shift, 20.0), [false, false, false, false]);
    // The end fixes are judged by their one neighbour.
    let ends = [fix(0.0, 40.0), fix(0.2, 1.0), fix(0.4, 2.0), fix(0.6, 90.0)];
    assert_eq!(gps_spikes(&ends, 20.0), [true, false, false, true]);
}

/// The first 60 s end to end: FastSLAM 1.0 and 2.0 (30 particles),
/// DE-FastSLAM and MDE-FastSLAM 2.0 (10 particles, `G_max` cut from 1000 to
/// 60 so MDE's 50-generation strategy selection still completes) all finish
/// with finite paths and beat dead reckoning against GPS after a rigid
/// alignment. Same noise, association and seed for every filter.
#[test]
fn every_filter_beats_dead_reckoning_on_the_first_minute() {
    use metapf::dataset::dead_reckoning::dead_reckoning;
    use metapf::metrics::align::aligned_error;
    use metapf::optim::presets::{de_fastslam, mde_fastslam2};
    use metapf::slam::config::{Algorithm, SlamConfig};
    use metapf::slam::run::run;
    use nalgebra::Vector2;

    let Some(dir) = data_dir() else { return };
    let vp = VictoriaPark::load(&dir).unwrap();
    let log = vp
        .to_slam_log(&LogConfig {
            seconds: Some(60.0),
            ..LogConfig::default()
        })
        .unwrap();
    let gps: Vec<Vector2<f64>> = log.truth.iter().map(|f| f.xy).collect();
    assert!(gps.len() > 100, "the slice should hold many GPS fixes");
    let dr = dead_reckoning(&log);
    let dr_xy: Vec<_> = dr.estimates.iter().map(|p| p.xy()).collect();
    let dr_rmse = aligned_error(&dr_xy, &gps).unwrap().rmse;

    let base = SlamConfig {
        particles: 30,
        seed: 1,
        association: victoria::association(),
        ..SlamConfig::default()
    };
    let mut de = de_fastslam();
    de.g_max = 60;
    let mut mde = mde_fastslam2();
    mde.g_max = 60;
    let filters = [
        ("FastSLAM 1.0", Algorithm::FastSlam1, base.clone()),
        ("FastSLAM 2.0", Algorithm::FastSlam2, base.clone()),
        (
            "DE-FastSLAM",
            Algorithm::FastSlam2,
            SlamConfig {
                particles: 10,
                optimizer: Some(Box::new(de)),
                ..base.clone()
            },
        ),
        (
            "MDE-FastSLAM 2.0",
            Algorithm::FastSlam2,
            SlamConfig {
                particles: 10,
                optimizer: Some(Box::new(mde)),
                ..base.clone()
            },
        ),
    ];
    for (name, alg, cfg) in &filters {
        let r = run(alg, &log, cfg).unwrap();
        assert_eq!(r.path.len(), log.events.len());
        assert!(
            r.path.iter().all(|p| p.iter().all(|v| v.is_finite())),
            "{name}: path not finite"
        );
        assert!(
            r.pose_spread.iter().all(|s| s.is_finite()),
            "{name}: spread not finite"
        );
        assert!(r.map_size > 0, "{name}: empty map");
        let xy: Vec<_> = r.estimates.iter().map(|p| p.xy()).collect();
        let rmse = aligned_error(&xy, &gps).unwrap().rmse;
        eprintln!(
            "{name}: aligned RMSE {rmse:.3} m vs dead reckoning {dr_rmse:.3} m, {} landmarks",
            r.map_size
        );
        assert!(
            rmse < dr_rmse,
            "{name}: RMSE {rmse} does not beat dead reckoning {dr_rmse}"
        );
        if cfg.optimizer.is_some() {
            assert!(
                r.generations.iter().any(|&g| g > 0),
                "{name}: the optimiser never ran"
            );
        }
    }
}

/// Unknown association through the tree's bounds (which skip groups of
/// landmarks out of reach) is bit-identical to the flat store (which looks
/// at every landmark) on the first two minutes of the real log: FastSLAM 1.0
/// and 2.0, 20 particles, every field of the result but the wall time.
#[test]
fn tree_bounds_change_nothing_on_the_first_two_minutes() {
    use metapf::slam::config::{Algorithm, SlamConfig};
    use metapf::slam::maps::store::StoreKind;
    use metapf::slam::run::{RunResult, run};
    let Some(dir) = data_dir() else { return };
    let vp = VictoriaPark::load(&dir).unwrap();
    let log = vp
        .to_slam_log(&LogConfig {
            seconds: Some(120.0),
            ..LogConfig::default()
        })
        .unwrap();
    // Shortest round-trip floats: equal strings are bit-identical numbers.
    let untimed = |mut r: RunResult| {
        r.wall_time_s = 0.0;
        serde_json::to_string(&r).unwrap()
    };
    for alg in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
        let with = |store| SlamConfig {
            particles: 20,
            seed: 3,
            store,
            association: victoria::association(),
            ..SlamConfig::default()
        };
        let tree = run(&alg, &log, &with(StoreKind::Tree)).unwrap();
        let flat = run(&alg, &log, &with(StoreKind::Flat)).unwrap();
        assert!(tree.map_size > 10 && tree.resamples > 0, "{alg:?}");
        assert_eq!(untimed(tree), untimed(flat), "{alg:?}");
    }
}
