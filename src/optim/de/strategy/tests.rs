//! Each strategy's mutant against its equation on hand-made vectors.
#![allow(clippy::needless_range_loop)]

use super::*;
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

fn input<'a>(angles: &'a [bool], ldif_is_a: bool, r: &'a [[f64; 3]; 5]) -> MutationInput<'a> {
    MutationInput {
        target: &X,
        best: &B,
        r: [&r[0], &r[1], &r[2], &r[3], &r[4]],
        f: F,
        angles,
        ldif_is_a,
    }
}

fn mutate(s: &dyn MutationStrategy, m: &MutationInput<'_>) -> [f64; 3] {
    let mut out = [f64::NAN; 3];
    s.mutate(m, &mut out);
    out
}

fn check(s: &dyn MutationStrategy, expected: impl Fn(usize) -> f64) {
    let got = mutate(s, &input(&[], true, &R));
    for j in 0..3 {
        assert_relative_eq!(got[j], expected(j), epsilon = 1e-12);
    }
}

#[test]
fn rand1_is_eq10() {
    check(&Rand1 {}, |j| R[0][j] + F * (R[1][j] - R[2][j]));
    assert_eq!(Rand1 {}.vectors(), &[0, 1, 2]);
}

#[test]
fn best1_is_eq11() {
    check(&Best1 {}, |j| B[j] + F * (R[0][j] - R[1][j]));
    assert_eq!(Best1 {}.vectors().len(), 2);
}

#[test]
fn rand2_is_eq12() {
    check(&Rand2 {}, |j| {
        R[0][j] + F * (R[1][j] - R[2][j]) + F * (R[3][j] - R[4][j])
    });
    assert_eq!(Rand2 {}.vectors().len(), 5);
}

#[test]
fn best2_is_eq13() {
    check(&Best2 {}, |j| {
        B[j] + F * (R[0][j] - R[1][j]) + F * (R[2][j] - R[3][j])
    });
    assert_eq!(Best2 {}.vectors().len(), 4);
}

#[test]
fn current_to_best1_is_eq14() {
    check(&CurrentToBest1 {}, |j| {
        X[j] + F * (B[j] - X[j]) + F * (R[0][j] - R[1][j])
    });
}

#[test]
fn best1_ldif_is_eq18b_with_either_ranking() {
    let s = Best1Ldif::default();
    assert_eq!(s.vectors(), &[1, 2, 3, 4]); // x_r2..x_r5, never x_r1
    let a = mutate(&s, &input(&[], true, &R));
    let b = mutate(&s, &input(&[], false, &R));
    for j in 0..3 {
        assert_relative_eq!(a[j], B[j] + F * (R[1][j] - R[2][j]), epsilon = 1e-12);
        assert_relative_eq!(b[j], B[j] + F * (R[3][j] - R[4][j]), epsilon = 1e-12);
    }
    // x_r1 plays no part
    let mut r = R;
    r[0] = [99.0; 3];
    assert_eq!(mutate(&s, &input(&[], true, &r)), a);
}

#[test]
fn mean_hdif_ldif_is_eq18c() {
    let s = MeanHdifLdif {};
    for ldif_is_a in [true, false] {
        let got = mutate(&s, &input(&[], ldif_is_a, &R));
        for j in 0..3 {
            let mean_base = 0.5 * (R[0][j] + B[j]);
            let mean_diff = 0.5 * ((R[1][j] - R[2][j]) + (R[3][j] - R[4][j]));
            assert_relative_eq!(got[j], mean_base + F * mean_diff, epsilon = 1e-12);
        }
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
    let got = mutate(&Rand1 {}, &input(&angles, true, &r));
    assert_relative_eq!(got[2], r[0][2] + F * (6.0 - 2.0 * PI), epsilon = 1e-12);
    assert_relative_eq!(got[0], r[0][0] + F * (r[1][0] - r[2][0]), epsilon = 1e-12);
    // mean of two angles across the ±π seam is on the short arc
    let mut r = R;
    r[0][2] = PI - 0.1;
    let mut m = input(&angles, true, &r);
    let best = [0.1, 0.2, -PI + 0.1];
    m.best = &best;
    m.f = 0.0;
    let got = mutate(&MeanHdifLdif {}, &m);
    assert_relative_eq!(crate::num::wrap_angle(got[2]), PI, epsilon = 1e-12);
}

#[test]
fn strategies_round_trip_through_typetag() {
    let all: Vec<Box<dyn MutationStrategy>> = vec![
        Box::new(Rand1 {}),
        Box::new(Best1 {}),
        Box::new(Rand2 {}),
        Box::new(Best2 {}),
        Box::new(CurrentToBest1 {}),
        Box::new(Best1Ldif {
            ranking: DifferenceRanking::Literal,
        }),
        Box::new(MeanHdifLdif {}),
    ];
    for s in &all {
        let json = serde_json::to_string(s).unwrap();
        let back: Box<dyn MutationStrategy> = serde_json::from_str(&json).unwrap();
        assert_eq!(back.name(), s.name(), "{json}");
        assert_eq!(back.ranking(), s.ranking());
        assert_eq!(
            mutate(back.as_ref(), &input(&[], false, &R)),
            mutate(s.as_ref(), &input(&[], false, &R))
        );
    }
}
