use super::{Builtin, MutationContext, MutationStrategy};
use serde::{Deserialize, Serialize};

/// Eq. 18c: `v = mean(x_r1, x_best) + F·mean(HDIF, LDIF)`, with
/// LDIF/HDIF the two differences `d_a = x_r2 − x_r3`, `d_b = x_r4 − x_r5`
/// (eqs. 19–20). Uses `x_r1 … x_r5`, so needs `NP >= 6`.
///
/// `mean(HDIF, LDIF) = (d_a + d_b)/2` whichever of the two is the lower,
/// so this strategy needs no ranking and spends no evaluation on one
/// (not even under a `literal` ranking elsewhere in the set).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeanHdifLdif {}

#[typetag::serde(name = "mean/hdif-ldif")]
impl MutationStrategy for MeanHdifLdif {
    fn name(&self) -> String {
        "DE/mean/HDIF-LDIF".into()
    }
    fn vectors(&self) -> usize {
        5
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::MeanHdifLdif(*self))
    }
    #[inline(always)]
    fn mutate(&self, c: &mut MutationContext<'_>, out: &mut [f64]) {
        let n = out.len();
        let (r1, r2, r3) = (&c.x_r(1)[..n], &c.x_r(2)[..n], &c.x_r(3)[..n]);
        let (r4, r5, best) = (&c.x_r(4)[..n], &c.x_r(5)[..n], &c.x_best()[..n]);
        for j in 0..n {
            // mean(HDIF, LDIF) = (d_a + d_b)/2 whichever is the lower
            let (da, db) = (c.sub(r2[j], r3[j], j), c.sub(r4[j], r5[j], j));
            out[j] = c.mean(r1[j], best[j], j) + c.f * (0.5 * (db + da));
        }
    }
}
