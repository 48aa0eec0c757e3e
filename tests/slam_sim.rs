//! The simulator and the map readers.

use metapf::Error;
use metapf::rng::{purpose, stream};
use metapf::slam::log::Event;
use metapf::slam::maps::map::Map;
use metapf::slam::simulation::sensor::observe;
use metapf::slam::simulation::sim::{CONTROL_NOISE, SimConfig, simulate, simulate_detailed};
use nalgebra::Vector2;
use rand::RngExt;
use rand_distr::StandardNormal;
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/data")).join(name)
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("metapf-slam-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn noiseless() -> SimConfig {
    SimConfig {
        control_noise: false,
        sensor_noise: false,
        ..SimConfig::paper()
    }
}

#[test]
fn controller_visits_waypoints_in_order_and_completes_the_loops() {
    let map = Map::builtin();
    let m = map.waypoints.len();
    for loops in [1, 2] {
        let cfg = SimConfig {
            loops,
            ..SimConfig::paper()
        };
        let sim = simulate_detailed(&map, &cfg, 3).unwrap();
        let seq: Vec<(usize, usize)> = sim
            .waypoints_reached
            .iter()
            .map(|h| (h.lap, h.waypoint))
            .collect();
        let want: Vec<(usize, usize)> = (0..loops)
            .flat_map(|lap| (0..m).map(move |w| (lap, w)))
            .collect();
        assert_eq!(seq, want, "loops = {loops}");
        // Steps of the hits increase, and the run stops at the last one.
        assert!(
            sim.waypoints_reached
                .windows(2)
                .all(|w| w[0].step < w[1].step)
        );
        let last = sim.waypoints_reached.last().unwrap();
        assert_eq!(last.step, sim.true_poses.len());
        // Each hit is within AT_WAYPOINT of its waypoint (pose before step `step`).
        for h in &sim.waypoints_reached {
            let p = if h.step == 0 {
                nalgebra::Vector3::zeros()
            } else {
                sim.true_poses[h.step - 1]
            };
            assert!((p.xy() - map.waypoints[h.waypoint]).norm() < cfg.at_waypoint);
        }
        // The built-in loop ends at the origin, where the vehicle started.
        let end = sim.log.truth.last().unwrap().xy;
        assert!(end.norm() < cfg.at_waypoint, "ends at {end:?}");
        // Speed is constant: the path length is V·dt·steps, ~600 m per loop.
        let len = cfg.speed * cfg.dt * sim.true_poses.len() as f64;
        assert!(
            (550.0 * loops as f64..700.0 * loops as f64).contains(&len),
            "{len}"
        );
    }
}

#[test]
fn steering_obeys_rate_and_angle_limits() {
    let cfg = noiseless();
    let sim = simulate_detailed(&Map::builtin(), &cfg, 0).unwrap();
    let mut g_prev = 0.0;
    for u in &sim.true_controls {
        assert!(u.g.abs() <= cfg.max_steer() + 1e-15);
        assert!((u.g - g_prev).abs() <= cfg.steer_rate() * cfg.dt + 1e-15);
        assert_eq!(u.v, cfg.speed);
        g_prev = u.g;
    }
}

