//! Tables 2 and 3 (robot and landmark RMSE beside the paper's values) and
//! the all-metrics summary table (`metrics.*` / `ablation.*`), as CSV and
//! Markdown, computed from the run records.

use crate::config::Experiment;
use crate::record::{RunRecord, io_err};
use crate::stats::{Summary, mean};
use metapf::{Error, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// The table runs of each (algorithm index, particle count), sorted by run.
/// Sweep-only runs are not in it.
pub type Cells<'a> = BTreeMap<(usize, usize), Vec<&'a RunRecord>>;

/// Groups the records into table cells: for each algorithm, its particle
/// counts and runs `0..runs` (in config order).
pub fn cells<'a>(exp: &Experiment, records: &'a [RunRecord]) -> Cells<'a> {
    let mut out: Cells<'a> = BTreeMap::new();
    for (a, spec) in exp.algorithms.iter().enumerate() {
        for &p in &spec.particles {
            out.insert((a, p), Vec::new());
        }
    }
    for r in records {
        if let Some(a) = exp.algorithm_index(&r.algorithm)
            && r.run < exp.algorithms[a].runs
            && let Some(v) = out.get_mut(&(a, r.particles))
        {
            v.push(r);
        }
    }
    for v in out.values_mut() {
        v.sort_by_key(|r| r.run);
    }
    out
}

/// The RMSE reported in Table 2 (robot) or Table 3 (landmarks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Robot path RMSE (Table 2).
    RobotRmse,
    /// Landmark RMSE (Table 3).
    LandmarkRmse,
}

impl Metric {
    /// The value in a record.
    pub fn of(self, r: &RunRecord) -> f64 {
        match self {
            Metric::RobotRmse => r.robot_rmse,
            Metric::LandmarkRmse => r.landmark_rmse,
        }
    }

    /// The paper's value for algorithm `a` at `particles`, if published.
    pub fn paper(self, exp: &Experiment, a: usize, particles: usize) -> Option<f64> {
        let spec = &exp.algorithms[a];
        let vals = match self {
            Metric::RobotRmse => spec.paper_robot_rmse.as_ref(),
            Metric::LandmarkRmse => spec.paper_landmark_rmse.as_ref(),
        }?;
        spec.particles
            .iter()
            .position(|&p| p == particles)
            .map(|i| vals[i])
    }

    /// A label.
    pub fn label(self) -> &'static str {
        match self {
            Metric::RobotRmse => "robot RMSE",
            Metric::LandmarkRmse => "landmark RMSE",
        }
    }
}

/// Summary of `metric` over a cell's runs.
pub fn summarize(cell: &[&RunRecord], metric: Metric) -> Option<Summary> {
    Summary::of(&cell.iter().map(|r| metric.of(r)).collect::<Vec<_>>())
}

/// A rendered table: a header and rows of already formatted cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names (CSV header).
    pub header: Vec<String>,
    /// Markdown column titles (with units).
    pub titles: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Writes the CSV.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let csv_err = |e: csv::Error| Error::file(path.display().to_string(), e.to_string());
        let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
        w.write_record(&self.header).map_err(csv_err)?;
        for r in &self.rows {
            w.write_record(r).map_err(csv_err)?;
        }
        w.flush().map_err(|e| io_err(path, e))
    }

    /// The Markdown table (cells through [`md_cell`]).
    pub fn markdown(&self) -> String {
        let titles: Vec<String> = self.titles.iter().map(|t| md_cell(t)).collect();
        let mut s = format!("| {} |\n", titles.join(" | "));
        s += &format!(
            "|{}\n",
            self.titles.iter().map(|_| "---|").collect::<String>()
        );
        for r in &self.rows {
            let cells: Vec<String> = r
                .iter()
                .map(|c| {
                    if c.is_empty() {
                        "—".into()
                    } else {
                        md_cell(c)
                    }
                })
                .collect();
            s += &format!("| {} |\n", cells.join(" | "));
        }
        s
    }
}

