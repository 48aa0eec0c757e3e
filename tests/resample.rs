//! Resamplers: right count, unbiased offspring numbers, no index past the
//! end, and resampled particles that are copies, never aliases.

use metapf::particles::ParticleSet;
use metapf::resample::{Resampler, ResamplerKind};
use metapf::rng::{Rng, stream};
use rand::SeedableRng;

fn kinds() -> Vec<ResamplerKind> {
    ResamplerKind::NAMES
        .iter()
        .map(|n| ResamplerKind::from_name(n).unwrap())
        .collect()
}

fn normalise(raw: &[f64]) -> Vec<f64> {
    let s: f64 = raw.iter().sum();
    raw.iter().map(|v| v / s).collect()
}

/// Draws `draws` resamplings of `n` indices from `w` and checks, for every
/// particle `i`, that the mean offspring count is `n w_i` within 5 sigma.
///
/// sigma² = n w_i (1 − w_i) / draws is the variance of the mean under
/// multinomial resampling; systematic, stratified and residual resampling
/// have a per-particle offspring variance no larger than multinomial's, so
/// it bounds all four. 5 sigma over the few hundred comparisons made in this
/// file leaves a false-alarm probability below 1e-3 (and every seed is
/// fixed). The extra `5 / draws` (five offspring in total) covers particles
/// whose expected total count `draws n w_i` is below one, where the normal
/// approximation fails: for a Poisson count of mean λ < 1,
/// P(count > λ + 5√λ + 5) < 1e-6.
fn check_offspring_means(kind: ResamplerKind, w: &[f64], n: usize, draws: usize, seed: u64) {
    let mut counts = vec![0u64; w.len()];
    let mut out = Vec::new();
    for d in 0..draws {
        let mut rng = stream(seed, &[d as u64]);
        kind.resample(w, n, &mut rng, &mut out);
        assert_eq!(
            out.len(),
            n,
            "{kind:?} returned {} indices, want {n}",
            out.len()
        );
        assert!(
            out.windows(2).all(|p| p[0] <= p[1]),
            "{kind:?}: indices not ascending"
        );
        for &a in &out {
            assert!(
                a < w.len(),
                "{kind:?}: index {a} past the end ({})",
                w.len()
            );
            counts[a] += 1;
        }
    }
    for (i, (&c, &wi)) in counts.iter().zip(w).enumerate() {
        let mean = c as f64 / draws as f64;
        let expect = n as f64 * wi;
        let sigma = (n as f64 * wi * (1.0 - wi) / draws as f64).sqrt();
        assert!(
            (mean - expect).abs() <= 5.0 * sigma + 5.0 / draws as f64,
            "{kind:?}, w = {wi:e}: particle {i} has {mean} offspring on average, want {expect} ± {}",
            5.0 * sigma + 5.0 / draws as f64
        );
    }
}

#[test]
fn offspring_means_match_n_w_for_simple_weights() {
    for kind in kinds() {
        check_offspring_means(kind, &[0.5, 0.3, 0.2], 3, 40_000, 1);
        // more indices than particles, and fewer
        check_offspring_means(kind, &[0.5, 0.3, 0.2], 10, 20_000, 2);
        check_offspring_means(kind, &normalise(&[1.0, 2.0, 3.0, 4.0, 5.0]), 2, 20_000, 3);
    }
}

#[test]
fn offspring_means_match_n_w_for_very_uneven_weights() {
    let n = 20;
    // one particle holds almost everything: floor(n w_0) = n − 1 copies,
    // the residual resampler must draw the last one from residuals
    let mut w = vec![1e-6; n];
    w[0] = 1.0 - 1e-6 * (n - 1) as f64;
    for kind in kinds() {
        check_offspring_means(kind, &w, n, 20_000, 4);
    }
    // weights spanning 300 orders of magnitude
    let raw: Vec<f64> = (0..n).map(|i| 10f64.powi(-(15 * i as i32))).collect();
    let w = normalise(&raw);
    for kind in kinds() {
        check_offspring_means(kind, &w, n, 20_000, 5);
    }
    // a few heavy particles among many light ones
    let raw: Vec<f64> = (0..50)
        .map(|i| if i % 17 == 0 { 1.0 } else { 1e-3 })
        .collect();
    let w = normalise(&raw);
    for kind in kinds() {
        check_offspring_means(kind, &w, 50, 20_000, 6);
    }
}

