use super::{Builtin, DifferenceRanking, MutationContext, MutationStrategy};
use serde::{Deserialize, Serialize};

/// Eq. 18b: `v = x_best + F·LDIF`, LDIF the lower-objective one of
/// `x_r2 − x_r3` and `x_r4 − x_r5` (eq. 19, ranked by `ranking`). Uses the
/// four vectors `x_r2 … x_r5`, so needs `NP >= 5`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Best1Ldif {
    /// How LDIF is told from HDIF (default `pair-mean`).
    pub ranking: DifferenceRanking,
}

#[typetag::serde(name = "best/1-ldif")]
impl MutationStrategy for Best1Ldif {
    fn name(&self) -> String {
        "DE/best/1/LDIF".into()
    }
    fn vectors(&self) -> usize {
        4
    }
    fn first_vector(&self) -> usize {
        2
    }
    fn evaluations_per_mutant(&self) -> usize {
        self.ranking.evaluations()
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Best1Ldif(*self))
    }
    #[inline(always)]
    fn mutate(&self, c: &mut MutationContext<'_>, out: &mut [f64]) {
        let n = out.len();
        let (lo, hi) = if self.ranking.rank(c) { (2, 3) } else { (4, 5) };
        let (a, b, best) = (&c.x_r(lo)[..n], &c.x_r(hi)[..n], &c.x_best()[..n]);
        for j in 0..n {
            out[j] = best[j] + c.f * c.sub(a[j], b[j], j);
        }
    }
}