/// `digits` decimals, or scientific notation for magnitudes of 10⁶ and more
/// (NEES of a collapsed particle set reaches 10¹⁷).
fn num(x: Option<f64>, digits: usize) -> String {
    match x {
        None => String::new(),
        Some(v) if v.abs() >= 1e6 && v.is_finite() => format!("{v:.3e}"),
        Some(v) => format!("{v:.digits$}"),
    }
}

fn f4(x: Option<f64>) -> String {
    num(x, 4)
}

fn f6(x: Option<f64>) -> String {
    num(x, 6)
}

/// Table 2 (`Metric::RobotRmse`) or Table 3 (`Metric::LandmarkRmse`): mean,
/// std and 95 % CI over the runs, the paper's value, the ratio ours/paper,
/// and `sqrt(mean MSE)` with its CI ([`root_mean_square`]).
/// Floors (EKF-SLAM, the smoother, FastSLAM 2.0 with ≥ 1000 particles) are
/// rows like the others; a filter without particles shows none.
/// `markdown` selects 4-decimal cells (else 6 for CSV).
pub fn rmse_table(exp: &Experiment, cells: &Cells<'_>, metric: Metric, markdown: bool) -> Table {
    let fmt = if markdown { f4 } else { f6 };
    let header = [
        "algorithm",
        "particles",
        "runs",
        "mean_m",
        "std_m",
        "ci95_low_m",
        "ci95_high_m",
        "paper_m",
        "ratio",
        "rms_m",
        "rms_ci95_low_m",
        "rms_ci95_high_m",
    ];
    let titles = [
        "Algorithm",
        "Particles",
        "Runs",
        "Mean [m]",
        "Std [m]",
        "95 % CI low [m]",
        "95 % CI high [m]",
        "Paper [m]",
        "Ratio ours/paper",
        "sqrt(mean MSE) [m]",
        "its 95 % CI low [m]",
        "its 95 % CI high [m]",
    ];
    let mut rows = Vec::new();
    for (&(a, p), cell) in cells {
        let s = summarize(cell, metric);
        let paper = metric.paper(exp, a, p);
        let ci = s.and_then(|s| s.ci_bounds());
        let rms = root_mean_square(cell, metric);
        let rci = rms.and_then(|r| r.1);
        rows.push(vec![
            exp.algorithms[a].name.clone(),
            exp.algorithms[a].particles_label(p),
            cell.len().to_string(),
            fmt(s.map(|s| s.mean)),
            fmt(s.and_then(|s| s.std)),
            fmt(ci.map(|c| c.0)),
            fmt(ci.map(|c| c.1)),
            fmt(paper),
            fmt(s.zip(paper).map(|(s, q)| s.mean / q)),
            fmt(rms.map(|r| r.0)),
            fmt(rci.map(|c| c.0)),
            fmt(rci.map(|c| c.1)),
        ]);
    }
    Table {
        header: to_strings(&header),
        titles: to_strings(&titles),
        rows,
    }
}

/// Diagnostics aggregated over a cell's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// Mean pose NEES (mean of the runs' means).
    pub nees: Option<f64>,
    /// Median pose NEES (median of the runs' medians).
    pub nees_median: Option<f64>,
    /// Share of fixes inside the per-fix 95 % band (mean over runs).
    pub nees_in_band: Option<f64>,
    /// Mean ESS before resampling.
    pub ess_mean: Option<f64>,
    /// Smallest ESS seen in any run.
    pub ess_min: Option<f64>,
    /// Mean distinct particles after resampling.
    pub unique_mean: Option<f64>,
    /// Fewest distinct particles after any resampling in any run.
    pub unique_min: Option<usize>,
    /// Mean pose spread (m).
    pub spread: Option<f64>,
    /// Mean distinct ancestors 10 and 50 scans back (path degeneracy).
    pub ancestors: [Option<f64>; 2],
    /// Mean share of epochs with a common ancestor within 50 scans.
    pub common_ancestor_share: Option<f64>,
    /// Mean generations per epoch.
    pub generations_mean: Option<f64>,
    /// Most generations in one epoch.
    pub generations_max: Option<usize>,
    /// Mean last improving generation of a search.
    pub last_improvement_mean: Option<f64>,
    /// Winning strategies with their counts, most frequent first.
    pub strategies: Vec<(String, usize)>,
    /// Mean block-move acceptance rate.
    pub move_acceptance: Option<f64>,
}

