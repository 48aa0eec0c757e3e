//! The reading switches of FastSLAM (`slam::readings`): the
//! default of each reproduces the default configuration bit for bit, and
//! each other setting changes what it should and nothing else.

mod slam_common;

use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::estimators::fastslam::FastSlam;
use metapf::slam::maps::store::{LandmarkStore, TreeStore};
use metapf::slam::readings::{
    FitnessCovariance, OptimizerOrder, ResampleRule, ScoredEstimate, SearchBox,
};
use metapf::slam::run::{RunResult, run};
use metapf::slam::simulation::sim::SimConfig;
use slam_common::{cfg, truncated};

fn untimed(mut r: RunResult) -> String {
    r.wall_time_s = 0.0;
    serde_json::to_string(&r).unwrap()
}

fn de(c: SlamConfig) -> SlamConfig {
    let mut o = metapf::optim::presets::de_fastslam();
    o.g_max = 5;
    SlamConfig {
        optimizer: Some(Box::new(o)),
        ..c
    }
}

fn go(c: &SlamConfig) -> String {
    let log = truncated(&SimConfig::paper(), 3, 700);
    untimed(run(&Algorithm::FastSlam2, &log, c).unwrap())
}

#[test]
fn explicit_defaults_are_todays_filter_bit_for_bit() {
    let explicit = |c: SlamConfig| SlamConfig {
        optimizer_order: OptimizerOrder::BeforeMapUpdate,
        fitness_covariance: FitnessCovariance::R,
        resample: ResampleRule::Ess,
        estimate: ScoredEstimate::Weighted,
        search_box: SearchBox::Proposal,
        ..c
    };
    assert_eq!(go(&cfg(10, 1)), go(&explicit(cfg(10, 1))));
    assert_eq!(go(&de(cfg(10, 1))), go(&explicit(de(cfg(10, 1)))));
    // the names in a config file
    let c: SlamConfig = toml::from_str(
        "optimizer_order = \"after-map-update\"\nfitness_covariance = \"sf-prior\"\n\
         resample = \"always\"\nestimate = \"plain\"\nsearch_box = \"cloud\"",
    )
    .unwrap();
    assert_eq!(c.optimizer_order, OptimizerOrder::AfterMapUpdate);
    assert_eq!(c.fitness_covariance, FitnessCovariance::SfPrior);
    assert_eq!(c.resample, ResampleRule::Always);
    assert_eq!(c.estimate, ScoredEstimate::Plain);
    assert_eq!(c.search_box, SearchBox::Cloud);
}

#[test]
fn optimiser_switches_act_only_through_the_optimiser() {
    // Without an optimiser the order and the fitness covariance change
    // nothing; with one, each changes the run.
    let plain = go(&cfg(10, 2));
    let base = go(&de(cfg(10, 2)));
    for c in [
        SlamConfig {
            optimizer_order: OptimizerOrder::AfterMapUpdate,
            ..cfg(10, 2)
        },
        SlamConfig {
            fitness_covariance: FitnessCovariance::Sf,
            ..cfg(10, 2)
        },
        SlamConfig {
            fitness_covariance: FitnessCovariance::SfPrior,
            ..cfg(10, 2)
        },
        SlamConfig {
            search_box: SearchBox::Cloud,
            ..cfg(10, 2)
        },
    ] {
        assert_eq!(go(&c), plain);
        let with = go(&de(c));
        assert_ne!(with, base);
    }
}

#[test]
fn after_the_map_update_the_map_is_built_from_the_sampled_pose() {
    // With the optimiser after the map update, each particle's map is the
    // plain FastSLAM 2.0 map update at its sampled pose: at the first epoch
    // that re-observes a landmark the maps equal those of the filter without
    // an optimiser (same proposal streams), while the poses differ.
    let log = truncated(&SimConfig::paper(), 3, 700);
    let after = de(SlamConfig {
        optimizer_order: OptimizerOrder::AfterMapUpdate,
        ..cfg(10, 2)
    });
    let mut a = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &after).unwrap();
    let mut b = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg(10, 2)).unwrap();
    for e in &log.events {
        let ra = a.process(e).unwrap();
        b.process(e).unwrap();
        if ra.is_some_and(|r| r.reweighted) {
            let (pa, pb) = (a.particles().states(), b.particles().states());
            for (x, y) in pa.iter().zip(pb) {
                let (mut ma, mut mb) = (Vec::new(), Vec::new());
                x.map.for_each(|k, l| ma.push((k, l.mean, l.cov)));
                y.map.for_each(|k, l| mb.push((k, l.mean, l.cov)));
                assert_eq!(ma, mb);
            }
            assert!(pa.iter().zip(pb).any(|(x, y)| x.pose != y.pose));
            return;
        }
    }
    panic!("no epoch re-observed a landmark");
}

#[test]
fn resample_always_resamples_every_reobserving_epoch() {
    let log = truncated(&SimConfig::paper(), 4, 700);
    let c = SlamConfig {
        resample: ResampleRule::Always,
        ..cfg(10, 2)
    };
    let r = run(&Algorithm::FastSlam2, &log, &c).unwrap();
    let d = run(&Algorithm::FastSlam2, &log, &cfg(10, 2)).unwrap();
    assert_eq!(r.resamples, r.ess_before_resample.len());
    assert!(d.resamples < d.ess_before_resample.len());
}

#[test]
fn the_plain_mean_changes_the_estimate_and_not_the_filter() {
    let log = truncated(&SimConfig::paper(), 5, 700);
    let c = SlamConfig {
        estimate: ScoredEstimate::Plain,
        ..cfg(10, 2)
    };
    let mut a = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &c).unwrap();
    let mut b = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &cfg(10, 2)).unwrap();
    let mut differed = false;
    for e in &log.events {
        a.process(e).unwrap();
        b.process(e).unwrap();
        // the same particles and weights
        let (pa, pb) = (a.particles(), b.particles());
        assert_eq!(pa.log_weights(), pb.log_weights());
        assert!(
            pa.states()
                .iter()
                .zip(pb.states())
                .all(|(x, y)| x.pose == y.pose)
        );
        // the plain mean is the unweighted mean of the positions
        let n = pa.len() as f64;
        let mx = pa.states().iter().map(|p| p.pose.x).sum::<f64>() / n;
        assert!((a.pose_mean().x - mx).abs() < 1e-9);
        differed |= a.pose_mean() != b.pose_mean();
    }
    assert!(differed, "weights never unequal");
}
