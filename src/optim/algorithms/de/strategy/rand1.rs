use super::{Builtin, MutationContext, MutationStrategy};
use serde::{Deserialize, Serialize};

/// DE/rand/1, eq. 10: `v = x_r1 + F·(x_r2 − x_r3)`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rand1 {}

#[typetag::serde(name = "rand/1")]
impl MutationStrategy for Rand1 {
    fn name(&self) -> String {
        "DE/rand/1".into()
    }
    fn vectors(&self) -> usize {
        3
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Rand1(*self))
    }
    #[inline(always)]
    fn mutate(&self, c: &mut MutationContext<'_>, out: &mut [f64]) {
        let n = out.len();
        let (r1, r2, r3) = (&c.x_r(1)[..n], &c.x_r(2)[..n], &c.x_r(3)[..n]);
        for j in 0..n {
            out[j] = r1[j] + c.f * c.sub(r2[j], r3[j], j);
        }
    }
}
