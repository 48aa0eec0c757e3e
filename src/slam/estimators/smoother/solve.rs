//! Levenberg–Marquardt on the normal equations of a [`Graph`], solved with
//! faer's sparse Cholesky factorisation. The sparsity pattern of
//! `H = JᵀJ + μ diag(JᵀJ)` is the same at every iteration, so the symbolic
//! factorisation (fill-reducing ordering, elimination tree) is computed once
//! and reused.

use super::graph::{Estimate, Graph};
use crate::error::{Error, Result};
use crate::num::wrap_angle;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Mat, Side};
use serde::{Deserialize, Serialize};

/// Solver settings (serde: every field has a default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverOptions {
    /// Give up (with an error) after this many accepted or rejected steps.
    pub max_iterations: usize,
    /// Converged when an accepted step moves no unknown by more than this
    /// (metres for positions, radians for headings).
    pub step_tolerance: f64,
    /// The Levenberg–Marquardt damping `μ` of the first step (a start near
    /// the optimum, such as a warm start, converges sooner with a small
    /// one: the long-wavelength modes of a path have curvatures ~1/n² of
    /// a single pose's, and `μ` damps them first).
    pub initial_damping: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iterations: 200,
            step_tolerance: 1e-9,
            initial_damping: 1e-4,
        }
    }
}

/// What [`solve`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The optimum.
    pub estimate: Estimate,
    /// `Σ r²` of the whitened residuals at the optimum.
    pub chi2: f64,
    /// Degrees of freedom: residuals − unknowns.
    pub dof: usize,
    /// Levenberg–Marquardt steps taken (accepted and rejected).
    pub iterations: usize,
}

/// One factor's Jacobian block: `rows × cols` at column `offset` of `J`.
struct Block {
    offset: usize,
    cols: usize,
    j: [[f64; 3]; 3],
}

/// Accumulates `JᵀJ` (upper triangle, as triplets in a fixed order) and
/// `Jᵀr`.
struct Normal {
    pattern: Option<Vec<Pair<usize, usize>>>,
    vals: Vec<f64>,
    grad: Vec<f64>,
    diag: Vec<f64>,
}

impl Normal {
    fn add(&mut self, r: &[f64], blocks: &[Block]) {
        for a in blocks {
            for c in 0..a.cols {
                let g: f64 = r.iter().enumerate().map(|(i, ri)| a.j[i][c] * ri).sum();
                self.grad[a.offset + c] += g;
            }
            for b in blocks.iter().filter(|b| b.offset >= a.offset) {
                for c1 in 0..a.cols {
                    let c2_start = if b.offset == a.offset { c1 } else { 0 };
                    for c2 in c2_start..b.cols {
                        let v: f64 = (0..r.len()).map(|i| a.j[i][c1] * b.j[i][c2]).sum();
                        let (row, col) = (a.offset + c1, b.offset + c2);
                        if row == col {
                            self.diag[row] += v;
                        }
                        self.vals.push(v);
                        if let Some(p) = &mut self.pattern {
                            p.push(Pair::new(row, col));
                        }
                    }
                }
            }
        }
    }
}

/// Column of node `i`'s pose (node 0 is fixed: `None`).
fn pose_col(i: usize) -> Option<usize> {
    i.checked_sub(1).map(|i| 3 * i)
}

/// Builds `JᵀJ`, `Jᵀr` at `x`.
fn linearise(g: &Graph, x: &Estimate, record_pattern: bool) -> Normal {
    let n = g.unknowns();
    let mut ne = Normal {
        pattern: record_pattern.then(Vec::new),
        vals: Vec::new(),
        grad: vec![0.0; n],
        diag: vec![0.0; n],
    };
    let lm0 = 3 * g.segments.len();
    let mut blocks = Vec::with_capacity(2);
    let block = |offset, cols, m, f: &dyn Fn(usize, usize) -> f64| {
        let mut j = [[0.0; 3]; 3];
        for (i, row) in j.iter_mut().enumerate().take(m) {
            for (c, v) in row.iter_mut().enumerate().take(cols) {
                *v = f(i, c);
            }
        }
        Block { offset, cols, j }
    };
    for (i, s) in g.segments.iter().enumerate() {
        let (r, ja, jb) = s.residual(&x.poses[i], &x.poses[i + 1]);
        blocks.clear();
        if let Some(o) = pose_col(i) {
            blocks.push(block(o, 3, 3, &|a, b| ja[(a, b)]));
        }
        blocks.push(block(3 * i, 3, 3, &|a, b| jb[(a, b)]));
        ne.add(r.as_slice(), &blocks);
    }
    for s in &g.sightings {
        let (r, jp, jl) = g.sighting_residual(s, x);
        blocks.clear();
        if let Some(o) = pose_col(s.node) {
            blocks.push(block(o, 3, 2, &|a, b| jp[(a, b)]));
        }
        blocks.push(block(lm0 + 2 * s.slot, 2, 2, &|a, b| jl[(a, b)]));
        ne.add(r.as_slice(), &blocks);
    }
    ne
}