#[test]
fn one_particle_with_all_weight_gets_every_offspring() {
    let w = [0.0, 0.0, 1.0, 0.0];
    for kind in kinds() {
        let mut out = Vec::new();
        kind.resample(&w, 7, &mut stream(8, &[]), &mut out);
        assert_eq!(out, vec![2; 7], "{kind:?}");
    }
}

/// A generator whose first output is `u64::MAX`, so its first `f64` draw is
/// `1 − 2⁻⁵³`, the largest value below 1. Xoshiro256++ outputs
/// `rotl(s0 + s3, 23) + s0`; with `s0 = 0` and `s3 = rotr(!0, 23) = !0`
/// that is all ones.
fn rng_drawing_almost_one() -> Rng {
    let mut seed = [0u8; 32];
    seed[24..32].copy_from_slice(&u64::MAX.to_le_bytes());
    Rng::from_seed(seed)
}

#[test]
fn crafted_rng_draws_almost_one() {
    use rand::RngExt;
    let u: f64 = rng_drawing_almost_one().random();
    assert_eq!(u, 1.0 - f64::EPSILON / 2.0);
}

#[test]
fn cumulative_sum_below_one_never_indexes_past_the_end() {
    // ten times 0.1 sums to 0.9999999999999999 in floating point
    let w = vec![0.1; 10];
    assert!(w.iter().sum::<f64>() < 1.0);
    for kind in kinds() {
        for n in [1, 10, 13] {
            let mut out = Vec::new();
            kind.resample(&w, n, &mut rng_drawing_almost_one(), &mut out);
            assert_eq!(out.len(), n);
            assert!(
                out.iter().all(|&a| a < w.len()),
                "{kind:?}, n = {n}: {out:?}"
            );
        }
    }
    // systematic and stratified with one point: the point is 1 − 2⁻⁵³,
    // above the cumulative sum, and must land on the last particle
    for kind in [ResamplerKind::Systematic, ResamplerKind::Stratified] {
        let mut out = Vec::new();
        kind.resample(&w, 1, &mut rng_drawing_almost_one(), &mut out);
        assert_eq!(out, vec![9], "{kind:?}");
    }
    // and systematic with n points: the last, (u + n − 1)/n, rounds to 1.0
    let mut out = Vec::new();
    ResamplerKind::Systematic.resample(&w, 10, &mut rng_drawing_almost_one(), &mut out);
    assert_eq!(out[9], 9);
    // many 1/3s, renormalised by a sum that rounds: random draws, no panic
    let w = vec![1.0 / 3.0 / 1000.0; 3000];
    for kind in kinds() {
        let mut out = Vec::new();
        for d in 0..200 {
            kind.resample(&w, 3000, &mut stream(9, &[d]), &mut out);
            assert!(out.iter().all(|&a| a < w.len()));
        }
    }
}

#[test]
fn resampled_particles_are_copies_not_aliases() {
    let states: Vec<Vec<f64>> = (0..4).map(|i| vec![i as f64; 3]).collect();
    let mut set = ParticleSet::new(states).unwrap();
    set.log_weights_mut()[2] = 5.0;
    set.select(&[0, 2, 2, 2, 3]);
    assert_eq!(set.len(), 5);
    // weights are reset with the resampled particles
    assert!(set.log_weights().iter().all(|&lw| lw == -(5f64).ln()));
    set.states_mut()[1][0] = 99.0;
    set.states_mut()[1].push(1.0);
    assert_eq!(set.states()[1], vec![99.0, 2.0, 2.0, 1.0]);
    assert_eq!(set.states()[2], vec![2.0; 3]);
    assert_eq!(set.states()[3], vec![2.0; 3]);
    assert_eq!(set.states()[0], vec![0.0; 3]);
    assert_eq!(set.states()[4], vec![3.0; 3]);
}