#[test]
fn without_noise_the_log_is_the_exact_truth() {
    let cfg = noiseless();
    let map = Map::builtin();
    let sim = simulate_detailed(&map, &cfg, 11).unwrap();
    let log = &sim.log;
    log.validate().unwrap();
    assert_eq!(log.truth.len(), sim.true_poses.len());
    let (mut k, mut epochs) = (0usize, 0usize);
    for (i, e) in log.events.iter().enumerate() {
        match e {
            Event::Control { dt, u } => {
                assert_eq!(*dt, cfg.dt);
                assert_eq!(*u, sim.true_controls[k]);
                let f = log.truth[k];
                assert_eq!(f.after_event, i);
                assert_eq!(f.xy, sim.true_poses[k].xy());
                // Truth follows the model with the true controls.
                let prev = if k == 0 {
                    log.initial_pose
                } else {
                    sim.true_poses[k - 1]
                };
                assert_eq!(log.vehicle.predict(&prev, u, *dt), sim.true_poses[k]);
                k += 1;
            }
            Event::Observe { z } => {
                epochs += 1;
                assert_eq!(
                    k % cfg.observe_every,
                    0,
                    "observation after {k} control steps"
                );
                let x = sim.true_poses[k - 1];
                // Exactly the landmarks in range and in front, in id order.
                let visible: Vec<usize> = (0..map.landmarks.len())
                    .filter(|&j| {
                        let zj = observe(&x, &map.landmarks[j]);
                        zj[0] < cfg.max_range && zj[1].abs() < std::f64::consts::FRAC_PI_2
                    })
                    .collect();
                let ids: Vec<usize> = z.iter().map(|m| m.id.unwrap()).collect();
                assert_eq!(ids, visible);
                for m in z {
                    let exact = observe(&x, &map.landmarks[m.id.unwrap()]);
                    assert!((m.range - exact[0]).abs() < 1e-9);
                    assert!((m.bearing - exact[1]).abs() < 1e-9);
                }
            }
        }
    }
    assert_eq!(epochs, k / cfg.observe_every);
    assert!(epochs > 0);
}

#[test]
fn control_noise_comes_from_the_data_stream_only() {
    let cfg = SimConfig::paper();
    let seed = 42;
    let sim = simulate_detailed(&Map::builtin(), &cfg, seed).unwrap();
    let controls = sim.log.events.iter().filter_map(|e| match e {
        Event::Control { u, .. } => Some(*u),
        _ => None,
    });
    for (k, (u, t)) in controls.zip(&sim.true_controls).enumerate().step_by(97) {
        let mut rng = stream(seed, &[purpose::DATA, CONTROL_NOISE, k as u64]);
        let nv: f64 = rng.sample(StandardNormal);
        let ng: f64 = rng.sample(StandardNormal);
        assert_eq!(u.v, t.v + cfg.sigma_v * nv);
        assert_eq!(u.g, t.g + cfg.sigma_g_deg.to_radians() * ng);
    }
    // The control noise does not depend on sensor settings (common random
    // numbers across configurations).
    let other = SimConfig {
        max_range: 10.0,
        observe_every: 3,
        ..cfg
    };
    let sim2 = simulate_detailed(&Map::builtin(), &other, seed).unwrap();
    let c = |s: &metapf::slam::simulation::sim::Simulation| -> Vec<_> {
        s.log
            .events
            .iter()
            .filter(|e| matches!(e, Event::Control { .. }))
            .cloned()
            .collect()
    };
    assert_eq!(c(&sim), c(&sim2));
}

#[test]
fn same_seed_same_log_different_seed_different_log() {
    let map = Map::builtin();
    let cfg = SimConfig {
        loops: 1,
        ..SimConfig::bailey_default()
    };
    let a = simulate(&map, &cfg, 5).unwrap();
    let b = simulate(&map, &cfg, 5).unwrap();
    let c = simulate(&map, &cfg, 6).unwrap();
    assert_eq!(a.events, b.events);
    assert_eq!(a.truth, b.truth);
    assert_ne!(a.events, c.events);
    // The truth itself is noise-free, hence the same for every seed.
    assert_eq!(a.truth, c.truth);
    // bailey-default observes every 8th step (integer count).
    assert_eq!(a.observation_epochs(), a.control_steps() / 8);
}