/// `x ⊞ δ` (headings wrapped).
fn step(g: &Graph, x: &Estimate, d: &[f64]) -> Estimate {
    let mut y = x.clone();
    for (i, p) in y.poses.iter_mut().enumerate().skip(1) {
        let o = 3 * (i - 1);
        p.x += d[o];
        p.y += d[o + 1];
        p.z = wrap_angle(p.z + d[o + 2]);
    }
    let lm0 = 3 * g.segments.len();
    for (s, l) in y.landmarks.iter_mut().enumerate() {
        l.x += d[lm0 + 2 * s];
        l.y += d[lm0 + 2 * s + 1];
    }
    y
}

fn degenerate(reason: String) -> Error {
    Error::Degenerate { step: 0, reason }
}

/// Minimises `Σ r²` over the graph from `init` by Levenberg–Marquardt:
/// `(JᵀJ + μ diag(JᵀJ)) δ = −Jᵀr`; a step that lowers the cost is accepted
/// and `μ` divided by 3, otherwise `μ` is multiplied by 4. Converged when
/// an accepted step with `μ ≤ 0.01` moves no unknown by more than
/// `step_tolerance`, or when the predicted decrease of χ² is below 1e-14 of
/// χ² (rounding). Errors when
/// `init` does not fit the graph, when no step lowers the cost before `μ`
/// exceeds 1e16 while steps are still large, or when `max_iterations` runs
/// out.
pub fn solve(g: &Graph, init: Estimate, opts: &SolverOptions) -> Result<Solution> {
    if init.poses.len() != g.nodes() || init.landmarks.len() != g.ids.len() {
        return Err(Error::input(
            "smoother start",
            format!(
                "{} poses and {} landmarks, the graph has {} nodes and {} landmarks",
                init.poses.len(),
                init.landmarks.len(),
                g.nodes(),
                g.ids.len()
            ),
        ));
    }
    let n = g.unknowns();
    let dof = g.residuals().saturating_sub(n);
    let mut x = init;
    let mut cost = g.chi2(&x);
    if !cost.is_finite() {
        return Err(degenerate(format!("smoother start has χ² = {cost}")));
    }
    if n == 0 {
        return Ok(Solution {
            estimate: x,
            chi2: cost,
            dof,
            iterations: 0,
        });
    }
    let first = linearise(g, &x, true);
    let mut pairs = first.pattern.clone().expect("recorded");
    pairs.extend((0..n).map(|k| Pair::new(k, k)));
    let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
        .map_err(|e| degenerate(format!("smoother: sparse pattern ({e:?})")))?;
    let llt_symbolic = SymbolicLlt::try_new(symbolic.as_ref(), Side::Upper)
        .map_err(|e| degenerate(format!("smoother: symbolic Cholesky ({e:?})")))?;
    let mut mu = opts.initial_damping;
    let mut ne = first;
    let mut iterations = 0;
    loop {
        // faer's kernels leave the upper SIMD state dirty (crate::simd)
        let _clean = crate::simd::CleanUpperOnDrop;
        let mut vals = ne.vals.clone();
        vals.extend(ne.diag.iter().map(|d| mu * d));
        let h = SparseColMat::new_from_argsort(symbolic.clone(), &argsort, &vals)
            .map_err(|e| degenerate(format!("smoother: sparse matrix ({e:?})")))?;
        iterations += 1;
        if iterations > opts.max_iterations {
            return Err(degenerate(format!(
                "smoother did not converge in {} iterations (χ² = {cost})",
                opts.max_iterations
            )));
        }
        let Ok(llt) = Llt::try_new_with_symbolic(llt_symbolic.clone(), h.as_ref(), Side::Upper)
        else {
            mu *= 4.0;
            if mu > 1e16 {
                return Err(degenerate(
                    "smoother: normal equations not positive definite".into(),
                ));
            }
            continue;
        };
        let mut d = Mat::from_fn(n, 1, |k, _| -ne.grad[k]);
        llt.solve_in_place(d.as_mut());
        let d: Vec<f64> = (0..n).map(|k| d[(k, 0)]).collect();
        let size = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        // The χ² decrease the linear model predicts: −gᵀδ + μ δᵀ D δ (≥ 0).
        let predicted: f64 = (0..n)
            .map(|k| -ne.grad[k] * d[k] + mu * ne.diag[k] * d[k] * d[k])
            .sum();
        let y = step(g, &x, &d);
        let new_cost = g.chi2(&y);
        if new_cost.is_finite() && new_cost < cost {
            x = y;
            cost = new_cost;
            // A small step counts only near Gauss–Newton (small μ): a large
            // μ shortens every step, also far from the optimum.
            if size <= opts.step_tolerance && mu <= 1e-2 {
                break;
            }
            mu = (mu / 3.0).max(1e-12);
            ne = linearise(g, &x, false);
        } else {
            if predicted <= 1e-14 * cost {
                break; // at the optimum to rounding: nothing left to gain
            }
            mu *= 4.0;
            if mu > 1e16 {
                return Err(degenerate(format!(
                    "smoother: no step lowers χ² = {cost} (last step {size:.3e})"
                )));
            }
        }
    }
    Ok(Solution {
        estimate: x,
        chi2: cost,
        dof,
        iterations,
    })
}
