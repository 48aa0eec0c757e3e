//! Dead reckoning, FastSLAM 1.0, FastSLAM 2.0, DE-FastSLAM, MDE-FastSLAM
//! 2.0 and EKF-SLAM (nearest-neighbour association with a χ² gate) on the
//! real Victoria Park data set, measured against its GPS.
//!
//! ```text
//! cargo run --release --example victoria_park -- --data DIR [--particles N]
//!     [--de-particles N] [--seconds S] [--svg FILE] [--g-max G] [--patience P]
//!     [--filters dr,fs1,fs2,de,mde,ekf] [--seed S] [--raw-gps]
//!     [--optimizer NAME|FILE]
//! ```
//!
//! `DIR` holds `inputs.dat`, `measurements.dat`, `gps.dat` (default
//! `../shared/data/victoria-park`). The files become one generic
//! [`SlamLog`](metapf::slam::log::SlamLog)
//! ([`VictoriaPark::to_timed_log`]) that every filter runs on unchanged,
//! with the same noise and association for all of them:
//!
//! - vehicle: Ackermann with the laser offset ([`metapf::slam::simulation::ackermann::Ackermann::victoria_park`]);
//! - `Q = diag(0.5 m/s, 3°)²`, `R = diag(1 m, 2°)²`: see
//!   [`LogConfig`] for the reasons;
//! - unknown association with the parameters of [`victoria::association`]
//!   (EKF-SLAM uses its gate and new-landmark threshold, without pruning, as
//!   Bailey's `ekfslam` does);
//! - DE-FastSLAM and MDE-FastSLAM 2.0: the paper's presets (NP = 10,
//!   `G_max = 1000`, per-particle populations), with `--g-max` / `--patience`
//!   to shorten them (1000 generations per scan for 7,000 scans is slow);
//! - `--optimizer` adds FastSLAM 2.0 with any optimiser (a preset name or a
//!   `.toml` / `.json` optimiser file) at `--de-particles` particles.
//!
//! Each estimated path is aligned to the GPS fixes by a rigid 2-D fit
//! ([`aligned_error`]) before its RMSE and maximum error are taken. The table
//! gives those, the number of landmarks in the final map and the wall time;
//! `--svg` draws the aligned paths and maps over the GPS track. The last line
//! is a `victoria_park: key=value ...` summary.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

#[path = "common/cli.rs"]
mod cli;

use clap::Parser;
use metapf::dataset::dead_reckoning::dead_reckoning;
use metapf::dataset::victoria::{self, LogConfig, VictoriaPark};
use metapf::metrics::align::{AlignedError, Rigid2, aligned_error};
use metapf::optim::EarlyStop;
use metapf::optim::WeightOptimizer;
use metapf::optim::presets::{de_fastslam, mde_fastslam2};
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::run::run;
use metapf::slam::simulation::vehicle::Pose;
use nalgebra::Vector2;

