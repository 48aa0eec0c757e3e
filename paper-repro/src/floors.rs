//! The floors (`docs/design.md`, "Floors") in the report: which table cells are a
//! floor, the RMSE as `sqrt(mean MSE)`, and the verdict — which algorithm
//! wins (paired CI) and where the paper's numbers lie against each floor, in
//! standard errors of the floor's mean.
//!
//! A cell is a floor when its filter has no particles (`causal-smoother`,
//! `smoother`, `ekf-slam`) or is plain FastSLAM 2.0 (no optimiser) with at
//! least [`FLOOR_PARTICLES`] particles; [`floor_kind`] names what each one
//! is.

use crate::config::{AlgorithmSpec, Experiment};
use crate::record::RunRecord;
use crate::stats::Summary;
use crate::tables::{self, Cells, Metric, root_mean_square};
use std::fmt::Write;

/// Plain FastSLAM 2.0 with at least this many particles is a floor.
pub const FLOOR_PARTICLES: usize = 1000;

/// Whether cell `(spec, particles)` is a floor.
pub fn is_floor(spec: &AlgorithmSpec, particles: usize) -> bool {
    spec.particle_free()
        || (spec.filter == "fastslam2" && spec.optimizer.is_none() && particles >= FLOOR_PARTICLES)
}

/// A floor counts as a converged filter when at least this share of its
/// fixes has its pose NEES inside [`nees_fix_band`] (95 % for a consistent
/// filter).
pub const CONVERGED_IN_BAND: f64 = 0.90;

/// What floor cell `spec` is: the causal smoother is the filtering floor
/// (at every time the best estimate from the data so far); the smoother
/// the hindsight floor (it also uses the future: a bound for offline
/// estimates and for the final map); EKF-SLAM a consistent reference
/// filter (not the optimal one); FastSLAM 2.0 with many particles a
/// converged filter only where `in_band` (its share of fixes in the NEES
/// band) reaches [`CONVERGED_IN_BAND`].
pub fn floor_kind(spec: &AlgorithmSpec, in_band: Option<f64>) -> &'static str {
    match spec.filter.as_str() {
        "causal-smoother" => "filtering floor",
        "smoother" => "hindsight floor",
        "ekf-slam" => "reference filter",
        _ if in_band.is_some_and(|v| v >= CONVERGED_IN_BAND) => "converged filter",
        _ => "not converged (NEES)",
    }
}

/// The two-sided 95 % band of the mean of `runs` independent χ²(3) values
/// (the pose NEES of a consistent filter at one time, averaged over runs):
/// `[χ²₀.₀₂₅(3R), χ²₀.₉₇₅(3R)] / R` by the Wilson–Hilferty approximation
/// (error below 1 % of the band for `3R ≥ 15`). The NEES reported is also
/// averaged over time; time-correlated errors make that average vary
/// nearly as much as one time's, so this band is the (conservative) one
/// used.
pub fn nees_band(runs: usize) -> (f64, f64) {
    let k = 3.0 * runs as f64;
    let z = 1.959_964;
    let wh = |z: f64| k * (1.0 - 2.0 / (9.0 * k) + z * (2.0 / (9.0 * k)).sqrt()).powi(3);
    (wh(-z) / runs as f64, wh(z) / runs as f64)
}

/// The two-sided 95 % band of one fix's pose NEES for a consistent filter:
/// the 2.5 % and 97.5 % quantiles of χ²(3) (0.2158 and 9.3484).
pub fn nees_fix_band() -> (f64, f64) {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let chi = ChiSquared::new(3.0).expect("3 degrees of freedom");
    (chi.inverse_cdf(0.025), chi.inverse_cdf(0.975))
}

/// The share of `nees` (one value per fix) inside [`nees_fix_band`];
/// `None` for no values.
pub fn share_in_band(nees: &[f64]) -> Option<f64> {
    let (lo, hi) = nees_fix_band();
    let inside = nees.iter().filter(|v| (lo..=hi).contains(*v)).count();
    (!nees.is_empty()).then(|| inside as f64 / nees.len() as f64)
}

