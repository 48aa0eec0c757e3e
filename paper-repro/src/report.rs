//! `REPORT.md`: what was run, the tables, links to the figures, and a
//! discussion generated from the measured numbers plus fixed text about the
//! known differences from the paper.
//!
//! Everything above the line [`RUN_INFO_MARKER`] depends only on the config
//! and the run records (so a merged shard output reproduces it exactly);
//! machine, threads and timings come after it.

use crate::config::Experiment;
use crate::record::{RunInfo, RunRecord};
use crate::stats::Summary;
use crate::tables::{self, Cells, Metric};
use std::collections::BTreeMap;
use std::fmt::Write;

/// The line after which the report holds machine- and timing-dependent text.
pub const RUN_INFO_MARKER: &str =
    "<!-- run-info: everything below depends on the machine and on timing -->";

/// Renders the report. `infos` holds one [`RunInfo`] per invocation that
/// produced the records (one for a full run, one per shard after a merge).
pub fn render(
    exp: &Experiment,
    infos: &[RunInfo],
    records: &[RunRecord],
    jobs_total: usize,
) -> String {
    let cells = tables::cells(exp, records);
    let mut s = String::new();
    let info = &infos[0];
    let _ = writeln!(s, "# Reproduction report: {}\n", exp.name);
    if !exp.description.trim().is_empty() {
        let _ = writeln!(s, "{}\n", exp.description.trim());
    }
    what_was_run(&mut s, exp, info, jobs_total);
    results(&mut s, exp, &cells);
    discussion(&mut s, exp, &cells);
    if exp.recorded.is_some() {
        crate::recorded::notes(&mut s);
    } else {
        known_differences(&mut s);
    }
    s += &crate::floors::verdict(exp, &cells);
    let _ = writeln!(s, "{RUN_INFO_MARKER}\n");
    run_information(&mut s, exp, infos, records);
    s
}

fn what_was_run(s: &mut String, exp: &Experiment, info: &RunInfo, jobs_total: usize) {
    let _ = writeln!(s, "## What was run\n");
    let _ = writeln!(
        s,
        "- Config: `{}` (experiment `{}`).",
        exp.source.label(),
        exp.name
    );
    let o = &exp.overrides;
    if o.runs.is_some() || o.seed.is_some() || o.map.is_some() || o.data.is_some() {
        let _ = writeln!(
            s,
            "- Command-line overrides: runs {:?}, seed {:?}, map {:?}, data {:?}.",
            o.runs, o.seed, o.map, o.data
        );
    }
    if let Some(d) = &exp.recorded {
        let _ = writeln!(
            s,
            "- Data: the recorded log `{}` (reader `{}`), settings {}; the reference is its GPS, \
             and every path is aligned to it by a rigid 2-D fit before its error is taken.",
            d.dir.display(),
            d.reader,
            if d.log.is_empty() {
                "the reader's defaults".to_string()
            } else {
                format!("`{}` over the reader's defaults", inline(&d.log))
            }
        );
    } else {
        let _ = writeln!(
            s,
            "- Map: `{}` — {} landmarks, {} waypoints.",
            info.map.source,
            info.map.landmarks.len(),
            info.map.waypoints.len()
        );
        let ov = if exp.sim_overrides.is_empty() {
            "no overrides".to_string()
        } else {
            format!("overrides `{}`", inline(&exp.sim_overrides))
        };
        let _ = writeln!(s, "- Simulator: preset `{}`, {ov}.", exp.sim_preset);
    }
    let _ = writeln!(
        s,
        "- Filter settings (`[slam]`): {}.",
        if exp.slam.is_empty() {
            "defaults".to_string()
        } else {
            format!("`{}`", inline(&exp.slam))
        }
    );
    if exp.recorded.is_some() {
        let _ = writeln!(
            s,
            "- Seeds: base seed {}. Every run filters the same recorded log; each filter's own seed is \
             derived from (seed, k, particles) and is the same for every algorithm (common random \
             numbers: run k of two algorithms draws the proposals and the resampling from the same \
             streams, the optimiser from its own), so runs differ only in the filter's randomness \
             (the data seed of a record is unused).",
            exp.seed
        );
    } else {
        let _ = writeln!(
            s,
            "- Seeds: base seed {}. Run k of every algorithm and particle count filters the same simulated data \
             (data seed derived from (seed, k): common random numbers); each filter's own seed is derived from \
             (seed, k, particles), the same for every algorithm: run k of two algorithms draws the \
             proposals and the resampling from the same streams, the optimiser from its own.",
            exp.seed
        );
    }
    let _ = writeln!(s, "- Jobs (filter runs): {jobs_total}.");
    if let Some(f) = &exp.figures {
        let _ = writeln!(
            s,
            "- Figures 2–4 show run {} with {} particles (a single run, not a mean over runs).",
            f.run, f.particles
        );
    }
    if let Some(sw) = &exp.sweep {
        let _ = writeln!(
            s,
            "- Fig. 5 sweep: particle counts {:?}, {} runs each (runs shared with the tables where they overlap).",
            sw.particles, sw.runs
        );
    }
    let _ = writeln!(
        s,
        "\n| Algorithm | Filter | Optimiser | Particles | Runs | Optimiser config |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for a in &exp.algorithms {
        let (name, cfg) = match &a.optimizer {
            None => ("none".to_string(), String::new()),
            Some(o) => (o.name(), serde_json::to_string(o).unwrap_or_default()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:?} | {} | {} |",
            tables::md_cell(&a.name),
            a.filter,
            name,
            a.particles,
            a.runs,
            if cfg.is_empty() {
                "—".into()
            } else {
                format!("`{cfg}`")
            }
        );
    }
    let _ = writeln!(s);
}

