//! The report sections of an experiment on recorded data (`[data]`): the
//! error against the reference after the rigid alignment per algorithm and
//! particle count, the paired difference to the first algorithm, the
//! comparison at equal CPU cost, and what the data association did.
//!
//! On recorded data every run filters the same log, and run `k` of two rows
//! with the same particle count share the filter's seed (common random
//! numbers, `crate::jobs`): their proposals and resampling draw from the
//! same streams until the optimiser first moves a particle.
//! Rows of different particle counts (the equal-CPU comparison) share only
//! the log.

use crate::config::Experiment;
use crate::record::RunRecord;
use crate::stats::{Summary, median};
use crate::tables::{self, Cells, Metric, md_cell};
use std::fmt::Write;

/// The mean of `f` over a cell's runs (`None` when a run lacks it).
fn mean_of(cell: &[&RunRecord], f: impl Fn(&RunRecord) -> Option<f64>) -> Option<f64> {
    let v: Option<Vec<f64>> = cell.iter().map(|r| f(r)).collect();
    crate::stats::mean(&v?)
}

fn fmt(x: Option<f64>, digits: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.digits$}"))
}

fn ci(s: &Summary) -> String {
    s.ci_bounds()
        .map_or("—".into(), |(l, h)| format!("[{l:.3}, {h:.3}]"))
}

/// The index of the comparison row: the first algorithm (FastSLAM 2.0 in the
/// built-in configs).
const BASE: usize = 0;

