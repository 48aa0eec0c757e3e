//! `paper-repro compare A B`: two outputs of the same experiment (two
//! builds, or a change that alters results) cell by cell, paired by run.
//!
//! Each record of `A/runs.jsonl` is paired with the record of
//! `B/runs.jsonl` that has the same algorithm, particle count and run, and
//! must have the same data seed (the same simulated or recorded data): a
//! pair on different data is refused, naming the cell. For every cell and
//! metric the report gives the mean of each side and the paired difference
//! `A − B` with its 95 % Student-t CI, and says whether the cell is the same
//! to the bit, within noise (the CI holds 0) or different beyond noise.

use crate::record::{RunRecord, read_jsonl};
use crate::stats::Summary;
use metapf::{Error, Result};
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// A metric's value in a record, if it has one.
type MetricOf = fn(&RunRecord) -> Option<f64>;

/// The metrics compared, with their labels.
const METRICS: [(&str, MetricOf); 4] = [
    ("robot RMSE", |r| Some(r.robot_rmse)),
    ("landmark RMSE", |r| Some(r.landmark_rmse)),
    ("NEES in band", |r| r.nees_in_band),
    ("NEES median", |r| r.nees_median),
];

/// How one cell's metric compares.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Every run's value is the same to the bit.
    Identical,
    /// The paired difference's CI holds 0.
    WithinNoise,
    /// The paired difference's CI excludes 0.
    Different,
    /// Fewer than two pairs with a value: no CI.
    Undecided,
}

/// One cell's metric: the two means and the paired difference.
#[derive(Debug, Clone)]
pub struct CellComparison {
    /// Algorithm name.
    pub algorithm: String,
    /// Particle count.
    pub particles: usize,
    /// Metric label.
    pub metric: &'static str,
    /// Pairs with a value on both sides.
    pub pairs: usize,
    /// Mean of `A`, mean of `B` over those pairs.
    pub means: (f64, f64),
    /// The paired difference `A − B`.
    pub difference: Option<Summary>,
    /// The verdict.
    pub verdict: Verdict,
}

type Key = (String, usize, usize);

fn load(dir: &Path) -> Result<BTreeMap<Key, RunRecord>> {
    let path = dir.join("runs.jsonl");
    let mut out = BTreeMap::new();
    for r in read_jsonl::<RunRecord>(&path)? {
        let key = (r.algorithm.clone(), r.particles, r.run);
        if out.insert(key.clone(), r).is_some() {
            return Err(Error::file(
                path.display().to_string(),
                format!(
                    "holds run {} of {} at {} particles twice",
                    key.2, key.0, key.1
                ),
            ));
        }
    }
    Ok(out)
}

/// Compares the outputs in `a` and `b`, cell by cell (ordered by
/// algorithm name, then particle count); runs only one side has are left
/// out.
pub fn compare(a: &Path, b: &Path) -> Result<Vec<CellComparison>> {
    let (ra, rb) = (load(a)?, load(b)?);
    let mut cells: BTreeMap<(String, usize), Vec<(&RunRecord, &RunRecord)>> = BTreeMap::new();
    for (key, x) in &ra {
        let Some(y) = rb.get(key) else { continue };
        if x.data_seed != y.data_seed {
            return Err(Error::input(
                "compare",
                format!(
                    "run {} of {} at {} particles has data seed {} in {} but {} in {}: not the same data",
                    key.2,
                    key.0,
                    key.1,
                    x.data_seed,
                    a.display(),
                    y.data_seed,
                    b.display()
                ),
            ));
        }
        cells
            .entry((key.0.clone(), key.1))
            .or_default()
            .push((x, y));
    }
    let mut out = Vec::new();
    for ((algorithm, particles), pairs) in cells {
        for (metric, of) in METRICS {
            let values: Vec<(f64, f64)> = pairs
                .iter()
                .filter_map(|(x, y)| Some((of(x)?, of(y)?)))
                .collect();
            if values.is_empty() {
                continue;
            }
            let n = values.len() as f64;
            let means = (
                values.iter().map(|v| v.0).sum::<f64>() / n,
                values.iter().map(|v| v.1).sum::<f64>() / n,
            );
            let diffs: Vec<f64> = values.iter().map(|(x, y)| x - y).collect();
            let difference = Summary::of(&diffs);
            let verdict = if values.iter().all(|(x, y)| x.to_bits() == y.to_bits()) {
                Verdict::Identical
            } else {
                match difference
                    .as_ref()
                    .and_then(|d| d.ci95.map(|h| (d.mean, h)))
                {
                    Some((m, h)) if m.abs() <= h => Verdict::WithinNoise,
                    Some(_) => Verdict::Different,
                    None => Verdict::Undecided,
                }
            };
            out.push(CellComparison {
                algorithm: algorithm.clone(),
                particles,
                metric,
                pairs: values.len(),
                means,
                difference,
                verdict,
            });
        }
    }
    Ok(out)
}