fn inline(t: &toml::Table) -> String {
    let v = toml::Value::Table(t.clone());
    v.to_string().replace('\n', " ")
}

fn results(s: &mut String, exp: &Experiment, cells: &Cells<'_>) {
    let _ = writeln!(s, "## Results\n");
    if exp.paper_tables {
        let _ = writeln!(s, "### Table 2 — robot RMSE ([table2.csv](table2.csv))\n");
        let _ = writeln!(
            s,
            "{}",
            tables::rmse_table(exp, cells, Metric::RobotRmse, true).markdown()
        );
        let _ = writeln!(
            s,
            "### Table 3 — landmark RMSE ([table3.csv](table3.csv))\n"
        );
        let _ = writeln!(
            s,
            "{}",
            tables::rmse_table(exp, cells, Metric::LandmarkRmse, true).markdown()
        );
    }
    let stem = &exp.summary_name;
    let _ = writeln!(s, "### All metrics ([{stem}.csv]({stem}.csv))\n");
    let _ = writeln!(
        s,
        "Means over the runs. NEES of the pose against the particle-mixture covariance (at the fixes where \
         it is defined: not at a singular covariance such as every filter's at the first fix; the median is \
         robust to collapsed particle sets; “in 95 % band” = the share of those fixes inside the \
         per-fix 95 % band of χ²(3), 95 % for a consistent filter; a mean NEES of 10³ or more says \
         only that the set collapsed); ESS before the resampling check; “distinct” = \
         distinct particles after the resampling check of each epoch that re-observed a landmark (M when it \
         did not resample); pose spread = √trace of the weighted xy covariance of the particle poses; \
         generations = optimiser generations per observation epoch; last improving generation = the \
         last generation that lowered a search's best objective, averaged over the searches (one per \
         particle and epoch): after it, a search's best objective value no longer changed.\n"
    );
    let _ = writeln!(s, "{}", tables::summary_table(exp, cells, true).markdown());
    if exp.recorded.is_some() {
        s.push_str(&crate::recorded::sections(exp, cells));
    }
    // recorded data: the paired differences are in the recorded sections
    if exp.algorithms.len() > 1 && exp.recorded.is_none() {
        let base = &exp.algorithms[0].name;
        let _ = writeln!(s, "### Paired differences against {base}\n");
        let _ = writeln!(
            s,
            "Difference of robot RMSE (algorithm − {base}) over runs with the same data; a 95 % CI that \
             excludes 0 is a difference beyond run-to-run noise. “Better” counts the runs in which the \
             algorithm's RMSE is lower.\n"
        );
        let _ = writeln!(
            s,
            "| Algorithm | N | Mean difference [m] | 95 % CI [m] | Better in |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (&(a, p), cell) in cells {
            if a == 0 {
                continue;
            }
            let Some(b) = cells.get(&(0, p)) else {
                continue;
            };
            if let Some(d) = tables::paired_difference(cell, b, Metric::RobotRmse) {
                let better = better_count(cell, b);
                let ci = d
                    .ci_bounds()
                    .map(|(l, h)| format!("[{l:.4}, {h:.4}]"))
                    .unwrap_or("—".into());
                let _ = writeln!(
                    s,
                    "| {} | {p} | {:+.4} | {ci} | {} of {} |",
                    tables::md_cell(&exp.algorithms[a].name),
                    d.mean,
                    better,
                    d.n
                );
            }
        }
        let _ = writeln!(s);
    }
    s.push_str(&equal_cost_section(exp, cells));
    {
        let _ = writeln!(s, "## Figures\n");
        if exp.figures.is_some() {
            for (f, what) in [
                ("fig1_map.svg", "Fig. 1 — map, waypoints and true path"),
                (
                    "fig2_paths.svg",
                    "Fig. 2 — estimated vs true path and landmarks",
                ),
                (
                    "fig3_robot_pe.svg",
                    "Fig. 3 — robot positioning error in X and Y over time",
                ),
                (
                    "fig4_landmark_pe.svg",
                    "Fig. 4 — landmark positioning error in X and Y",
                ),
            ] {
                if exp.recorded.is_some() && f == "fig4_landmark_pe.svg" {
                    continue; // no true map
                }
                let _ = writeln!(s, "- [{what}]({f})");
            }
        }
        if exp.sweep.is_some() {
            let _ = writeln!(
                s,
                "- [Fig. 5 — robot RMSE vs number of particles](fig5_rmse_vs_particles.svg)"
            );
        }
        let _ = writeln!(
            s,
            "- [Fig. 6 — per-run robot RMSE of every algorithm and floor beside the paper's means](fig6_rmse_per_run.svg)"
        );
        let _ = writeln!(s);
    }
}

