//! FastSLAM 2.0's fixed-lag block move: it keeps the weights, moves the
//! poses (and their maps), gives the same result on one and two threads,
//! and refuses what it cannot target, naming the field.

mod slam_common;

use metapf::moves::BlockMove;
use metapf::slam::association::Association;
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::estimators::fastslam::FastSlam;
use metapf::slam::log::{Event, SlamLog};
use metapf::slam::maps::store::{LandmarkStore, TreeStore};
use metapf::slam::simulation::sim::SimConfig;
use slam_common::{cfg, truncated};

fn with_move(particles: usize, m: BlockMove) -> SlamConfig {
    SlamConfig {
        block_move: Some(m),
        ..cfg(particles, 3)
    }
}

fn fs2(log: &SlamLog, c: &SlamConfig) -> FastSlam<TreeStore> {
    FastSlam::new(Algorithm::FastSlam2, log, c).unwrap()
}

fn move5() -> BlockMove {
    BlockMove {
        lag: 5,
        independent: 0.5,
        prior_jitter: 0.1,
        ..BlockMove::default()
    }
}

#[test]
fn the_move_keeps_the_weights_and_moves_poses_and_maps() {
    let log = truncated(&SimConfig::paper(), 2, 600);
    let (mut plain, mut moved) = (fs2(&log, &cfg(20, 3)), fs2(&log, &with_move(20, move5())));
    let mut first_move = None;
    for (k, e) in log.events.iter().enumerate() {
        plain.process(e).unwrap();
        moved.process(e).unwrap();
        let (a, b) = (plain.particles(), moved.particles());
        // the move runs after the weights are set: they are the same
        assert_eq!(a.log_weights(), b.log_weights(), "event {k}");
        let poses = |f: &FastSlam<TreeStore>| -> Vec<_> {
            f.particles().states().iter().map(|p| p.pose).collect()
        };
        if poses(&plain) != poses(&moved) {
            first_move = Some(k);
            break;
        }
    }
    let k = first_move.expect("no block move was accepted in 600 events");
    assert!(
        matches!(log.events[k], Event::Observe { .. }),
        "moved at a control"
    );
    let stats = moved.move_stats().unwrap();
    assert!(
        stats.accepted > 0 && stats.accepted <= stats.proposed,
        "{stats:?}"
    );
    // a moved particle's map was rebuilt along its new block: some
    // landmark mean differs from the unmoved filter's
    let differs = plain
        .particles()
        .states()
        .iter()
        .zip(moved.particles().states())
        .filter(|(p, q)| p.pose != q.pose)
        .any(|(p, q)| {
            let mut d = false;
            p.map
                .for_each(|key, lm| d |= q.map.get(key).map(|l| l.mean) != Some(lm.mean));
            d
        });
    assert!(differs, "the maps of the moved particles were not rebuilt");
    assert!(plain.move_stats().is_none());
}

#[test]
fn same_result_on_one_and_two_threads() {
    let log = truncated(&SimConfig::paper(), 4, 900);
    let unknown = SlamConfig {
        association: Association::unknown(),
        ..with_move(40, move5())
    };
    for c in [with_move(40, move5()), unknown] {
        same_on_one_and_two_threads(&log, &c);
    }
}

/// Under unknown association the move replays each particle's own
/// decisions; it still keeps the weights and moves poses.
#[test]
fn unknown_association_keeps_the_weights() {
    let log = truncated(&SimConfig::paper(), 6, 1200);
    let unknown = |m| SlamConfig {
        association: Association::unknown(),
        block_move: m,
        ..cfg(30, 3)
    };
    let (mut plain, mut moved) = (
        fs2(&log, &unknown(None)),
        fs2(&log, &unknown(Some(move5()))),
    );
    let mut differ = false;
    for (k, e) in log.events.iter().enumerate() {
        plain.process(e).unwrap();
        moved.process(e).unwrap();
        assert_eq!(
            plain.particles().log_weights(),
            moved.particles().log_weights(),
            "event {k}"
        );
        let poses = |f: &FastSlam<TreeStore>| -> Vec<_> {
            f.particles().states().iter().map(|p| p.pose).collect()
        };
        if poses(&plain) != poses(&moved) {
            differ = true;
            break;
        }
    }
    assert!(differ, "no block move was accepted in 1200 events");
}

fn same_on_one_and_two_threads(log: &SlamLog, c: &SlamConfig) {
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut f = fs2(log, c);
                for e in &log.events {
                    f.process(e).unwrap();
                }
                let poses: Vec<_> = f.particles().states().iter().map(|p| p.pose).collect();
                (poses, f.particles().log_weights().to_vec(), f.move_stats())
            })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.2.unwrap().accepted > 0);
    assert_eq!(a, b);
}

#[test]
fn refusals_name_the_field() {
    let log = truncated(&SimConfig::paper(), 1, 50);
    let err = |alg, c: &SlamConfig| {
        FastSlam::<TreeStore>::new(alg, &log, c)
            .unwrap_err()
            .to_string()
    };
    let e = err(Algorithm::FastSlam1, &with_move(10, move5()));
    assert!(e.contains("block_move") && e.contains("Gaussian"), "{e}");
    let e = err(
        Algorithm::FastSlam2,
        &with_move(
            10,
            BlockMove {
                jitter: vec![0.1, 0.1],
                ..move5()
            },
        ),
    );
    assert!(
        e.contains("block_move.jitter") && e.contains("got 2"),
        "{e}"
    );
    let e = err(
        Algorithm::FastSlam2,
        &with_move(
            10,
            BlockMove {
                independent: 1.5,
                ..move5()
            },
        ),
    );
    assert!(e.contains("block_move.independent"), "{e}");
    // from a config file, an unknown key is named too
    let e = toml::from_str::<SlamConfig>("block_move = { lag = 2, lags = 3 }")
        .unwrap_err()
        .to_string();
    assert!(e.contains("lags"), "{e}");
}