/// Standard error of a summary's mean.
fn se(s: &Summary) -> Option<f64> {
    s.std.map(|sd| sd / (s.n as f64).sqrt())
}

/// The verdict section of the report (Markdown).
pub fn verdict(exp: &Experiment, cells: &Cells<'_>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Verdict (generated from the measured numbers)\n");
    let name = |a: usize| exp.algorithms[a].name.as_str();
    let label = |a: usize, p: usize| match exp.algorithms[a].particles_label(p) {
        l if l.is_empty() || name(a).contains(&l) => name(a).to_string(),
        l => format!("{} ({l})", name(a)),
    };
    // 1. the winner at each particle count, among the algorithms compared
    let mut by_p: std::collections::BTreeMap<usize, Vec<(usize, Summary)>> = Default::default();
    for (&(a, p), cell) in cells {
        if !is_floor(&exp.algorithms[a], p)
            && let Some(sm) = tables::summarize(cell, Metric::RobotRmse)
        {
            by_p.entry(p).or_default().push((a, sm));
        }
    }
    for (p, mut v) in by_p {
        if v.len() < 2 {
            continue;
        }
        v.sort_by(|x, y| x.1.mean.total_cmp(&y.1.mean));
        let best = v[0].0;
        let _ = write!(
            s,
            "- {p} particles: lowest mean robot RMSE {} ({:.4} m).",
            name(best),
            v[0].1.mean
        );
        for (a, _) in &v[1..] {
            if let Some(d) =
                tables::paired_difference(&cells[&(*a, p)], &cells[&(best, p)], Metric::RobotRmse)
                && let Some((lo, hi)) = d.ci_bounds()
            {
                let beyond = if lo > 0.0 {
                    format!("{} better beyond noise", name(best))
                } else {
                    "within noise".to_string()
                };
                let _ = write!(
                    s,
                    " {} − {} = {:+.4} m, paired 95 % CI [{lo:+.4}, {hi:+.4}] ({beyond}).",
                    name(*a),
                    name(best),
                    d.mean
                );
            }
        }
        let _ = writeln!(s);
    }
    s.push_str(&claims(exp, cells));
    // 2. the floors
    let floors: Vec<((usize, usize), Summary)> = cells
        .iter()
        .filter(|((a, p), _)| is_floor(&exp.algorithms[*a], *p))
        .filter_map(|(&k, c)| tables::summarize(c, Metric::RobotRmse).map(|sm| (k, sm)))
        .collect();
    if exp.recorded.is_some() {
        let _ = writeln!(
            s,
            "\nNo floor on recorded data: there is no true path to compute one from (EKF-SLAM is a \
             reference filter here).\n"
        );
        return s;
    }
    if floors.is_empty() {
        let _ = writeln!(s, "\nNo floor in this experiment.\n");
        return s;
    }
    let _ = writeln!(
        s,
        "\n### Floors (robot RMSE)\n\nMean over runs with its standard error (SE) and 95 % CI, \
         sqrt(mean MSE) with its 95 % CI, and the mean pose NEES (over time and runs) beside the \
         95 % band of a consistent filter's run-averaged NEES (χ² with 3 dof; see `floors::nees_band`), \
         the median NEES, and the share of fixes whose NEES lies in the per-fix 95 % band of χ²(3) \
         (95 % for a consistent filter; `floors::nees_fix_band`). A particle filter with many \
         particles counts as converged only where that share reaches {:.0} % (`floors::floor_kind`). \
         The filtering floor is the causal smoother: the batch smoother re-solved on each prefix of \
         the data (every `causal_every` scans), so at every time it is the best estimate from the \
         data so far; the hindsight smoother also uses the future. Neither has a pose covariance: no \
         NEES.\n",
        100.0 * CONVERGED_IN_BAND
    );
    let _ = writeln!(
        s,
        "| Floor | Kind | Runs | Mean [m] | SE [m] | 95 % CI [m] | sqrt(mean MSE) [m] | its 95 % CI [m] | NEES mean | NEES 95 % band | NEES median | Fixes in 95 % band |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for ((a, p), sm) in &floors {
        let cell = &cells[&(*a, *p)];
        let ci = sm
            .ci_bounds()
            .map_or("—".into(), |(l, h)| format!("[{l:.4}, {h:.4}]"));
        let (rms, rci) = root_mean_square(cell, Metric::RobotRmse).unwrap_or((f64::NAN, None));
        let rci = rci.map_or("—".into(), |(l, h)| format!("[{l:.4}, {h:.4}]"));
        let d = tables::diagnostics(cell);
        let median = d.nees_median.map_or("—".into(), |v| format!("{v:.3}"));
        let in_band = d
            .nees_in_band
            .map_or("—".into(), |v| format!("{:.1} %", 100.0 * v));
        let (nees, band) = match d.nees {
            Some(n) => {
                let (l, h) = nees_band(cell.len());
                (format!("{n:.3}"), format!("[{l:.3}, {h:.3}]"))
            }
            None => ("—".into(), "—".into()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.4} | {} | {ci} | {rms:.4} | {rci} | {nees} | {band} | {median} | {in_band} |",
            tables::md_cell(&label(*a, *p)),
            floor_kind(&exp.algorithms[*a], d.nees_in_band),
            sm.n,
            sm.mean,
            se(sm).map_or("—".into(), |v| format!("{v:.4}")),
        );
    }
    // 3. the paper's rows against each floor: this config's paper values,
    // or (a floors-only config) those of the built-in paper.toml
    let mut source = "this config";
    let mut rows = paper_rows(exp);
    // (only for the paper's scenario: preset `paper`, at most the loops changed)
    let papers_scenario =
        exp.sim_preset == "paper" && exp.sim_overrides.keys().all(|k| k == "loops");
    if rows.is_empty()
        && papers_scenario
        && let Some(paper) = builtin_paper()
    {
        rows = paper_rows(&paper);
        source = "the built-in paper.toml";
    }
    if rows.is_empty() {
        let _ = writeln!(s, "\nNo paper values to compare with.\n");
        return s;
    }
    let _ = writeln!(
        s,
        "\n### The paper's robot RMSE against the floors\n\n{}Paper values from {source}; Table 1 \
         of the paper gives 30 independent runs, so each value is read as a 30-run mean. z = (paper \
         − floor mean) / SE: first with the floor's SE only (as if the paper's value were exact), \
         then with both, sqrt(SE(floor)² + s²/30), s being this experiment's run-to-run spread of \
         the same row (— where it has no such row). \"Runs below\" is the share of the floor's runs \
         whose RMSE is below the paper's value: where the paper's value is a single run, that is how \
         rare it would be for the floor. No estimator can beat the filtering floor's expected error \
         under the same model (the smoother, which also uses the future, only bounds offline \
         methods).\n",
        comparability(exp)
    );
    let _ = writeln!(
        s,
        "| Paper row | Paper [m] | Floor | Floor mean [m] | z, floor SE | z, both SEs | Floor runs below |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (name, p, q) in rows {
        // this experiment's spread of the same row, if it has the row
        let own_sd = exp
            .algorithm_index(&name)
            .and_then(|a| cells.get(&(a, p)))
            .and_then(|c| tables::summarize(c, Metric::RobotRmse))
            .and_then(|sm| sm.std);
        let row = tables::md_cell(&format!("{name} ({p})"));
        for ((a, fp), sm) in &floors {
            let z = |e: f64| {
                if e > 0.0 {
                    let z = (q - sm.mean) / e;
                    let side = if z < 0.0 { "below" } else { "above" };
                    format!("{side} by {:.1}", z.abs())
                } else {
                    "—".into()
                }
            };
            let floor_se = se(sm);
            let only = floor_se.map_or("—".into(), z);
            let both = match (floor_se, own_sd) {
                (Some(e), Some(sd)) => z((e * e + sd * sd / PAPER_RUNS).sqrt()),
                _ => "—".into(),
            };
            let runs = &cells[&(*a, *fp)];
            let below = runs.iter().filter(|r| Metric::RobotRmse.of(r) < q).count();
            let _ = writeln!(
                s,
                "| {row} | {q:.4} | {} | {:.4} | {only} | {both} | {below} of {} |",
                tables::md_cell(&label(*a, *fp)),
                sm.mean,
                runs.len()
            );
        }
    }
    let _ = writeln!(s);
    s.push_str(&per_axis(exp, cells, &floors, papers_scenario));
    s
}

