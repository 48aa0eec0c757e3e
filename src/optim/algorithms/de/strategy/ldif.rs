//! LDIF and HDIF (eqs. 19–20): which of two difference vectors is the
//! "low" one. Only the LDIF strategies rank; the engine does not know.

use super::MutationContext;
use serde::{Deserialize, Serialize};

/// How LDIF and HDIF (eqs. 19–20) are told apart: of `d_a = x_r2 − x_r3`
/// and `d_b = x_r4 − x_r5`, LDIF is the one with the lower objective
/// (`d_b` when `f(d_a) > f(d_b)`, else `d_a`), HDIF the other.
///
/// The paper prints `f(x_r2 − x_r3)`, the objective at the difference
/// vector itself, which has no meaning for a pose; the choice of what
/// "the objective of a difference" is, is a configuration option.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DifferenceRanking {
    /// Mean objective of the two endpoints, `(f(x_r2) + f(x_r3))/2` against
    /// `(f(x_r4) + f(x_r5))/2`: already evaluated, no new evaluation.
    #[default]
    PairMean,
    /// As printed: `f(x_r2 − x_r3)` against `f(x_r4 − x_r5)`, evaluated in
    /// the target's context. Costs two evaluations per mutant vector (they
    /// are counted in the report).
    Literal,
    /// Objective of the first endpoint: `f(x_r2)` against `f(x_r4)`.
    Leading,
}

impl DifferenceRanking {
    /// Eq. 19 given the two scores: true when `d_a` is LDIF, i.e. unless
    /// `score_a > score_b` (ties go to `d_a`).
    #[inline(always)]
    pub fn ldif_is_a(score_a: f64, score_b: f64) -> bool {
        // written as `!(a > b)` so that a NaN score keeps the printed default
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        let r = !(score_a > score_b);
        r
    }

    /// Eq. 19 in `ctx`: true when `d_a = x_r2 − x_r3` is LDIF, false when
    /// `d_b = x_r4 − x_r5` is. `Literal` evaluates `d_a` then `d_b`
    /// (angles wrapped) through [`MutationContext::evaluate_with`].
    #[inline]
    pub fn rank(self, ctx: &mut MutationContext<'_>) -> bool {
        match self {
            Self::PairMean => Self::ldif_is_a(
                0.5 * (ctx.objective_r(2) + ctx.objective_r(3)),
                0.5 * (ctx.objective_r(4) + ctx.objective_r(5)),
            ),
            Self::Leading => Self::ldif_is_a(ctx.objective_r(2), ctx.objective_r(4)),
            Self::Literal => {
                let fa = difference_objective(ctx, 2, 3);
                let fb = difference_objective(ctx, 4, 5);
                Self::ldif_is_a(fa, fb)
            }
        }
    }

    /// Evaluations one ranking costs: 2 for `Literal`, else 0.
    pub fn evaluations(self) -> usize {
        if self == Self::Literal { 2 } else { 0 }
    }
}

/// `f(x_ra − x_rb)` in the target's context.
fn difference_objective(ctx: &mut MutationContext<'_>, a: usize, b: usize) -> f64 {
    let (xa, xb) = (ctx.x_r(a), ctx.x_r(b));
    let angles = ctx.angles;
    ctx.evaluate_with(|out| {
        for j in 0..out.len() {
            let angle = !angles.is_empty() && angles[j];
            out[j] = crate::optim::search::diff(xa[j], xb[j], angle);
        }
    })
}