#[test]
fn noisy_measurements_have_the_configured_spread() {
    // Range errors over a run: mean ~ 0 and variance ~ σr² (n > 3000; the
    // bounds are 5 standard errors).
    let cfg = SimConfig::paper();
    let map = Map::builtin();
    let sim = simulate_detailed(&map, &cfg, 9).unwrap();
    let (mut k, mut e) = (0usize, Vec::new());
    for ev in &sim.log.events {
        match ev {
            Event::Control { .. } => k += 1,
            Event::Observe { z } => {
                for m in z {
                    let exact = observe(&sim.true_poses[k - 1], &map.landmarks[m.id.unwrap()]);
                    e.push(m.range - exact[0]);
                }
            }
        }
    }
    let n = e.len() as f64;
    assert!(n > 3e3, "{n}");
    let mean = e.iter().sum::<f64>() / n;
    let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let s2 = cfg.sigma_r.powi(2);
    assert!(mean.abs() < 5.0 * cfg.sigma_r / n.sqrt(), "mean {mean}");
    assert!((var - s2).abs() < 5.0 * s2 * (2.0 / n).sqrt(), "var {var}");
}

#[test]
fn presets_and_config_errors() {
    let e = SimConfig::preset("fast").unwrap_err().to_string();
    assert!(
        e.contains("paper") && e.contains("bailey-default") && e.contains("fast"),
        "{e}"
    );
    let p = SimConfig::preset("bailey-default").unwrap();
    assert_eq!((p.speed, p.dt, p.observe_every), (3.0, 0.025, 8));
    let s = toml::to_string(&p).unwrap();
    assert_eq!(toml::from_str::<SimConfig>(&s).unwrap(), p);
    let bad = SimConfig {
        dt: -0.1,
        ..SimConfig::paper()
    };
    assert!(
        matches!(simulate(&Map::builtin(), &bad, 0), Err(Error::InvalidConfig { field, .. }) if field == "dt")
    );
    // A waypoint inside the turning circle is never reached: a clear error.
    let tight = Map::new(vec![], vec![Vector2::new(1.5, 3.0)]).unwrap();
    let cfg = SimConfig {
        max_steps: 5_000,
        ..SimConfig::paper()
    };
    match simulate(&tight, &cfg, 0) {
        Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "max_steps"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn mat_and_csv_readers_agree_on_the_example_map() {
    let mat = data("example_webmap.mat");
    let lm = data("example_webmap_landmarks.csv");
    let wp = data("example_webmap_waypoints.csv");
    if !(mat.exists() && lm.exists() && wp.exists()) {
        eprintln!("skipping: {} not present", mat.display());
        return;
    }
    let a = Map::from_mat(&mat).unwrap();
    let b = Map::from_csv(&lm, &wp).unwrap();
    assert_eq!(a.landmarks.len(), 35);
    assert_eq!(a.waypoints.len(), 17);
    assert_eq!((b.landmarks.len(), b.waypoints.len()), (35, 17));
    for (p, q) in a
        .landmarks
        .iter()
        .zip(&b.landmarks)
        .chain(a.waypoints.iter().zip(&b.waypoints))
    {
        assert!((p - q).norm() <= 1e-9 * (1.0 + p.norm()), "{p:?} vs {q:?}");
    }
    assert_eq!(Map::load(&mat).unwrap(), a);
    assert_eq!(Map::load(&lm).unwrap(), b);
    // The simulator drives this map too.
    let sim = simulate_detailed(&a, &SimConfig::paper(), 1).unwrap();
    assert_eq!(sim.waypoints_reached.len(), 17);
}

/// Writes a minimal uncompressed little-endian MATLAB 5 file of real double
/// matrices `(name, rows, cols, column-major data)`.
fn write_mat(path: &Path, vars: &[(&str, u32, u32, Vec<f64>)]) {
    fn tag(out: &mut Vec<u8>, ty: u32, n: u32) {
        out.extend(ty.to_le_bytes());
        out.extend(n.to_le_bytes());
    }
    let mut out = Vec::new();
    let mut text = b"MATLAB 5.0 MAT-file, written by the metapf tests".to_vec();
    text.resize(116, b' ');
    out.extend(text);
    out.extend([0u8; 8]);
    out.extend(0x0100u16.to_le_bytes());
    out.extend(b"IM");
    for (name, rows, cols, vals) in vars {
        let mut body = Vec::new();
        tag(&mut body, 6, 8); // miUINT32 array flags
        body.extend(6u32.to_le_bytes()); // mxDOUBLE_CLASS
        body.extend(0u32.to_le_bytes());
        tag(&mut body, 5, 8); // miINT32 dimensions
        body.extend(rows.to_le_bytes());
        body.extend(cols.to_le_bytes());
        tag(&mut body, 1, name.len() as u32); // miINT8 name
        body.extend(name.as_bytes());
        body.resize(body.len().div_ceil(8) * 8, 0);
        tag(&mut body, 9, 8 * vals.len() as u32); // miDOUBLE real part
        for v in vals {
            body.extend(v.to_le_bytes());
        }
        tag(&mut out, 14, body.len() as u32); // miMATRIX
        out.extend(body);
    }
    std::fs::write(path, out).unwrap();
}

#[test]
fn mat_reader_checks_variables_and_shapes() {
    let good = tmp("good.mat");
    let lm = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    write_mat(
        &good,
        &[("lm", 2, 3, lm.clone()), ("wp", 2, 1, vec![10.0, 0.0])],
    );
    let m = Map::from_mat(&good).unwrap();
    assert_eq!(
        m.landmarks,
        vec![
            Vector2::new(1.0, 2.0),
            Vector2::new(3.0, 4.0),
            Vector2::new(5.0, 6.0)
        ]
    );
    assert_eq!(m.waypoints, vec![Vector2::new(10.0, 0.0)]);

    let wrong = tmp("wrong_shape.mat");
    write_mat(
        &wrong,
        &[("lm", 3, 2, lm.clone()), ("wp", 2, 1, vec![10.0, 0.0])],
    );
    let e = Map::from_mat(&wrong).unwrap_err().to_string();
    assert!(
        e.contains("wrong_shape.mat") && e.contains("`lm` is 3×2, expected 2×N"),
        "{e}"
    );

    let missing_var = tmp("no_wp.mat");
    write_mat(&missing_var, &[("lm", 2, 3, lm)]);
    let e = Map::from_mat(&missing_var).unwrap_err().to_string();
    assert!(
        e.contains("no_wp.mat") && e.contains("`wp` not found"),
        "{e}"
    );

    let e = Map::from_mat(&tmp("absent.mat")).unwrap_err().to_string();
    assert!(e.contains("absent.mat") && e.contains("cannot open"), "{e}");

    let junk = tmp("junk.mat");
    std::fs::write(&junk, b"this is not a mat file").unwrap();
    let e = Map::from_mat(&junk).unwrap_err().to_string();
    assert!(e.contains("junk.mat") && e.contains("MATLAB"), "{e}");
}

#[test]
fn csv_reader_names_file_and_line() {
    let lm = tmp("bad_landmarks.csv");
    let wp = tmp("bad_waypoints.csv");
    std::fs::write(&lm, "x,y\n1.0,2.0\n3.0,abc\n").unwrap();
    std::fs::write(&wp, "x,y\n10,0\n").unwrap();
    let e = Map::load(&lm).unwrap_err().to_string();
    assert!(
        e.contains("bad_landmarks.csv") && e.contains("line 3") && e.contains("`abc`"),
        "{e}"
    );

    std::fs::write(&lm, "a,b\n1,2\n").unwrap();
    let e = Map::from_csv(&lm, &wp).unwrap_err().to_string();
    assert!(e.contains("line 1") && e.contains("expected `x,y`"), "{e}");

    std::fs::write(&lm, "x,y\n1,2\n").unwrap();
    std::fs::write(&wp, "x,y\n").unwrap();
    let e = Map::from_csv(&lm, &wp).unwrap_err().to_string();
    assert!(
        e.contains("bad_waypoints.csv") && e.contains("no waypoints"),
        "{e}"
    );

    let e = Map::load(&tmp("nowhere_landmarks.csv"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("nowhere_landmarks.csv") && e.contains("cannot open"),
        "{e}"
    );
    let e = Map::load(Path::new("map.txt")).unwrap_err().to_string();
    assert!(e.contains("unknown map format"), "{e}");
}
