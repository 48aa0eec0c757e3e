use super::{Builtin, MutationContext, MutationStrategy};
use serde::{Deserialize, Serialize};

/// DE/best/2, eq. 13: `v = x_best + F·(x_r1 − x_r2) + F·(x_r3 − x_r4)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Best2 {}

#[typetag::serde(name = "best/2")]
impl MutationStrategy for Best2 {
    fn name(&self) -> String {
        "DE/best/2".into()
    }
    fn vectors(&self) -> usize {
        4
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Best2(*self))
    }
    #[inline(always)]
    fn mutate(&self, c: &mut MutationContext<'_>, out: &mut [f64]) {
        let n = out.len();
        let (r1, r2, r3) = (&c.x_r(1)[..n], &c.x_r(2)[..n], &c.x_r(3)[..n]);
        let (r4, best) = (&c.x_r(4)[..n], &c.x_best()[..n]);
        for j in 0..n {
            out[j] = best[j] + c.f * c.sub(r1[j], r2[j], j) + c.f * c.sub(r3[j], r4[j], j);
        }
    }
}