/// Aggregates the diagnostics of a cell.
pub fn diagnostics(cell: &[&RunRecord]) -> Diagnostics {
    let avg = |f: &dyn Fn(&RunRecord) -> Option<f64>| {
        mean(&cell.iter().filter_map(|r| f(r)).collect::<Vec<_>>())
    };
    let mut strat: BTreeMap<String, usize> = BTreeMap::new();
    for r in cell {
        if let Some(s) = &r.strategy {
            *strat.entry(s.clone()).or_default() += 1;
        }
    }
    let mut strategies: Vec<(String, usize)> = strat.into_iter().collect();
    strategies.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    Diagnostics {
        nees: avg(&|r| r.nees_mean),
        nees_median: crate::stats::median(
            &cell
                .iter()
                .filter_map(|r| r.nees_median)
                .collect::<Vec<_>>(),
        ),
        nees_in_band: avg(&|r| r.nees_in_band),
        ess_mean: avg(&|r| r.ess_mean),
        ess_min: cell.iter().filter_map(|r| r.ess_min).reduce(f64::min),
        unique_mean: avg(&|r| r.unique_mean),
        unique_min: cell.iter().filter_map(|r| r.unique_min).min(),
        spread: avg(&|r| r.pose_spread_mean),
        ancestors: [10, 50].map(|l| avg(&|r| r.distinct_ancestors.get(l - 1).copied())),
        common_ancestor_share: avg(&|r| r.common_ancestor_share),
        generations_mean: avg(&|r| r.generations_mean),
        generations_max: cell.iter().filter_map(|r| r.generations_max).max(),
        last_improvement_mean: avg(&|r| r.last_improvement_mean),
        strategies,
        move_acceptance: avg(&|r| r.block_move.map(|m| m.acceptance_rate())),
    }
}

/// The all-metrics table: RMSEs with CIs, NEES, ESS, diversity (distinct
/// particles after resampling, pose spread), generations and MDE's winners.
pub fn summary_table(exp: &Experiment, cells: &Cells<'_>, markdown: bool) -> Table {
    let fmt = if markdown { f4 } else { f6 };
    let header = [
        "algorithm",
        "particles",
        "runs",
        "robot_rmse_mean_m",
        "robot_rmse_ci95_m",
        "landmark_rmse_mean_m",
        "landmark_rmse_ci95_m",
        "nees_mean",
        "nees_median",
        "nees_in_band",
        "ess_mean",
        "ess_min",
        "distinct_after_resample_mean",
        "distinct_after_resample_min",
        "pose_spread_mean_m",
        "distinct_ancestors_lag10_mean",
        "distinct_ancestors_lag50_mean",
        "common_ancestor_within50_share",
        "generations_mean",
        "generations_max",
        "last_improvement_mean",
        "strategy_winners",
        "block_move_acceptance",
    ];
    let titles = [
        "Algorithm",
        "N",
        "Runs",
        "Robot RMSE [m]",
        "± 95 % CI",
        "Landmark RMSE [m]",
        "± 95 % CI",
        "NEES mean",
        "NEES median",
        "NEES in 95 % band",
        "ESS mean",
        "ESS min",
        "Distinct after resampling check (mean)",
        "Distinct (min)",
        "Pose spread [m]",
        "Distinct ancestors 10 scans back",
        "Distinct ancestors 50 scans back",
        "Common ancestor within 50 scans (share of epochs)",
        "Generations (mean)",
        "Generations (max)",
        "Last improving generation (mean)",
        "Strategy winners",
        "Block-move acceptance",
    ];
    let mut rows = Vec::new();
    for (&(a, p), cell) in cells {
        let r = summarize(cell, Metric::RobotRmse);
        let l = summarize(cell, Metric::LandmarkRmse);
        let mut d = diagnostics(cell);
        if exp.recorded.is_some() {
            // no NEES against a reference in another frame with noise of
            // its own (records written before this rule may hold one)
            (d.nees, d.nees_median, d.nees_in_band) = (None, None, None);
        }
        let winners: Vec<String> = d
            .strategies
            .iter()
            .map(|(s, c)| format!("{s}×{c}"))
            .collect();
        rows.push(vec![
            exp.algorithms[a].name.clone(),
            exp.algorithms[a].particles_label(p),
            cell.len().to_string(),
            fmt(r.map(|s| s.mean)),
            fmt(r.and_then(|s| s.ci95)),
            fmt(l.map(|s| s.mean)),
            fmt(l.and_then(|s| s.ci95)),
            fmt(d.nees),
            fmt(d.nees_median),
            fmt(d.nees_in_band),
            fmt(d.ess_mean),
            fmt(d.ess_min),
            fmt(d.unique_mean),
            d.unique_min.map(|v| v.to_string()).unwrap_or_default(),
            fmt(d.spread),
            fmt(d.ancestors[0]),
            fmt(d.ancestors[1]),
            fmt(d.common_ancestor_share),
            fmt(d.generations_mean),
            d.generations_max.map(|v| v.to_string()).unwrap_or_default(),
            fmt(d.last_improvement_mean),
            winners.join("; "),
            fmt(d.move_acceptance),
        ]);
    }
    Table {
        header: to_strings(&header),
        titles: to_strings(&titles),
        rows,
    }
}

