//! The generic filter's block move: the filter still matches the Kalman
//! filter with it, the move keeps the weights, gives the same result on one
//! and two threads, and refuses a model without a transition density.

use metapf::filter::FilterBuilder;
use metapf::kalman::kalman_filter;
use metapf::model::library::{BearingsOnly, LinearGaussian, Ungm};
use metapf::moves::BlockMove;
use metapf::rng::{purpose, stream};

const T: usize = 100;

fn lag5() -> BlockMove {
    BlockMove {
        lag: 5,
        jitter: vec![0.1],
        ..BlockMove::default()
    }
}

#[test]
fn with_the_move_the_filter_still_matches_kalman() {
    // The bound of tests/filter.rs (bootstrap_matches_kalman_at_ten_thousand_
    // particles): max_t |mean_t − E[x_t|y]| / sqrt(P_t / ESS_t) < 4. The move
    // keeps every particle's target, so the filtering distribution, and the
    // bound, are unchanged; a move that biased the particles would not pass.
    let model = LinearGaussian::default();
    let ys = model.simulate(T, &mut stream(11, &[purpose::DATA])).1;
    let kf = kalman_filter(&model, &ys).unwrap();
    let mut pf = FilterBuilder::new(model)
        .particles(10_000)
        .seed(3)
        .block_move(lag5())
        .build()
        .unwrap();
    let (diags, means) = pf.run(&ys, |x| *x).unwrap();
    let mut max_z: f64 = 0.0;
    for t in 0..T {
        let se = (kf.variances[t] / diags[t].ess).sqrt();
        max_z = max_z.max((means[t] - kf.means[t]).abs() / se);
    }
    let s = pf.move_stats().unwrap();
    eprintln!("max z {max_z:.3}, acceptance {:.3}", s.acceptance_rate());
    assert!(s.accepted > 0 && s.accepted < s.proposed, "{s:?}");
    assert!(max_z < 4.0, "max normalised mean error {max_z}");
}

#[test]
fn the_move_keeps_the_weights_and_is_thread_count_independent() {
    let model = Ungm::default();
    let ys = model.simulate(40, &mut stream(5, &[purpose::DATA])).1;
    let run = |threads, with_move: bool| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut b = FilterBuilder::new(Ungm::default()).particles(300).seed(2);
                if with_move {
                    b = b.block_move(lag5());
                }
                let mut pf = b.build().unwrap();
                let mut out = Vec::new();
                for y in &ys {
                    pf.step(y).unwrap();
                    let p = pf.particles().unwrap();
                    out.push((p.states().to_vec(), p.log_weights().to_vec()));
                }
                (out, pf.move_stats())
            })
    };
    let (plain, _) = run(1, false);
    let (moved, stats) = run(1, true);
    assert_eq!(run(2, true), (moved.clone(), stats));
    // step 0 (no resampling before the move, so the same parents): same
    // weights, the states moved
    assert_eq!(plain[0].1, moved[0].1);
    assert_ne!(plain[0].0, moved[0].0);
    assert!(stats.unwrap().accepted > 0);
}

#[test]
fn refuses_a_model_without_a_transition_density_and_a_prior_jitter() {
    let m = BearingsOnly::default();
    let ys = m.simulate(3, &mut stream(1, &[purpose::DATA])).1;
    let mut pf = FilterBuilder::new(m)
        .particles(50)
        .block_move(lag5())
        .build()
        .unwrap();
    let e = pf.step(&ys[0]).unwrap_err().to_string();
    assert!(e.contains("transition_log_density"), "{e}");
    assert_eq!(pf.steps(), 0, "a failed step changes nothing");
    let with_prior = BlockMove {
        prior_jitter: 0.2,
        ..lag5()
    };
    let mut pf = FilterBuilder::new(Ungm::default())
        .particles(50)
        .block_move(with_prior)
        .build()
        .unwrap();
    let e = pf.step(&0.3).unwrap_err().to_string();
    assert!(e.contains("block_move.prior_jitter"), "{e}");
    let e = FilterBuilder::new(Ungm::default())
        .particles(2)
        .block_move(lag5())
        .build()
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("at least 3 particles"), "{e}");
}
