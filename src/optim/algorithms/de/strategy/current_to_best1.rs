use super::{Builtin, MutationContext, MutationStrategy};
use serde::{Deserialize, Serialize};

/// DE/current-to-best/1, eq. 14:
/// `v = x_i + F·(x_best − x_i) + F·(x_r1 − x_r2)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentToBest1 {}

#[typetag::serde(name = "current-to-best/1")]
impl MutationStrategy for CurrentToBest1 {
    fn name(&self) -> String {
        "DE/current-to-best/1".into()
    }
    fn vectors(&self) -> usize {
        2
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::CurrentToBest1(*self))
    }
    #[inline(always)]
    fn mutate(&self, c: &mut MutationContext<'_>, out: &mut [f64]) {
        let n = out.len();
        let (r1, r2) = (&c.x_r(1)[..n], &c.x_r(2)[..n]);
        let (x, best) = (&c.x_i()[..n], &c.x_best()[..n]);
        for j in 0..n {
            out[j] = x[j] + c.f * c.sub(best[j], x[j], j) + c.f * c.sub(r1[j], r2[j], j);
        }
    }
}