/// Paired differences `metric(a) − metric(b)` over the runs both cells have
/// (same run index = same data), summarised.
pub fn paired_difference(
    cell_a: &[&RunRecord],
    cell_b: &[&RunRecord],
    metric: Metric,
) -> Option<Summary> {
    Summary::of(&paired_values(cell_a, cell_b, metric))
}

/// The per-run differences `a − b` of `metric` over the runs both cells
/// have, in run order.
pub fn paired_values(cell_a: &[&RunRecord], cell_b: &[&RunRecord], metric: Metric) -> Vec<f64> {
    let by_run: BTreeMap<usize, f64> = cell_b.iter().map(|r| (r.run, metric.of(r))).collect();
    cell_a
        .iter()
        .filter_map(|r| by_run.get(&r.run).map(|b| metric.of(r) - b))
        .collect()
}

fn to_strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Writes `table2.*`, `table3.*` (if enabled) and `<summary>.*` into `dir`.
pub fn write_all(dir: &Path, exp: &Experiment, records: &[RunRecord]) -> Result<()> {
    let c = cells(exp, records);
    if exp.paper_tables {
        for (stem, m) in [
            ("table2", Metric::RobotRmse),
            ("table3", Metric::LandmarkRmse),
        ] {
            rmse_table(exp, &c, m, false).write_csv(&dir.join(format!("{stem}.csv")))?;
            crate::record::write_text(
                &dir.join(format!("{stem}.md")),
                &rmse_table(exp, &c, m, true).markdown(),
            )?;
        }
    }
    let stem = &exp.summary_name;
    summary_table(exp, &c, false).write_csv(&dir.join(format!("{stem}.csv")))?;
    crate::record::write_text(
        &dir.join(format!("{stem}.md")),
        &summary_table(exp, &c, true).markdown(),
    )
}

/// `sqrt(mean MSE)` of a cell (MSE = RMSE² of a run) with its 95 % CI: the
/// Student-t CI of the mean of the squares, mapped through the (monotone)
/// square root, the lower end clamped at 0.
pub fn root_mean_square(cell: &[&RunRecord], metric: Metric) -> Option<(f64, Option<(f64, f64)>)> {
    let sq: Vec<f64> = cell.iter().map(|r| metric.of(r).powi(2)).collect();
    let s = Summary::of(&sq)?;
    Some((
        s.mean.sqrt(),
        s.ci_bounds().map(|(l, h)| (l.max(0.0).sqrt(), h.sqrt())),
    ))
}

/// `s` as the text of a Markdown table cell: a `|` (which would end the
/// cell) escaped as `\|`. Algorithm names may hold one (the readings'
/// "DE-FastSLAM | weight kept").
pub fn md_cell(s: &str) -> String {
    s.replace('|', "\\|")
}