#[derive(Parser, Debug)]
#[command(about = "SLAM filters on the Victoria Park data set, measured against GPS")]
struct Args {
    /// Directory with inputs.dat, measurements.dat, gps.dat.
    #[arg(long, default_value = "../shared/data/victoria-park")]
    data: PathBuf,
    /// Particles for FastSLAM 1.0 and 2.0.
    #[arg(long, default_value_t = 100, value_parser = cli::positive)]
    particles: usize,
    /// Particles for DE-FastSLAM and MDE-FastSLAM 2.0.
    #[arg(long, default_value_t = 10, value_parser = cli::positive)]
    de_particles: usize,
    /// Use only the first S seconds of the log.
    #[arg(long)]
    seconds: Option<f64>,
    /// Write an SVG of the aligned paths and maps over the GPS track.
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Generations per scan for DE / MDE (the presets' 1000 when absent).
    #[arg(long)]
    g_max: Option<usize>,
    /// DE / MDE early stop: generations without improvement of the best
    /// objective by more than 1e-9 (none when absent).
    #[arg(long)]
    patience: Option<usize>,
    /// Filters to run, comma-separated: dr, fs1, fs2, de, mde, ekf.
    #[arg(long, default_value = "dr,fs1,fs2,de,mde,ekf")]
    filters: String,
    /// Seed of the filters' random streams.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Keep the GPS spikes in the truth (see `LogConfig::gps_spike_speed`).
    #[arg(long)]
    raw_gps: bool,
    /// Also run FastSLAM 2.0 with this optimiser (at `--de-particles`): a
    /// preset name or a `.toml` / `.json` optimiser config file.
    #[arg(long)]
    optimizer: Option<String>,
}

/// One row of the table, with what the SVG needs.
struct Row {
    key: &'static str,
    name: String,
    particles: Option<usize>,
    outcome: Result<Outcome, String>,
}

struct Outcome {
    err: AlignedError,
    landmarks: Option<usize>,
    /// Largest particle spread over the scans (m): a diverged filter shows here.
    spread: Option<f64>,
    /// Mean optimiser generations per scan (DE / MDE).
    generations: Option<f64>,
    seconds: f64,
    /// The path after every event and the final map, in the estimate's frame.
    path: Vec<Pose>,
    map: Vec<Vector2<f64>>,
}

fn xy(p: &Pose) -> Vector2<f64> {
    Vector2::new(p.x, p.y)
}

fn main() -> std::process::ExitCode {
    cli::exit(app(Args::parse()))
}

fn app(args: Args) -> Result<(), Box<dyn std::error::Error>> {
    let wanted: Vec<&str> = args.filters.split(',').map(str::trim).collect();
    const KNOWN: [&str; 6] = ["dr", "fs1", "fs2", "de", "mde", "ekf"];
    if let Some(bad) = wanted.iter().find(|f| !KNOWN.contains(f)) {
        return Err(format!(
            "--filters: unknown filter `{bad}`; known: {}",
            KNOWN.join(", ")
        )
        .into());
    }

    // a --svg that cannot be written fails before any filter runs
    if let Some(path) = &args.svg {
        let parent = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        if !parent.is_dir() || path.is_dir() {
            return Err(format!(
                "--svg {}: {} is not a directory one can write a file into",
                path.display(),
                if path.is_dir() { path } else { parent }.display()
            )
            .into());
        }
    }
    // a bad optimiser name or file fails before the data are read
    let extra = match &args.optimizer {
        Some(arg) => cli::optimizer(arg)?,
        None => None,
    };
    let t0 = Instant::now();
    let vp = VictoriaPark::load(&args.data)?;
    let cfg = LogConfig {
        seconds: args.seconds,
        gps_spike_speed: if args.raw_gps {
            None
        } else {
            LogConfig::default().gps_spike_speed
        },
        ..LogConfig::default()
    };
    let timed = vp.to_timed_log(&cfg)?;
    let log = &timed.log;
    let gps: Vec<Vector2<f64>> = log.truth.iter().map(|f| f.xy).collect();
    let detections: usize = log
        .events
        .iter()
        .map(|e| match e {
            metapf::slam::log::Event::Observe { z } => z.len(),
            _ => 0,
        })
        .sum();
    println!(
        "Victoria Park {}: {:.0} s, {} events ({} controls, {} scans, {} detections in {}-{} m), {} GPS fixes (of {}), read in {:.2} s",
        args.data.display(),
        timed.times.last().copied().unwrap_or(0.0),
        log.events.len(),
        log.control_steps(),
        log.observation_epochs(),
        detections,
        cfg.range_min,
        cfg.range_max,
        gps.len(),
        vp.gps
            .iter()
            .filter(|g| args.seconds.is_none_or(|s| g.t <= s))
            .count(),
        t0.elapsed().as_secs_f64()
    );
    println!(
        "noise: sigma_v {} m/s, sigma_g {:.1} deg, sigma_r {} m, sigma_b {:.1} deg; association {:?}",
        cfg.sigma_v,
        cfg.sigma_g.to_degrees(),
        cfg.sigma_r,
        cfg.sigma_b.to_degrees(),
        victoria::association()
    );

    let base = SlamConfig {
        particles: args.particles,
        seed: args.seed,
        association: victoria::association(),
        ..SlamConfig::default()
    };
    let early_stop = args.patience.map(|patience| EarlyStop {
        tolerance: 1e-9,
        patience,
    });
    let de: Box<dyn WeightOptimizer> = {
        let mut d = de_fastslam();
        d.g_max = args.g_max.unwrap_or(d.g_max);
        d.early_stop = early_stop;
        Box::new(d)
    };
    let mde: Box<dyn WeightOptimizer> = {
        let mut d = mde_fastslam2();
        d.g_max = args.g_max.unwrap_or(d.g_max);
        d.early_stop = early_stop;
        Box::new(d)
    };
    let g_max = args.g_max.unwrap_or(de_fastslam().g_max);
    let patience = args.patience.map_or("none".to_string(), |p| p.to_string());

    let mut rows = Vec::new();
    if wanted.contains(&"dr") {
        let t = Instant::now();
        let dr = dead_reckoning(log);
        let seconds = t.elapsed().as_secs_f64();
        let est: Vec<_> = dr.estimates.iter().map(xy).collect();
        rows.push(Row {
            key: "dr",
            name: "dead reckoning".into(),
            particles: None,
            outcome: aligned_error(&est, &gps)
                .map(|err| Outcome {
                    err,
                    landmarks: None,
                    spread: None,
                    generations: None,
                    seconds,
                    path: dr.path,
                    map: vec![],
                })
                .map_err(|e| e.to_string()),
        });
    }
    let mut filters: Vec<(&str, String, Algorithm, SlamConfig)> = vec![
        (
            "fs1",
            "FastSLAM 1.0".into(),
            Algorithm::FastSlam1,
            base.clone(),
        ),
        (
            "fs2",
            "FastSLAM 2.0".into(),
            Algorithm::FastSlam2,
            base.clone(),
        ),
        (
            "de",
            "DE-FastSLAM".into(),
            Algorithm::FastSlam2,
            SlamConfig {
                particles: args.de_particles,
                optimizer: Some(de),
                ..base.clone()
            },
        ),
        (
            "mde",
            "MDE-FastSLAM 2.0".into(),
            Algorithm::FastSlam2,
            SlamConfig {
                particles: args.de_particles,
                optimizer: Some(mde),
                ..base.clone()
            },
        ),
        ("ekf", "EKF-SLAM".into(), Algorithm::EkfSlam, base.clone()),
    ];
    if let Some(opt) = extra {
        let cfg = SlamConfig {
            particles: args.de_particles,
            optimizer: Some(opt),
            ..base.clone()
        };
        filters.push((
            "opt",
            format!(
                "FS2 + {}",
                cfg.optimizer.as_ref().map_or(String::new(), |o| o.name())
            ),
            Algorithm::FastSlam2,
            cfg,
        ));
    }
    for (key, name, alg, cfg) in filters {
        if !wanted.contains(&key) && key != "opt" {
            continue;
        }
        let particles = (alg != Algorithm::EkfSlam).then_some(cfg.particles);
        let outcome = run(&alg, log, &cfg)
            .map_err(|e| e.to_string())
            .and_then(|r| {
                let est: Vec<_> = r.estimates.iter().map(xy).collect();
                let err = aligned_error(&est, &gps).map_err(|e| e.to_string())?;
                if r.path.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
                    return Err("the path is not finite".into());
                }
                let spread = r.pose_spread.iter().copied().fold(0.0, f64::max);
                if !spread.is_finite() || r.pose_spread.iter().any(|s| !s.is_finite()) {
                    return Err("the particle spread is not finite".into());
                }
                // EKF-SLAM has no particles, so no spread
                let spread = (!r.pose_spread.is_empty()).then_some(spread);
                let generations =
                    (cfg.optimizer.is_some() && !r.generations.is_empty()).then(|| {
                        r.generations.iter().sum::<usize>() as f64 / r.generations.len() as f64
                    });
                Ok(Outcome {
                    err,
                    landmarks: Some(r.map_size),
                    spread,
                    generations,
                    seconds: r.wall_time_s,
                    path: r.path,
                    map: r.map,
                })
            });
        rows.push(Row {
            key,
            name,
            particles,
            outcome,
        });
        eprintln!("{} done", rows.last().map_or("", |r: &Row| r.name.as_str()));
    }