/// The rows that name a `baseline`, each paired run for run with it at the
/// baseline's particle count of the same position (e.g. FastSLAM 2.0 with as
/// many particles as cost the same CPU time); empty when none does.
fn equal_cost_section(exp: &Experiment, cells: &Cells<'_>) -> String {
    let mut s = String::new();
    let pairs: Vec<(usize, usize)> = exp
        .algorithms
        .iter()
        .enumerate()
        .filter_map(|(a, spec)| spec.baseline.map(|b| (a, b)))
        .collect();
    if pairs.is_empty() {
        return s;
    }
    let _ = writeln!(s, "### Paired differences against each row's baseline\n");
    let _ = writeln!(
        s,
        "Each row against the algorithm its config names as `baseline`, at the baseline's particle \
         count of the same position, over runs with the same data: robot and landmark RMSE \
         differences (row − baseline) with 95 % CIs; filter time = mean wall time of the filter per \
         run (CPU time when the run used one thread). “Better” counts the runs in which the row's \
         robot RMSE is lower.\n"
    );
    let _ = writeln!(
        s,
        "| Algorithm | N | Filter time [s] | Baseline | N | Filter time [s] | Robot RMSE difference [m] | 95 % CI | Landmark RMSE difference [m] | 95 % CI | Better in |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    let time = |c: &[&RunRecord]| c.iter().map(|r| r.wall_time_s).sum::<f64>() / c.len() as f64;
    let ci = |d: &crate::stats::Summary| {
        d.ci_bounds()
            .map(|(l, h)| format!("[{l:+.4}, {h:+.4}]"))
            .unwrap_or("—".into())
    };
    for (a, b) in pairs {
        let (sa, sb) = (&exp.algorithms[a], &exp.algorithms[b]);
        for (&p, &q) in sa.particles.iter().zip(&sb.particles) {
            let (Some(ca), Some(cb)) = (cells.get(&(a, p)), cells.get(&(b, q))) else {
                continue;
            };
            let (Some(r), Some(l)) = (
                tables::paired_difference(ca, cb, Metric::RobotRmse),
                tables::paired_difference(ca, cb, Metric::LandmarkRmse),
            ) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {} | {p} | {:.4} | {} | {q} | {:.4} | {:+.4} | {} | {:+.4} | {} | {} of {} |",
                tables::md_cell(&sa.name),
                time(ca),
                tables::md_cell(&sb.name),
                time(cb),
                r.mean,
                ci(&r),
                l.mean,
                ci(&l),
                better_count(ca, cb),
                r.n
            );
        }
    }
    let _ = writeln!(s);
    s
}

fn better_count(a: &[&RunRecord], b: &[&RunRecord]) -> usize {
    let by_run: BTreeMap<usize, f64> = b.iter().map(|r| (r.run, r.robot_rmse)).collect();
    a.iter()
        .filter(|r| by_run.get(&r.run).is_some_and(|&v| r.robot_rmse < v))
        .count()
}