/// The comparison as a Markdown table, with a count of the verdicts first.
pub fn markdown(a: &Path, b: &Path, cells: &[CellComparison]) -> String {
    let count = |v: Verdict| cells.iter().filter(|c| c.verdict == v).count();
    let mut s = format!(
        "A = {}, B = {}: {} cells × metrics; identical {}, within noise {}, different beyond noise {}, undecided {}.\n\n",
        a.display(),
        b.display(),
        cells.len(),
        count(Verdict::Identical),
        count(Verdict::WithinNoise),
        count(Verdict::Different),
        count(Verdict::Undecided),
    );
    s.push_str("| algorithm | particles | metric | pairs | mean A | mean B | A − B [95 % CI] | verdict |\n");
    s.push_str("|---|---|---|---|---|---|---|---|\n");
    for c in cells {
        let diff = match &c.difference {
            Some(d) => match d.ci95 {
                Some(h) => format!(
                    "{} [{}, {}]",
                    signed(d.mean),
                    signed(d.mean - h),
                    signed(d.mean + h)
                ),
                None => signed(d.mean),
            },
            None => "—".into(),
        };
        let verdict = match c.verdict {
            Verdict::Identical => "identical",
            Verdict::WithinNoise => "within noise",
            Verdict::Different => "**different**",
            Verdict::Undecided => "undecided",
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.4} | {:.4} | {} | {} |",
            c.algorithm, c.particles, c.metric, c.pairs, c.means.0, c.means.1, diff, verdict
        );
    }
    s
}

/// A signed difference: four decimals, or three significant digits
/// below 10⁻³ (so that a change in the last bits does not print as 0).
fn signed(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() < 1e-3 {
        format!("{x:+.2e}")
    } else {
        format!("{x:+.4}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, rows: &[(&str, usize, usize, u64, f64)]) {
        std::fs::create_dir_all(dir).unwrap();
        let lines: Vec<String> = rows
            .iter()
            .map(|&(alg, p, run, seed, rmse)| {
                let mut r = RunRecord::example(run);
                r.algorithm = alg.into();
                r.particles = p;
                r.data_seed = seed;
                r.robot_rmse = rmse;
                r.landmark_rmse = 0.5;
                serde_json::to_string(&r).unwrap()
            })
            .collect();
        std::fs::write(dir.join("runs.jsonl"), lines.join("\n") + "\n").unwrap();
    }

    #[test]
    fn pairs_by_run_and_judges_each_cell() {
        let t = std::env::temp_dir().join(format!("compare-{}", std::process::id()));
        let (a, b) = (t.join("a"), t.join("b"));
        // cell X: the same; cell Y: +1 on every run (beyond noise); cell Z: ±0.1
        let mut ra = vec![];
        let mut rb = vec![];
        for k in 0..5 {
            let s = 100 + k as u64;
            ra.push(("X", 10, k, s, 1.0 + k as f64));
            rb.push(("X", 10, k, s, 1.0 + k as f64));
            ra.push(("Y", 10, k, s, 2.0 + k as f64 + 1.0 + 0.01 * k as f64));
            rb.push(("Y", 10, k, s, 2.0 + k as f64));
            ra.push(("Z", 10, k, s, 3.0 + if k % 2 == 0 { 0.1 } else { -0.1 }));
            rb.push(("Z", 10, k, s, 3.0));
        }
        rb.reverse(); // pairing is by run, not by line
        write(&a, &ra);
        write(&b, &rb);
        let cells = compare(&a, &b).unwrap();
        let robot = |alg: &str| {
            cells
                .iter()
                .find(|c| c.algorithm == alg && c.metric == "robot RMSE")
                .unwrap()
                .clone()
        };
        assert_eq!(robot("X").verdict, Verdict::Identical);
        assert_eq!(robot("Y").verdict, Verdict::Different);
        let y = robot("Y").difference.unwrap();
        assert!((y.mean - 1.02).abs() < 1e-12, "{}", y.mean);
        assert_eq!(robot("Z").verdict, Verdict::WithinNoise);
        assert_eq!(robot("Z").pairs, 5);
        assert_eq!(
            (signed(0.0), signed(-2.5e-9), signed(0.01234)),
            ("0".into(), "-2.50e-9".into(), "+0.0123".into())
        );
        // the landmark RMSE is the same in every record: identical
        assert!(
            cells
                .iter()
                .filter(|c| c.metric == "landmark RMSE")
                .all(|c| c.verdict == Verdict::Identical)
        );
        // a pair on different data is refused, naming the cell
        rb[0].3 += 1;
        write(&b, &rb);
        let e = compare(&a, &b).unwrap_err().to_string();
        assert!(
            e.contains("run 4 of Z at 10 particles") && e.contains("not the same data"),
            "{e}"
        );
        std::fs::remove_dir_all(&t).unwrap();
    }
}