#[test]
fn resampler_names_round_trip() {
    for name in ResamplerKind::NAMES {
        let kind = ResamplerKind::from_name(name).unwrap();
        let json = serde_json::to_string(&kind).unwrap();
        assert_eq!(json, format!("\"{name}\""));
    }
    let e = ResamplerKind::from_name("Systematic").unwrap_err();
    assert!(e.to_string().contains("resampler"), "{e}");
}

#[test]
fn unique_count_counts_distinct_ancestors() {
    use metapf::particles::unique_count;
    assert_eq!(unique_count(&[], 3), 0);
    assert_eq!(unique_count(&[0, 0, 2, 2, 2, 5], 6), 3);
    assert_eq!(unique_count(&[5, 0, 5, 2, 0], 6), 3); // unsorted
    let mut out = Vec::new();
    for kind in kinds() {
        let w = normalise(&[3.0, 0.0, 1.0, 0.5, 0.0, 2.0]);
        kind.resample(&w, 40, &mut stream(10, &[]), &mut out);
        let mut distinct = out.clone();
        distinct.dedup();
        assert_eq!(unique_count(&out, w.len()), distinct.len(), "{kind:?}");
        assert!(
            !out.contains(&1) && !out.contains(&4),
            "{kind:?}: zero-weight particle drawn"
        );
    }
}

/// Multinomial resampling against its own draws inverted by hand: the
/// sorted uniforms are the normalised partial sums of `n + 1` standard
/// exponentials `−ln(1 − U)` from the stream, and each ancestor is the
/// first particle whose cumulative weight exceeds its uniform (the last
/// when rounding leaves none).
#[test]
fn multinomial_inverts_the_streams_exponential_spacings() {
    use rand::RngExt;
    let w = normalise(&[0.3, 2.0, 0.01, 1.2, 0.7, 0.0, 3.1, 0.05]);
    for (seed, n) in [(5, 37), (6, 8), (7, 1)] {
        let mut got = Vec::new();
        ResamplerKind::Multinomial.resample(&w, n, &mut stream(seed, &[1]), &mut got);
        let mut rng = stream(seed, &[1]);
        let e: Vec<f64> = (0..=n).map(|_| -(1.0 - rng.random::<f64>()).ln()).collect();
        let total: f64 = e.iter().sum();
        let want: Vec<usize> = (0..n)
            .map(|k| {
                let u = e[..=k].iter().sum::<f64>() / total;
                let mut cum = 0.0;
                w.iter()
                    .position(|wi| {
                        cum += wi;
                        u < cum
                    })
                    .unwrap_or(w.len() - 1)
            })
            .collect();
        assert_eq!(got, want, "seed {seed}, n = {n}");
    }
}

/// Residual resampling of weights whose residuals sum to zero while
/// offspring remain to be drawn (all weights 0, an input the filters never
/// give): the remainder is drawn uniformly, so each of the 5 particles
/// gets n/5 = 1000 of 5000 offspring within 5 sigma (sigma = √(5000 · 0.2
/// · 0.8) ≈ 28.3), and no index is past the end.
#[test]
fn residual_of_zero_residuals_draws_the_remainder_uniformly() {
    let mut out = Vec::new();
    ResamplerKind::Residual.resample(&[0.0; 5], 5000, &mut stream(3, &[2]), &mut out);
    assert_eq!(out.len(), 5000);
    let mut counts = [0usize; 5];
    for &i in &out {
        counts[i] += 1;
    }
    for c in counts {
        assert!(c.abs_diff(1000) < 142, "{counts:?}");
    }
}
