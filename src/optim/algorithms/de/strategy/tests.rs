//! Each strategy's mutant against its equation on hand-made vectors.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::rng::{Rng, stream};
use approx::assert_relative_eq;
use std::f64::consts::PI;

const X: [f64; 3] = [0.5, -1.0, 2.0]; // target x_i
const B: [f64; 3] = [0.1, 0.2, 0.3]; // x_best
const R: [[f64; 3]; 5] = [
    [1.0, 2.0, 3.0],    // x_r1
    [-1.0, 0.5, 4.0],   // x_r2
    [2.0, -3.0, 1.0],   // x_r3
    [0.25, 0.75, -2.0], // x_r4
    [3.0, 1.5, 0.5],    // x_r5
];
const F: f64 = 0.7;
/// Rows of the hand-made population: target, best, x_r1 … x_r5.
const RINDEX: [usize; 5] = [2, 3, 4, 5, 6];

/// A population of rows `[x_i, x_best, x_r1 … x_r5]` with `objectives`.
struct Hand {
    genomes: Vec<f64>,
    objectives: [f64; 7],
    angles: Vec<bool>,
    rng: Rng,
    scratch: [f64; 3],
}

impl Hand {
    fn new(best: [f64; 3], r: &[[f64; 3]; 5], angles: &[bool]) -> Self {
        let mut genomes = X.to_vec();
        genomes.extend(best);
        r.iter().for_each(|row| genomes.extend(row));
        Self {
            genomes,
            objectives: [0.0; 7],
            angles: angles.to_vec(),
            rng: stream(0, &[]),
            scratch: [0.0; 3],
        }
    }

    /// `s`'s mutant with scale `f` and, if given, the objective.
    fn mutate<'o>(
        &'o mut self,
        s: &dyn MutationStrategy,
        f: f64,
        objective: Option<TargetObjective<'o>>,
    ) -> ([f64; 3], usize) {
        let mut ctx = MutationContext {
            genomes: &self.genomes,
            objectives: &self.objectives,
            d: 3,
            angles: &self.angles,
            target: 0,
            best: 1,
            r: &RINDEX,
            f,
            rng: &mut self.rng,
            objective,
            scratch: &mut self.scratch,
            evaluations: 0,
        };
        let mut out = [f64::NAN; 3];
        s.mutate(&mut ctx, &mut out);
        (out, ctx.evaluations)
    }
}

fn mutate(s: &dyn MutationStrategy) -> [f64; 3] {
    Hand::new(B, &R, &[]).mutate(s, F, None).0
}

fn check(s: &dyn MutationStrategy, expected: impl Fn(usize) -> f64) {
    let got = mutate(s);
    for j in 0..3 {
        assert_relative_eq!(got[j], expected(j), epsilon = 1e-12);
    }
}

#[test]
fn rand1_is_eq10() {
    check(&Rand1 {}, |j| R[0][j] + F * (R[1][j] - R[2][j]));
    assert_eq!(Rand1 {}.vectors(), 3);
}

#[test]
fn best1_is_eq11() {
    check(&Best1 {}, |j| B[j] + F * (R[0][j] - R[1][j]));
    assert_eq!(Best1 {}.vectors(), 2);
}

#[test]
fn rand2_is_eq12() {
    check(&Rand2 {}, |j| {
        R[0][j] + F * (R[1][j] - R[2][j]) + F * (R[3][j] - R[4][j])
    });
    assert_eq!(Rand2 {}.vectors(), 5);
}

#[test]
fn best2_is_eq13() {
    check(&Best2 {}, |j| {
        B[j] + F * (R[0][j] - R[1][j]) + F * (R[2][j] - R[3][j])
    });
    assert_eq!(Best2 {}.vectors(), 4);
}

#[test]
fn current_to_best1_is_eq14() {
    check(&CurrentToBest1 {}, |j| {
        X[j] + F * (B[j] - X[j]) + F * (R[0][j] - R[1][j])
    });
}