/// The sections, as Markdown.
pub fn sections(exp: &Experiment, cells: &Cells<'_>) -> String {
    let mut s = String::new();
    let base = &exp.algorithms[BASE].name;
    let _ = writeln!(s, "### Error against the reference (recorded data)\n");
    let _ = writeln!(
        s,
        "Robot RMSE = RMSE of the estimated path against the reference fixes (GPS) after the rigid 2-D \
         fit of the whole path; mean and median over the runs with the 95 % CI of the mean; max error = \
         the largest aligned error of a run (mean over runs); CPU = CPU seconds of a run on its own \
         thread (mean). The difference to {base} pairs run k of both rows (the same log and, at the same \
         particle count, the same proposal and resampling streams); “better” counts the runs with \
         the lower RMSE.\n"
    );
    let _ = writeln!(
        s,
        "| Algorithm | N | Runs | Mean [m] | 95 % CI [m] | Median [m] | Max error [m] | Map size | CPU [s] | − {} [m] | 95 % CI [m] | Better in |",
        md_cell(base)
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (&(a, p), cell) in cells {
        let Some(sm) = tables::summarize(cell, Metric::RobotRmse) else {
            continue;
        };
        let rmse: Vec<f64> = cell.iter().map(|r| r.robot_rmse).collect();
        let (diff, dci, better) = match cells.get(&(BASE, p)).filter(|_| a != BASE) {
            Some(b) => match tables::paired_difference(cell, b, Metric::RobotRmse) {
                Some(d) => (
                    format!("{:+.3}", d.mean),
                    ci(&d),
                    format!("{} of {}", better_count(cell, b), d.n),
                ),
                None => ("—".into(), "—".into(), "—".into()),
            },
            None => ("—".into(), "—".into(), "—".into()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.3} | {} | {} | {} | {} | {} | {diff} | {dci} | {better} |",
            md_cell(&exp.algorithms[a].name),
            exp.algorithms[a].particles_label(p),
            sm.n,
            sm.mean,
            ci(&sm),
            fmt(median(&rmse), 3),
            fmt(mean_of(cell, |r| r.max_error), 2),
            fmt(mean_of(cell, |r| Some(r.map_size as f64)), 1),
            fmt(mean_of(cell, |r| r.cpu_s), 2),
        );
    }
    let _ = writeln!(s);
    equal_cpu(&mut s, exp, cells);
    association(&mut s, exp, cells);
    s
}

/// Runs of `a` with a lower RMSE than run `k` of `b`.
fn better_count(a: &[&RunRecord], b: &[&RunRecord]) -> usize {
    a.iter()
        .filter(|r| {
            b.iter()
                .find(|q| q.run == r.run)
                .is_some_and(|q| r.robot_rmse < q.robot_rmse)
        })
        .count()
}

/// The particle count of the base row whose mean CPU per run is nearest to
/// `cpu` on a log scale, with that CPU.
pub fn equal_cpu_count(exp: &Experiment, cells: &Cells<'_>, cpu: f64) -> Option<(usize, f64)> {
    exp.algorithms[BASE]
        .particles
        .iter()
        .filter_map(|&p| Some((p, mean_of(cells.get(&(BASE, p))?, |r| r.cpu_s)?)))
        .filter(|&(_, c)| c > 0.0)
        .min_by(|x, y| {
            let d = |c: f64| (c / cpu).ln().abs();
            d(x.1).total_cmp(&d(y.1))
        })
}

fn equal_cpu(s: &mut String, exp: &Experiment, cells: &Cells<'_>) {
    let base = &exp.algorithms[BASE].name;
    let _ = writeln!(s, "### At equal CPU cost\n");
    let _ = writeln!(
        s,
        "Each row with an optimiser or a block move against {base} at the particle count whose mean CPU per run is \
         nearest (on a log scale) to the row's; the difference pairs run k of both (at another \
         particle count they share the log, not the filter's streams).\n"
    );
    let _ = writeln!(
        s,
        "| Algorithm | N | CPU [s] | Mean [m] | {} at N | its CPU [s] | its mean [m] | Difference [m] | 95 % CI [m] | Better in |",
        md_cell(base)
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for (&(a, p), cell) in cells {
        let staged =
            exp.algorithms[a].optimizer.is_some() || cell.iter().any(|r| r.block_move.is_some());
        if a == BASE || !staged {
            continue;
        }
        let (Some(sm), Some(cpu)) = (
            tables::summarize(cell, Metric::RobotRmse),
            mean_of(cell, |r| r.cpu_s),
        ) else {
            continue;
        };
        let Some((q, qcpu)) = equal_cpu_count(exp, cells, cpu) else {
            continue;
        };
        let b = &cells[&(BASE, q)];
        let (Some(bm), Some(d)) = (
            tables::summarize(b, Metric::RobotRmse),
            tables::paired_difference(cell, b, Metric::RobotRmse),
        ) else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {} | {p} | {cpu:.2} | {:.3} | {q} | {qcpu:.2} | {:.3} | {:+.3} | {} | {} of {} |",
            md_cell(&exp.algorithms[a].name),
            sm.mean,
            bm.mean,
            d.mean,
            ci(&d),
            better_count(cell, b),
            d.n
        );
    }
    let _ = writeln!(s);
}

fn association(s: &mut String, exp: &Experiment, cells: &Cells<'_>) {
    let _ = writeln!(s, "### Data association\n");
    let _ = writeln!(
        s,
        "Per run (mean over runs; a particle filter's counts are means over its particles): \
         measurements offered, matched to a landmark, turned into a new landmark, rejected (between \
         the gate and the new-landmark threshold), landmarks pruned again, and the final map size. \
         A filter whose poses are better placed matches more and creates fewer landmarks.\n"
    );
    let _ = writeln!(
        s,
        "| Algorithm | N | Measurements | Matched | New | Rejected | Pruned | Map size | Matched [%] |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (&(a, p), cell) in cells {
        let get = |f: fn(&metapf::slam::association::AssociationCounts) -> f64| {
            mean_of(cell, |r| r.association.as_ref().map(f))
        };
        let (m, matched) = (get(|c| c.measurements), get(|c| c.matched));
        if m.is_none() {
            continue;
        }
        let share = match (m, matched) {
            (Some(m), Some(x)) if m > 0.0 => Some(100.0 * x / m),
            _ => None,
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            md_cell(&exp.algorithms[a].name),
            exp.algorithms[a].particles_label(p),
            fmt(m, 0),
            fmt(matched, 1),
            fmt(get(|c| c.new), 1),
            fmt(get(|c| c.rejected), 1),
            fmt(get(|c| c.pruned), 1),
            fmt(mean_of(cell, |r| Some(r.map_size as f64)), 1),
            fmt(share, 2),
        );
    }
    let _ = writeln!(s);
}

/// The fixed text of a recorded-data report in place of the paper's known
/// differences.
pub fn notes(s: &mut String) {
    let _ = writeln!(s, "## About the data (fixed text)\n");
    let _ = writeln!(
        s,
        "- **Reference.** GPS is the only ground truth; the unit was failing (gaps, spikes, which the \
         reader drops), and the estimate tracks the laser, not the antenna. The rigid fit removes the \
         unknown frame; what remains mixes filter error with GPS error, so differences between rows \
         are more telling than absolute values.\n\
         - **Unknown association.** Every filter associates by nearest neighbour with the same gate; a \
         wrong association in one particle changes that particle's map for the rest of the run, so \
         the association table above is part of the explanation of every RMSE.\n\
         - **No simulation.** All runs filter the same log: the spread over runs is the filter's own \
         randomness, and the CIs say nothing about other data sets.\n"
    );
}
