use super::{Builtin, MutationContext, MutationStrategy};
use serde::{Deserialize, Serialize};

/// DE/best/1, eq. 11 (and the first MDE strategy, eq. 18a):
/// `v = x_best + F·(x_r1 − x_r2)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Best1 {}

#[typetag::serde(name = "best/1")]
impl MutationStrategy for Best1 {
    fn name(&self) -> String {
        "DE/best/1".into()
    }
    fn vectors(&self) -> usize {
        2
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Best1(*self))
    }
    #[inline(always)]
    fn mutate(&self, c: &mut MutationContext<'_>, out: &mut [f64]) {
        let n = out.len();
        let (r1, r2, best) = (&c.x_r(1)[..n], &c.x_r(2)[..n], &c.x_best()[..n]);
        for j in 0..n {
            out[j] = best[j] + c.f * c.sub(r1[j], r2[j], j);
        }
    }
}