/// Per particle count: (algorithm index, summary) for every particle filter
/// that has it (EKF-SLAM and the smoother have no particle count; the floors
/// section speaks of them).
fn by_particles(
    exp: &Experiment,
    cells: &Cells<'_>,
    metric: Metric,
) -> BTreeMap<usize, Vec<(usize, Summary)>> {
    let mut out: BTreeMap<usize, Vec<(usize, Summary)>> = BTreeMap::new();
    for (&(a, p), cell) in cells {
        if exp.algorithms[a].particle_free() {
            continue;
        }
        if let Some(s) = tables::summarize(cell, metric) {
            out.entry(p).or_default().push((a, s));
        }
    }
    out
}

fn discussion(s: &mut String, exp: &Experiment, cells: &Cells<'_>) {
    let _ = writeln!(s, "## Discussion (generated from the measured numbers)\n");
    let name = |a: usize| exp.algorithms[a].name.as_str();
    for metric in [Metric::RobotRmse, Metric::LandmarkRmse] {
        for (p, mut v) in by_particles(exp, cells, metric) {
            if v.len() < 2 {
                continue;
            }
            v.sort_by(|x, y| x.1.mean.total_cmp(&y.1.mean));
            let order: Vec<String> = v
                .iter()
                .map(|(a, sm)| format!("{} {:.4} m", name(*a), sm.mean))
                .collect();
            let _ = write!(
                s,
                "- {} at {p} particles, lowest first: {}.",
                metric.label(),
                order.join(" < ")
            );
            // the paper's order at this particle count, when every algorithm has a value
            let mut paper: Vec<(usize, f64)> = Vec::new();
            for (a, _) in &v {
                if let Some(q) = metric.paper(exp, *a, p) {
                    paper.push((*a, q));
                }
            }
            if paper.len() == v.len() {
                paper.sort_by(|x, y| x.1.total_cmp(&y.1));
                let same = paper.iter().map(|x| x.0).eq(v.iter().map(|x| x.0));
                let po: Vec<&str> = paper.iter().map(|x| name(x.0)).collect();
                let _ = write!(
                    s,
                    " The paper's order ({}) is {}.",
                    po.join(" < "),
                    if same { "reproduced" } else { "not reproduced" }
                );
            }
            // is the winner's lead beyond noise? (paired, same data)
            if metric == Metric::RobotRmse
                && let (Some(c1), Some(c2)) = (cells.get(&(v[0].0, p)), cells.get(&(v[1].0, p)))
                && let Some(d) = tables::paired_difference(c1, c2, metric)
                && let Some((lo, hi)) = d.ci_bounds()
            {
                let verdict = if hi < 0.0 {
                    "beyond run-to-run noise"
                } else {
                    "within run-to-run noise"
                };
                let _ = write!(
                    s,
                    " The lead of {} over {} is {:.4} m (paired 95 % CI [{:.4}, {:.4}]): {verdict}.",
                    name(v[0].0),
                    name(v[1].0),
                    -d.mean,
                    -hi,
                    -lo
                );
            }
            let _ = writeln!(s);
        }
    }
    // ratios to the paper
    for metric in [Metric::RobotRmse, Metric::LandmarkRmse] {
        for (a, spec) in exp.algorithms.iter().enumerate() {
            let ratios: Vec<(usize, f64)> = spec
                .particles
                .iter()
                .filter_map(|&p| {
                    let m = tables::summarize(cells.get(&(a, p))?, metric)?.mean;
                    Some((p, m / metric.paper(exp, a, p)?))
                })
                .collect();
            if !ratios.is_empty() {
                let r: Vec<String> = ratios
                    .iter()
                    .map(|(p, r)| format!("{r:.2} at {p}"))
                    .collect();
                let _ = writeln!(
                    s,
                    "- {} {}: ours / paper = {}.",
                    spec.name,
                    metric.label(),
                    r.join(", ")
                );
            }
        }
    }
    // relative improvement over the first algorithm, ours vs paper's
    if exp.algorithms.len() > 1 {
        for (a, spec) in exp.algorithms.iter().enumerate().skip(1) {
            for &p in &spec.particles {
                let (Some(c), Some(b)) = (cells.get(&(a, p)), cells.get(&(0, p))) else {
                    continue;
                };
                let (Some(m), Some(m0)) = (
                    tables::summarize(c, Metric::RobotRmse),
                    tables::summarize(b, Metric::RobotRmse),
                ) else {
                    continue;
                };
                let ours = 100.0 * (1.0 - m.mean / m0.mean);
                let paper = metric_pair(exp, a, p).map(|(q, q0)| 100.0 * (1.0 - q / q0));
                let _ = write!(
                    s,
                    "- {} vs {} at {p} particles: robot RMSE {} by {:.1} %",
                    spec.name,
                    exp.algorithms[0].name,
                    if ours >= 0.0 { "lower" } else { "higher" },
                    ours.abs()
                );
                match paper {
                    Some(q) => {
                        let _ = writeln!(
                            s,
                            " (paper: {} by {:.1} %).",
                            if q >= 0.0 { "lower" } else { "higher" },
                            q.abs()
                        );
                    }
                    None => {
                        let _ = writeln!(s, ".");
                    }
                }
            }
        }
    }
    // trend with particles
    for (a, spec) in exp.algorithms.iter().enumerate() {
        if spec.particles.len() < 2 {
            continue;
        }
        let (p0, p1) = (
            spec.particles[0],
            *spec.particles.last().unwrap_or(&spec.particles[0]),
        );
        let get = |p| {
            cells
                .get(&(a, p))
                .and_then(|c| tables::summarize(c, Metric::RobotRmse))
        };
        if let (Some(x), Some(y)) = (get(p0), get(p1)) {
            let _ = writeln!(
                s,
                "- {}: robot RMSE {} from {:.4} m at {p0} particles to {:.4} m at {p1}.",
                spec.name,
                if y.mean < x.mean {
                    "decreases"
                } else {
                    "does not decrease"
                },
                x.mean,
                y.mean
            );
        }
    }
    // diversity claim
    if exp.algorithms.len() > 1 {
        let _ = writeln!(
            s,
            "\nThe paper says the optimiser “keeps diversity among particles”. Measured (distinct particles \
             after resampling, mean; pose spread, mean):\n"
        );
        for (&(a, p), cell) in cells {
            let d = tables::diagnostics(cell);
            let Some(b) = cells.get(&(0, p)).map(|b| tables::diagnostics(b)) else {
                continue;
            };
            if a == 0 {
                continue;
            }
            let cmp = |x: Option<f64>, y: Option<f64>| match (x, y) {
                (Some(x), Some(y)) => format!(
                    "{x:.2} vs {y:.2} ({})",
                    if x > y * 1.02 {
                        "more"
                    } else if x < y * 0.98 {
                        "less"
                    } else {
                        "about the same"
                    }
                ),
                _ => "n/a".to_string(),
            };
            let _ = writeln!(
                s,
                "- {} at {p} vs {}: distinct particles after resampling checks {}; pose spread {} m.",
                exp.algorithms[a].name,
                exp.algorithms[0].name,
                cmp(d.unique_mean, b.unique_mean),
                cmp(d.spread, b.spread)
            );
        }
    }
    let _ = writeln!(s);
}