/// The paper's per-axis bounds (the text beside its Figs. 3–4: one run's
/// largest positioning error in X and in Y) against the floors' runs and
/// this experiment's run of the same row: how many runs stay within both
/// bounds, and the median of their per-axis maxima.
fn per_axis(
    exp: &Experiment,
    cells: &Cells<'_>,
    floors: &[((usize, usize), Summary)],
    papers_scenario: bool,
) -> String {
    let mut s = String::new();
    let own = |e: &Experiment| -> Vec<(String, crate::config::PaperMaxPe)> {
        e.algorithms
            .iter()
            .filter_map(|a| a.paper_max_pe.clone().map(|m| (a.name.clone(), m)))
            .collect()
    };
    let mut rows = own(exp);
    if rows.is_empty()
        && papers_scenario
        && let Some(paper) = builtin_paper()
    {
        rows = own(&paper);
    }
    if rows.is_empty() {
        return s;
    }
    let _ = writeln!(
        s,
        "### The paper's per-axis bounds (Figs. 3–4) against the floors\n\n{}The paper states, for \
         the run its Figs. 3–4 plot, the largest robot and landmark positioning error in X and in Y \
         (eq. 22's per-axis terms). For each estimator: the share of its runs whose largest error over \
         the run stays below the paper's bound on both axes, and the median over runs of those \
         largest errors (X / Y). An estimator that cannot beat the filtering floor's expected error \
         can still have one lucky run: where the floors rarely stay within a bound, one run that did \
         is rare for any filter.\n",
        comparability(exp)
    );
    let _ = writeln!(
        s,
        "| Paper row | Robot bound X / Y [m] | Estimator | Runs within | Median max X / Y [m] | Landmark bound X / Y [m] | Runs within | Median max X / Y [m] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    let median = |v: Vec<f64>| crate::stats::median(&v).map_or("—".into(), |m| format!("{m:.2}"));
    let within = |cell: &[&RunRecord], b: [f64; 2], get: fn(&RunRecord) -> Option<[f64; 2]>| {
        let maxima: Vec<[f64; 2]> = cell.iter().filter_map(|r| get(r)).collect();
        let n = maxima.iter().filter(|m| m[0] < b[0] && m[1] < b[1]).count();
        (
            format!("{n} of {}", maxima.len()),
            format!(
                "{} / {}",
                median(maxima.iter().map(|m| m[0]).collect()),
                median(maxima.iter().map(|m| m[1]).collect())
            ),
        )
    };
    for (name, m) in rows {
        let mut estimators: Vec<(String, &[&RunRecord])> = Vec::new();
        if let Some(c) = exp
            .algorithm_index(&name)
            .and_then(|a| cells.get(&(a, m.particles)))
        {
            estimators.push((format!("{name} ({}), this experiment", m.particles), c));
        }
        for ((a, p), _) in floors {
            let spec = &exp.algorithms[*a];
            let label = match spec.particles_label(*p) {
                l if l.is_empty() || spec.name.contains(&l) => spec.name.clone(),
                l => format!("{} ({l})", spec.name),
            };
            estimators.push((label, &cells[&(*a, *p)]));
        }
        for (label, cell) in estimators {
            let (rn, rm) = within(cell, m.robot, |r| r.robot_max_pe);
            let (ln, lm) = within(cell, m.landmark, |r| r.landmark_max_pe);
            let _ = writeln!(
                s,
                "| {} | {} / {} | {} | {rn} | {rm} | {} / {} | {ln} | {lm} |",
                tables::md_cell(&format!("{name} ({})", m.particles)),
                m.robot[0],
                m.robot[1],
                tables::md_cell(&label),
                m.landmark[0],
                m.landmark[1],
            );
        }
    }
    let _ = writeln!(s);
    s
}

/// The reading a row name carries: `"DE-FastSLAM | box 1 sigma"` is
/// `("DE-FastSLAM", Some("box 1 sigma"))`.
fn reading_of(name: &str) -> (&str, Option<&str>) {
    match name.split_once(" | ") {
        Some((base, reading)) => (base, Some(reading)),
        None => (name, None),
    }
}

/// The paper's claimed effects tested: for every row with an optimiser and
/// a published robot RMSE, the paper's ratio to its FastSLAM 2.0 row applied
/// to this experiment's FastSLAM 2.0 mean is the claimed difference; it is
/// excluded where it lies outside the paired t-CI at the Bonferroni level
/// for all the rows, and the Wilcoxon signed-rank tests (against no
/// difference, and against the claimed one, Holm-adjusted) stand beside it
/// for the long right tail of per-run RMSE. A row of a readings config
/// (`DE-FastSLAM | …`, no paper values of its own) takes the paper's value
/// of its algorithm from the built-in paper.toml and is paired with the
/// FastSLAM 2.0 row of its own reading where there is one.
fn claims(exp: &Experiment, cells: &Cells<'_>) -> String {
    let mut s = String::new();
    // The paper's values: this config's, or (a readings config on the
    // paper's scenario) those of the built-in paper.toml, by the row's
    // algorithm without its reading.
    let paper = builtin_paper().filter(|_| exp.sim_preset == "paper" && exp.recorded.is_none());
    let paper_value = |a: usize, p: usize| {
        Metric::RobotRmse.paper(exp, a, p).or_else(|| {
            let paper = paper.as_ref()?;
            let (base, _) = reading_of(&exp.algorithms[a].name);
            Metric::RobotRmse.paper(paper, paper.algorithm_index(base)?, p)
        })
    };
    let plain = |a: &AlgorithmSpec| a.optimizer.is_none() && !a.particle_free();
    let Some(base) = exp
        .algorithms
        .iter()
        .position(|a| plain(a) && reading_of(&a.name).1.is_none())
    else {
        return s;
    };
    let base_name = exp.algorithms[base].name.clone();
    // a row's own FastSLAM 2.0: the plain row of the same reading, if any
    let base_of = |a: usize| {
        let reading = reading_of(&exp.algorithms[a].name).1;
        exp.algorithms
            .iter()
            .position(|b| plain(b) && reading.is_some() && reading_of(&b.name).1 == reading)
            .unwrap_or(base)
    };
    struct Claim {
        a: usize,
        p: usize,
        ratio: f64,
        claimed: f64,
        d: Vec<f64>,
    }
    let mut rows = Vec::new();
    for (a, spec) in exp.algorithms.iter().enumerate() {
        if spec.optimizer.is_none() {
            continue;
        }
        let b = base_of(a);
        for &p in &spec.particles {
            let (Some(q), Some(q0), Some(cell), Some(cell0)) = (
                paper_value(a, p),
                paper_value(base, p),
                cells.get(&(a, p)),
                cells.get(&(b, p)),
            ) else {
                continue;
            };
            let Some(ours0) = tables::summarize(cell0, Metric::RobotRmse) else {
                continue;
            };
            let d = tables::paired_values(cell, cell0, Metric::RobotRmse);
            if d.len() < 2 {
                continue;
            }
            let ratio = q / q0;
            rows.push(Claim {
                a,
                p,
                ratio,
                claimed: ours0.mean * (ratio - 1.0),
                d,
            });
        }
    }
    if rows.is_empty() {
        return s;
    }
    let m = rows.len();
    let vs_claim: Vec<f64> = rows
        .iter()
        .map(|c| {
            let shifted: Vec<f64> = c.d.iter().map(|v| v - c.claimed).collect();
            crate::stats::signed_rank_p(&shifted).unwrap_or(f64::NAN)
        })
        .collect();
    let vs_claim = crate::stats::holm(&vs_claim);
    let _ = writeln!(
        s,
        "\n### The paper's claimed effects, tested\n\nClaimed difference = this experiment's {base_name} \
         mean × (the paper's ratio of the row to its {base_name} row − 1): the paper's relative \
         effect carried over to these data. Measured = mean paired difference (row − {base_name}) with \
         its 95 % t-CI and its t-CI at the Bonferroni level 1 − 0.05/{m} for the {m} rows; the claim \
         is excluded where it lies outside the Bonferroni CI. Beside it the two-sided Wilcoxon \
         signed-rank p-values of the paired differences against 0 and against the claimed \
         difference (Holm-adjusted over the {m} rows; exact where no |difference| ties).\n"
    );
    let _ = writeln!(
        s,
        "| Row | Paper ratio | Claimed [m] | Measured [m] | 95 % CI [m] | Bonferroni CI [m] | Claim excluded | Signed-rank p vs 0 | vs claim (Holm) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (c, p_claim) in rows.iter().zip(vs_claim) {
        let n = c.d.len() as f64;
        let sm = Summary::of(&c.d).expect("at least two runs");
        let (h95, sd) = (sm.ci95.unwrap_or(f64::NAN), sm.std.unwrap_or(f64::NAN));
        // the Bonferroni half-width: t(1 − 0.025/m, n − 1) · s / √n
        let hb = crate::stats::t_quantile(1.0 - 0.025 / m as f64, n - 1.0) * sd / n.sqrt();
        let excluded = !(sm.mean - hb..=sm.mean + hb).contains(&c.claimed);
        let p0 = crate::stats::signed_rank_p(&c.d);
        let fmt_p = |p: Option<f64>| {
            p.filter(|v| v.is_finite())
                .map_or("—".into(), |v| format!("{v:.3}"))
        };
        let _ = writeln!(
            s,
            "| {} ({}) | {:.3} | {:+.4} | {:+.4} | [{:+.4}, {:+.4}] | [{:+.4}, {:+.4}] | {} | {} | {} |",
            tables::md_cell(&exp.algorithms[c.a].name),
            c.p,
            c.ratio,
            c.claimed,
            sm.mean,
            sm.mean - h95,
            sm.mean + h95,
            sm.mean - hb,
            sm.mean + hb,
            if excluded { "yes" } else { "no" },
            fmt_p(p0),
            fmt_p(Some(p_claim)),
        );
    }
    s
}

/// The paper's runs per value (its Table 1: 30 independent runs).
const PAPER_RUNS: f64 = 30.0;

/// Whether the paper's numbers can be set against this experiment's floors:
/// only on the paper's map (a sentence to open the section with, or none).
fn comparability(exp: &Experiment) -> String {
    match &exp.map {
        crate::config::MapSource::Builtin => "**Not comparable:** this experiment runs on the \
             built-in map, not the paper's, so its floors belong to another map; the rows below \
             only show the layout. Run with `--map ../shared/data/example_webmap.mat` for the \
             comparison. "
            .into(),
        crate::config::MapSource::File(f) => format!(
            "Map: `{}` (the comparison holds where this is the paper's map, \
             `example_webmap.mat`). ",
            f.display()
        ),
    }
}

/// `(name, particles, paper robot RMSE)` for every published value.
fn paper_rows(exp: &Experiment) -> Vec<(String, usize, f64)> {
    let mut out = Vec::new();
    for (a, spec) in exp.algorithms.iter().enumerate() {
        for &p in &spec.particles {
            if let Some(q) = Metric::RobotRmse.paper(exp, a, p) {
                out.push((spec.name.clone(), p, q));
            }
        }
    }
    out
}

/// The built-in `paper` config (it holds the paper's Tables 2–3).
fn builtin_paper() -> Option<Experiment> {
    let (_, text) = crate::config::BUILTIN.iter().find(|(n, _)| *n == "paper")?;
    Experiment::from_toml(
        crate::config::ConfigSource::Builtin("paper".into()),
        text,
        &Default::default(),
    )
    .ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_floor_is_named_for_what_it_is() {
        let floors = builtin_floors();
        let kind = |name: &str, in_band| {
            let a = floors.algorithm_index(name).expect(name);
            floor_kind(&floors.algorithms[a], in_band)
        };
        assert_eq!(kind("Causal smoother", None), "filtering floor");
        assert_eq!(kind("Smoother", None), "hindsight floor");
        assert_eq!(kind("EKF-SLAM", Some(0.94)), "reference filter");
        // FastSLAM 2.0 with many particles: converged only with its NEES in band
        assert_eq!(kind("FastSLAM 2.0", Some(0.95)), "converged filter");
        assert_eq!(
            kind("FastSLAM 2.0", Some(CONVERGED_IN_BAND)),
            "converged filter"
        );
        assert_eq!(kind("FastSLAM 2.0", Some(0.89)), "not converged (NEES)");
        assert_eq!(kind("FastSLAM 2.0", None), "not converged (NEES)");
    }

    fn builtin_floors() -> Experiment {
        use crate::{config::ConfigSource, record::Overrides};
        Experiment::load(&ConfigSource::parse("floors"), &Overrides::default()).unwrap()
    }

    #[test]
    fn the_builtin_paper_config_supplies_the_paper_rows() {
        let rows = paper_rows(&builtin_paper().unwrap());
        assert_eq!(rows.len(), 9, "{rows:?}");
        assert!(
            rows.iter()
                .any(|(n, p, _)| n == "MDE-FastSLAM 2.0" && *p == 50)
        );
    }

    #[test]
    fn the_per_fix_band_is_that_of_chi_square_with_3_dof() {
        // χ²(3): 2.5 % = 0.2158, 97.5 % = 9.3484 (tables); and the CDF of
        // χ²(3), 1 − Γ(3/2, x/2)/Γ(3/2) = erf(√(x/2)) − √(2x/π) e^(−x/2),
        // computed here independently of statrs, is 0.025 and 0.975 there
        let (l, h) = nees_fix_band();
        assert!((l - 0.2158).abs() < 1e-4, "{l}");
        assert!((h - 9.3484).abs() < 1e-4, "{h}");
        let cdf = |x: f64| {
            statrs::function::erf::erf((x / 2.0).sqrt())
                - (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0).exp()
        };
        assert!((cdf(l) - 0.025).abs() < 1e-9, "{}", cdf(l));
        assert!((cdf(h) - 0.975).abs() < 1e-9, "{}", cdf(h));
    }

    #[test]
    fn the_share_in_band_counts_the_fixes_between_the_quantiles() {
        assert_eq!(share_in_band(&[]), None);
        // below, inside, inside, above, inside (the band is [0.2158, 9.3484])
        assert_eq!(share_in_band(&[0.2, 0.22, 3.0, 9.35, 9.34]), Some(0.6));
        assert_eq!(share_in_band(&[1e15]), Some(0.0));
    }

    #[test]
    fn nees_band_matches_chi_square_quantiles() {
        // χ²(90): 2.5 % = 65.647, 97.5 % = 118.136 (tables), / 30 runs
        let (l, h) = nees_band(30);
        assert!((l - 65.647 / 30.0).abs() < 0.01, "{l}");
        assert!((h - 118.136 / 30.0).abs() < 0.01, "{h}");
    }
}
