//! The weighted particle set against hand-computed weights: normalisation
//! (by log-sum-exp, so weights far from 1 lose nothing), the effective
//! sample size, the weighted mean, and the checks that name a degenerate
//! weight.

use metapf::particles::ParticleSet;

const OFFSET: f64 = 1000.0; // exp(1000) overflows: only log-sum-exp survives it

/// States 10, 20, 30 with weights proportional to 1, 2, 3.
fn set() -> ParticleSet<f64> {
    let lw = [1.0f64, 2.0, 3.0].map(|w| OFFSET + w.ln()).to_vec();
    ParticleSet::with_log_weights(vec![10.0, 20.0, 30.0], lw).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn normalised_weights_total_and_ess_are_the_hand_computed_ones() {
    let s = set();
    assert_eq!((s.len(), s.is_empty()), (3, false));
    assert!(close(s.log_total_weight(), OFFSET + 6f64.ln()));
    let w = s.normalized_weights();
    assert_eq!(w.len(), 3);
    for (got, want) in w.iter().zip([1.0 / 6.0, 2.0 / 6.0, 3.0 / 6.0]) {
        assert!(close(*got, want), "{w:?}");
    }
    let mut into = vec![7.0; 5];
    s.normalized_weights_into(&mut into);
    assert_eq!(into, w);
    // ESS = 1 / Σ w² = 36 / 14
    assert!(close(s.ess(), 36.0 / 14.0), "{}", s.ess());
    // (10·1 + 20·2 + 30·3) / 6
    assert!(close(s.weighted_mean(|x| *x), 140.0 / 6.0));
}

#[test]
fn normalize_returns_the_log_total_and_leaves_weights_that_sum_to_one() {
    let mut s = set();
    assert!(close(s.normalize(), OFFSET + 6f64.ln()));
    for (got, want) in s.log_weights().iter().zip([1.0f64, 2.0, 3.0]) {
        assert!(close(*got, (want / 6.0).ln()), "{:?}", s.log_weights());
    }
    // normalised already: the total is now 1
    assert!(close(s.normalize(), 0.0));
}

#[test]
fn zero_total_weight_gives_zero_weights_and_no_nan() {
    let mut s = ParticleSet::with_log_weights(vec![1.0, 2.0], vec![f64::NEG_INFINITY; 2]).unwrap();
    assert_eq!(s.normalized_weights(), vec![0.0, 0.0]);
    assert_eq!(s.ess(), 0.0);
    assert_eq!(s.weighted_mean(|x| *x), 0.0);
    assert_eq!(s.normalize(), f64::NEG_INFINITY);
    assert_eq!(s.log_weights(), &[f64::NEG_INFINITY; 2]);
}

#[test]
fn check_weights_names_the_particle_and_the_step() {
    let with = |lw: Vec<f64>| ParticleSet::with_log_weights(vec![0.0; lw.len()], lw).unwrap();
    assert!(
        with(vec![0.0, f64::NEG_INFINITY, -3.0])
            .check_weights(4)
            .is_ok()
    );
    for bad in [f64::NAN, f64::INFINITY] {
        let e = with(vec![0.0, bad, -3.0])
            .check_weights(4)
            .unwrap_err()
            .to_string();
        assert!(e.contains("particle 1") && e.contains('4'), "{e}");
    }
    let e = with(vec![f64::NEG_INFINITY; 3])
        .check_weights(9)
        .unwrap_err()
        .to_string();
    assert!(e.contains("weight zero") && e.contains('9'), "{e}");
}

#[test]
fn parts_mut_gives_the_states_and_their_weights() {
    let mut s = set();
    let (states, lw) = s.parts_mut();
    assert_eq!(states, &[10.0, 20.0, 30.0]);
    assert_eq!(lw.len(), 3);
    states[2] = 60.0;
    lw[0] = f64::NEG_INFINITY;
    assert_eq!(s.states(), &[10.0, 20.0, 60.0]);
    // weights 0, 2, 3: (20·2 + 60·3) / 5
    assert!(close(s.weighted_mean(|x| *x), 220.0 / 5.0));
}

#[test]
fn normalize_into_gives_weights_total_and_ess_at_once() {
    let mut s = set();
    let mut w = vec![9.0];
    let (log_total, ess) = s.normalize_into(&mut w);
    assert!(close(log_total, OFFSET + 6f64.ln()));
    assert!(close(ess, 36.0 / 14.0));
    for (k, want) in [1.0f64, 2.0, 3.0].into_iter().enumerate() {
        assert!(close(w[k], want / 6.0), "{w:?}");
        assert!(
            close(s.log_weights()[k], (want / 6.0).ln()),
            "{:?}",
            s.log_weights()
        );
    }
}

#[test]
fn unique_count_counts_unsorted_ancestors_too() {
    use metapf::particles::unique_count;
    assert_eq!(unique_count(&[3, 1, 3, 0, 1], 4), 3);
    assert_eq!(unique_count(&[2, 0, 0, 1], 4), 3);
    assert_eq!(unique_count(&[0, 0, 2, 3], 4), 3);
    assert_eq!(unique_count(&[], 4), 0);
}