fn metric_pair(exp: &Experiment, a: usize, p: usize) -> Option<(f64, f64)> {
    Some((
        Metric::RobotRmse.paper(exp, a, p)?,
        Metric::RobotRmse.paper(exp, 0, p)?,
    ))
}

fn known_differences(s: &mut String) {
    let _ = writeln!(
        s,
        "## Known differences from the paper (fixed text)\n\n\
- **Run-to-run spread of the reference.** The paper's filters are built on Bailey's MATLAB FastSLAM code. \
  Run under Octave with the paper's settings, that reference gives FastSLAM 2.0 robot RMSEs between 0.8 and \
  3.5 m at 10 particles (mean 2.1 m over 6 seeds), varying widely with the seed. A single table entry from \
  the paper is therefore itself uncertain by about a metre; the CIs above show ours.\n\
- **Fitness (eq. 21).** The optimisers score a pose with exp(−½ νᵀ R⁻¹ ν) as the paper writes it: it ignores \
  the uncertainty of each particle's map (the FastSLAM weight uses S = H_f P_f H_fᵀ + R). The optimiser \
  therefore pulls each pose toward whatever its own, possibly wrong, map predicts, and the weight set from it \
  is not a posterior weight.\n\
- **Generations.** The paper runs G_max = 1000 generations with NP = 10. The configs here use an early stop \
  (no improvement of the best objective beyond a tolerance for `patience` generations) so that the whole \
  experiment fits the time budget; the generations actually used are in the tables, and the ablation config \
  has a G_max = 1000 / no-early-stop variant on fewer runs.\n\
- **Unstated details.** The paper does not say how many loops of the course are driven (one is used), how the \
  population of NP = 10 relates to 10/30/50 particles (the configs state the population scope they use), \
  which resampler and ESS threshold are used, or how the LDIF/HDIF ranking (eqs 19–20) is evaluated for \
  poses (f of a difference vector is not defined; the default ranks by the mean objective of each pair's \
  endpoints).\n\
- **Map.** Unless `--map` names the paper's `example_webmap.mat`, the runs use the project's own built-in \
  map, so absolute RMSEs are not comparable with the paper's; orderings and ratios between algorithms are.\n\
- **Not tuned.** No setting was chosen to move the numbers toward the paper's.\n"
    );
}