    println!(
        "\n{:<18} {:>9} {:>16} {:>14} {:>10} {:>17} {:>9}",
        "filter",
        "particles",
        "RMSE vs GPS (m)",
        "max error (m)",
        "landmarks",
        "max spread (m)",
        "time (s)"
    );
    let mut summary = format!(
        "victoria_park: seconds={} fixes={} particles={} de_particles={} g_max={g_max} patience={patience}",
        args.seconds.map_or("all".to_string(), |s| s.to_string()),
        gps.len(),
        args.particles,
        args.de_particles,
    );
    for row in &rows {
        let n = row.particles.map_or("-".to_string(), |n| n.to_string());
        match &row.outcome {
            Ok(o) => {
                let lm = o.landmarks.map_or("-".to_string(), |n| n.to_string());
                let spread = o.spread.map_or("-".to_string(), |s| format!("{s:.2}"));
                println!(
                    "{:<18} {n:>9} {:>16.2} {:>14.2} {lm:>10} {spread:>17} {:>9.2}",
                    row.name, o.err.rmse, o.err.max, o.seconds
                );
                write!(
                    summary,
                    " {k}_rmse={:.3} {k}_max={:.2} {k}_time={:.2}",
                    o.err.rmse,
                    o.err.max,
                    o.seconds,
                    k = row.key
                )?;
                if let Some(lm) = o.landmarks {
                    write!(summary, " {}_landmarks={lm}", row.key)?;
                }
                if let Some(g) = o.generations {
                    write!(summary, " {}_generations_per_scan={g:.1}", row.key)?;
                }
            }
            Err(e) => {
                println!("{:<18} {n:>9} n/a: {e}", row.name);
                write!(summary, " {}=n/a", row.key)?;
            }
        }
    }
    if let Some(path) = &args.svg {
        std::fs::write(path, svg(&gps, &timed.truth_times, &rows))
            .map_err(|e| format!("--svg {}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    println!("{summary}");
    // a filter that failed makes the run fail, after the table is printed
    match rows
        .iter()
        .find_map(|r| r.outcome.as_ref().err().map(|e| (&r.name, e)))
    {
        Some((name, e)) => Err(format!("{name}: {e}").into()),
        None => Ok(()),
    }
}

/// Colours of the paths (dead reckoning first), GPS in grey.
const COLOURS: [&str; 6] = [
    "#999900", "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
];

/// A plain-text SVG: the GPS track (broken where it has a gap over 1.5 s),
/// each filter's aligned path (decimated to ~0.5 m steps) and final map
/// (circles), a legend and a scale bar.
fn svg(gps: &[Vector2<f64>], gps_t: &[f64], rows: &[Row]) -> String {
    let drawn: Vec<(&Row, &Outcome, Rigid2)> = rows
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok().map(|o| (r, o, o.err.transform)))
        .collect();
    let paths: Vec<Vec<Vector2<f64>>> = drawn
        .iter()
        .map(|(_, o, tf)| decimate(o.path.iter().map(|p| tf.apply(&xy(p))), 0.5))
        .collect();
    let maps: Vec<Vec<Vector2<f64>>> = drawn
        .iter()
        .map(|(_, o, tf)| o.map.iter().map(|m| tf.apply(m)).collect())
        .collect();
    // Frame: the GPS track (plus a margin); other points may fall outside.
    let (mut lo, mut hi) = (
        Vector2::repeat(f64::INFINITY),
        Vector2::repeat(f64::NEG_INFINITY),
    );
    for p in gps.iter().chain(maps.iter().flatten()) {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    if !(lo.x.is_finite() && hi.x.is_finite()) {
        lo = Vector2::zeros();
        hi = Vector2::repeat(1.0);
    }
    let margin = 10.0;
    lo -= Vector2::repeat(margin);
    hi += Vector2::repeat(margin);
    let width = 1000.0;
    let scale = width / (hi.x - lo.x).max(1e-9);
    let height = ((hi.y - lo.y) * scale).max(1.0);
    let px = |p: &Vector2<f64>| ((p.x - lo.x) * scale, (hi.y - p.y) * scale);
    let polyline = |pts: &[Vector2<f64>], colour: &str, w: f64| {
        let mut s = String::new();
        for p in pts {
            let (x, y) = px(p);
            let _ = write!(s, "{x:.1},{y:.1} ");
        }
        format!(
            "<polyline fill=\"none\" stroke=\"{colour}\" stroke-width=\"{w}\" stroke-linejoin=\"round\" points=\"{}\"/>\n",
            s.trim_end()
        )
    };
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width:.0}\" height=\"{height:.0}\" viewBox=\"0 0 {width:.0} {height:.0}\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let mut start = 0;
    for i in 1..=gps.len() {
        if i == gps.len() || gps_t[i] - gps_t[i - 1] > 1.5 {
            out += &polyline(&gps[start..i], "#bbbbbb", 3.0);
            start = i;
        }
    }
    for (k, pts) in paths.iter().enumerate() {
        out += &polyline(pts, COLOURS[k % COLOURS.len()], 1.2);
    }
    for (k, m) in maps.iter().enumerate() {
        let _ = writeln!(
            out,
            "<g fill=\"none\" stroke=\"{}\" stroke-width=\"0.8\">",
            COLOURS[k % COLOURS.len()]
        );
        for p in m {
            let (x, y) = px(p);
            let _ = writeln!(out, "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"2.5\"/>");
        }
        out += "</g>\n";
    }
    // Legend and scale bar.
    let mut entries = vec![("GPS".to_string(), "#bbbbbb")];
    for (k, (r, o, _)) in drawn.iter().enumerate() {
        entries.push((
            format!("{} (RMSE {:.2} m)", r.name, o.err.rmse),
            COLOURS[k % COLOURS.len()],
        ));
    }
    let _ = writeln!(
        out,
        "<rect x=\"8\" y=\"8\" width=\"300\" height=\"{}\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#444\"/>",
        20 * entries.len() + 30
    );
    for (i, (label, colour)) in entries.iter().enumerate() {
        let y = 26 + 20 * i;
        let _ = writeln!(
            out,
            "<line x1=\"16\" y1=\"{y}\" x2=\"40\" y2=\"{y}\" stroke=\"{colour}\" stroke-width=\"3\"/>\
             <text x=\"48\" y=\"{}\" font-family=\"sans-serif\" font-size=\"12\">{label}</text>",
            y + 4
        );
    }
    let y = 26 + 20 * entries.len();
    // The longest of 1, 2, 5 × 10^k m that fits in 200 px.
    let metres = [1.0, 2.0, 5.0]
        .iter()
        .flat_map(|m| (0..5).map(move |k| m * 10f64.powi(k)))
        .filter(|m| m * scale <= 200.0)
        .fold(1.0, f64::max);
    let bar = metres * scale;
    let _ = writeln!(
        out,
        "<line x1=\"16\" y1=\"{y}\" x2=\"{:.1}\" y2=\"{y}\" stroke=\"black\" stroke-width=\"2\"/>\
         <text x=\"{:.1}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"12\">{metres} m; circles: final maps</text>",
        16.0 + bar,
        24.0 + bar,
        y + 4
    );
    out += "</svg>\n";
    out
}

/// Keeps a point when it is at least `step` from the last one kept.
fn decimate(points: impl Iterator<Item = Vector2<f64>>, step: f64) -> Vec<Vector2<f64>> {
    let mut out: Vec<Vector2<f64>> = Vec::new();
    for p in points {
        if out.last().is_none_or(|q| (p - q).norm() >= step) {
            out.push(p);
        }
    }
    out
}