#[test]
fn best1_ldif_is_eq18b_ranked_by_the_pair_means() {
    let s = Best1Ldif::default();
    assert_eq!((s.vectors(), s.first_vector()), (4, 2)); // x_r2..x_r5, never x_r1
    let mut h = Hand::new(B, &R, &[]);
    // pair-mean: (f(x_r2) + f(x_r3))/2 = 1.5 against (f(x_r4) + f(x_r5))/2 = 2
    h.objectives = [0.0, 0.0, 9.0, 1.0, 2.0, 3.0, 1.0];
    let (a, spent) = h.mutate(&s, F, None);
    assert_eq!(spent, 0);
    h.objectives = [0.0, 0.0, 9.0, 3.0, 2.0, 1.0, 1.0]; // 2.5 against 1: d_b
    let (b, _) = h.mutate(&s, F, None);
    for j in 0..3 {
        assert_relative_eq!(a[j], B[j] + F * (R[1][j] - R[2][j]), epsilon = 1e-12);
        assert_relative_eq!(b[j], B[j] + F * (R[3][j] - R[4][j]), epsilon = 1e-12);
    }
    // leading: f(x_r2) = 3 against f(x_r4) = 1: d_b, whatever the pair means
    h.objectives = [0.0, 0.0, 9.0, 3.0, 0.0, 1.0, 9.0];
    let leading = Best1Ldif {
        ranking: DifferenceRanking::Leading,
    };
    assert_eq!(h.mutate(&leading, F, None).0, b);
    // x_r1 plays no part
    let mut r = R;
    r[0] = [99.0; 3];
    let mut h = Hand::new(B, &r, &[]);
    h.objectives = [0.0, 0.0, 9.0, 1.0, 2.0, 3.0, 1.0];
    assert_eq!(h.mutate(&s, F, None).0, a);
}

#[test]
fn literal_ranking_evaluates_the_two_differences() {
    let s = Best1Ldif {
        ranking: DifferenceRanking::Literal,
    };
    assert_eq!(s.evaluations_per_mutant(), 2);
    let mut seen = Vec::new();
    // objective: first coordinate; d_a = x_r2 − x_r3 has -3, d_b has -2.75
    let mut objective = |g: &[f64]| {
        seen.push(g.to_vec());
        g[0]
    };
    let mut h = Hand::new(B, &R, &[]);
    let (got, spent) = h.mutate(&s, F, Some(&mut objective));
    assert_eq!(spent, 2);
    for j in 0..3 {
        assert_relative_eq!(got[j], B[j] + F * (R[1][j] - R[2][j]), epsilon = 1e-12);
        assert_relative_eq!(seen[0][j], R[1][j] - R[2][j], epsilon = 1e-12);
        assert_relative_eq!(seen[1][j], R[3][j] - R[4][j], epsilon = 1e-12);
    }
}

#[test]
fn mean_hdif_ldif_is_eq18c() {
    let s = MeanHdifLdif {};
    let got = mutate(&s);
    for j in 0..3 {
        let mean_base = 0.5 * (R[0][j] + B[j]);
        let mean_diff = 0.5 * ((R[1][j] - R[2][j]) + (R[3][j] - R[4][j]));
        assert_relative_eq!(got[j], mean_base + F * mean_diff, epsilon = 1e-12);
    }
}

#[test]
fn eq19_ranking_picks_the_lower_objective() {
    // LDIF = d_b when f(d_a) > f(d_b), else d_a
    assert!(!DifferenceRanking::ldif_is_a(2.0, 1.0));
    assert!(DifferenceRanking::ldif_is_a(1.0, 2.0));
    assert!(DifferenceRanking::ldif_is_a(1.0, 1.0));
}

#[test]
fn angle_differences_wrap() {
    // dimension 2 is an angle; r2 − r3 there is 3.0 − (−3.0) = 6.0 → 6 − 2π
    let mut r = R;
    r[1][2] = 3.0;
    r[2][2] = -3.0;
    let angles = [false, false, true];
    let got = Hand::new(B, &r, &angles).mutate(&Rand1 {}, F, None).0;
    assert_relative_eq!(got[2], r[0][2] + F * (6.0 - 2.0 * PI), epsilon = 1e-12);
    assert_relative_eq!(got[0], r[0][0] + F * (r[1][0] - r[2][0]), epsilon = 1e-12);
    // mean of two angles across the ±π seam is on the short arc
    let mut r = R;
    r[0][2] = PI - 0.1;
    let best = [0.1, 0.2, -PI + 0.1];
    let got = Hand::new(best, &r, &angles)
        .mutate(&MeanHdifLdif {}, 0.0, None)
        .0;
    assert_relative_eq!(crate::num::wrap_angle(got[2]), PI, epsilon = 1e-12);
}

#[test]
fn builtin_strategies_round_trip_through_typetag() {
    let mut all = builtin();
    all.push(Box::new(Best1Ldif {
        ranking: DifferenceRanking::Literal,
    }));
    assert_eq!(all.len(), 8);
    for s in &all {
        let json = serde_json::to_string(s).unwrap();
        let back: Box<dyn MutationStrategy> = serde_json::from_str(&json).unwrap();
        assert_eq!(back.name(), s.name(), "{json}");
        assert_eq!(tag(back.as_ref()), tag(s.as_ref()));
        assert_eq!(back.evaluations_per_mutant(), s.evaluations_per_mutant());
        let mut f = |g: &[f64]| g[0];
        let a = Hand::new(B, &R, &[]).mutate(back.as_ref(), F, Some(&mut f));
        let b = Hand::new(B, &R, &[]).mutate(s.as_ref(), F, Some(&mut f));
        assert_eq!(a, b);
    }
}
