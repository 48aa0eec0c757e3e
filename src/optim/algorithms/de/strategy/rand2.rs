use super::{Builtin, MutationContext, MutationStrategy};
use serde::{Deserialize, Serialize};

/// DE/rand/2, eq. 12: `v = x_r1 + F·(x_r2 − x_r3) + F·(x_r4 − x_r5)`
/// (the paper prints the base vector as `x_1`; it is `x_r1`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rand2 {}

#[typetag::serde(name = "rand/2")]
impl MutationStrategy for Rand2 {
    fn name(&self) -> String {
        "DE/rand/2".into()
    }
    fn vectors(&self) -> usize {
        5
    }
    fn builtin(&self) -> Option<Builtin> {
        Some(Builtin::Rand2(*self))
    }
    #[inline(always)]
    fn mutate(&self, c: &mut MutationContext<'_>, out: &mut [f64]) {
        let n = out.len();
        let (r1, r2, r3) = (&c.x_r(1)[..n], &c.x_r(2)[..n], &c.x_r(3)[..n]);
        let (r4, r5) = (&c.x_r(4)[..n], &c.x_r(5)[..n]);
        for j in 0..n {
            out[j] = r1[j] + c.f * c.sub(r2[j], r3[j], j) + c.f * c.sub(r4[j], r5[j], j);
        }
    }
}