fn run_information(s: &mut String, exp: &Experiment, infos: &[RunInfo], records: &[RunRecord]) {
    let _ = writeln!(s, "## Run information\n");
    let m = &infos[0].machine;
    let _ = writeln!(
        s,
        "- Machine: {} {} with {} logical CPUs{}; metapf {}.",
        m.os,
        m.arch,
        m.cpus,
        m.host
            .as_deref()
            .map(|h| format!(" (host `{h}`)"))
            .unwrap_or_default(),
        infos[0].metapf_version
    );
    if infos.len() == 1 && infos[0].shard.is_none() {
        let i = &infos[0];
        if i.jobs_resumed > 0 {
            let _ = writeln!(
                s,
                "- Wall time of the last invocation (`--resume`): {:.1} s ({:.2} min) for the {} \
                 of {} jobs it ran on {} threads; the other {} were run by an earlier, \
                 interrupted invocation, whose wall time is not recorded (the per-run filter \
                 times below cover every job).",
                i.elapsed_s,
                i.elapsed_s / 60.0,
                i.jobs_run - i.jobs_resumed,
                i.jobs_run,
                i.threads,
                i.jobs_resumed
            );
        } else {
            let _ = writeln!(
                s,
                "- Total wall time: {:.1} s ({:.2} min) for {} jobs on {} threads.",
                i.elapsed_s,
                i.elapsed_s / 60.0,
                i.jobs_run,
                i.threads
            );
        }
        if let Some(c) = i.cpu_s {
            let _ = writeln!(
                s,
                "- CPU time: {c:.1} s, i.e. {:.2} cores busy on average; wall time is longer than \
                 CPU time / threads when other work shares the machine.",
                c / i.elapsed_s.max(1e-9)
            );
        }
    } else {
        let total: f64 = infos.iter().map(|i| i.elapsed_s).sum();
        let longest = infos.iter().map(|i| i.elapsed_s).fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "- Merged from {} shards: wall time summed over shards {:.1} s, longest shard {:.1} s.",
            infos.len(),
            total,
            longest
        );
        for i in infos {
            if let Some((k, n)) = i.shard {
                let host = i.machine.host.as_deref().unwrap_or("?");
                let _ = writeln!(
                    s,
                    "  - shard {k}/{n}: {} jobs{}, {:.1} s wall, {} CPU, {} threads (host `{host}`)",
                    i.jobs_run,
                    if i.jobs_resumed > 0 {
                        format!(
                            " ({} of them by an earlier invocation; the times are the last one's)",
                            i.jobs_resumed
                        )
                    } else {
                        String::new()
                    },
                    i.elapsed_s,
                    i.cpu_s.map(|c| format!("{c:.1} s")).unwrap_or("? s".into()),
                    i.threads
                );
            }
        }
    }
    let cpu: f64 = records.iter().map(|r| r.wall_time_s).sum();
    let _ = writeln!(s, "- Sum of per-run filter times: {cpu:.1} s.\n");
    let _ = writeln!(
        s,
        "| Algorithm | Particles | Runs | Mean time per run [s] | Max [s] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    let mut by: BTreeMap<(usize, usize), Vec<f64>> = BTreeMap::new();
    for r in records {
        if let Some(a) = exp.algorithm_index(&r.algorithm) {
            by.entry((a, r.particles)).or_default().push(r.wall_time_s);
        }
    }
    for ((a, p), t) in by {
        let mean = t.iter().sum::<f64>() / t.len() as f64;
        let max = t.iter().copied().fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "| {} | {p} | {} | {mean:.3} | {max:.3} |",
            tables::md_cell(&exp.algorithms[a].name),
            t.len()
        );
    }
}
