//! FastSLAM's builder, observers and per-epoch reports: the observers see
//! every observation epoch's report (the one `process` returns) with the
//! weighted particles before resampling, the builder builds the filter
//! `FastSlam::new` builds, and `run` keeps the optimiser's report of every
//! epoch.

mod slam_common;

use metapf::optim::algorithms::de::DeConfig;
use metapf::optim::{Termination, presets};
use metapf::particles::unique_count;
use metapf::slam::config::Algorithm;
use metapf::slam::config::SlamConfig;
use metapf::slam::estimators::fastslam::{FastSlam, FastSlamBuilder, History, StepReport};
use metapf::slam::maps::store::TreeStore;
use metapf::slam::run::run;
use metapf::slam::simulation::sim::SimConfig;
use slam_common::{cfg, truncated};
use std::sync::{Arc, Mutex};

fn de(g_max: usize) -> DeConfig {
    DeConfig {
        g_max,
        ..presets::de_fastslam()
    }
}

#[test]
fn observers_see_every_epoch_report_before_resampling() {
    let log = truncated(&SimConfig::paper(), 4, 1500);
    let mut f = FastSlamBuilder::new(&log)
        .particles(12)
        .seed(3)
        .optimizer(Box::new(de(4)))
        .build::<TreeStore>()
        .unwrap();
    let history = Arc::new(Mutex::new(History::default()));
    f.observe(Box::new(history.clone()));
    // a second observer: the ESS of the set it is shown
    let seen = Arc::new(Mutex::new(Vec::new()));
    let sink = seen.clone();
    f.observe(Box::new(
        move |r: &StepReport, p: &metapf::particles::ParticleSet<_>| {
            sink.lock().unwrap().push((r.t, p.ess()));
        },
    ));
    let (mut returned, mut resamplings) = (Vec::new(), 0);
    for e in &log.events {
        if let Some(r) = f.process(e).unwrap() {
            if r.resampled {
                resamplings += 1;
                assert_eq!(r.unique_ancestors, unique_count(f.ancestors(), 12));
            }
            returned.push(r);
        }
    }
    let steps = history.lock().unwrap().steps.clone();
    assert_eq!(steps, returned);
    assert_eq!(steps.len() as u32, f.epochs());
    assert!(resamplings > 0, "the check needs a resampling");
    let seen = seen.lock().unwrap();
    for (r, (t, ess)) in steps.iter().zip(seen.iter()) {
        assert_eq!(r.t, *t);
        if r.reweighted {
            // the observer's set is the weighted one, before resampling
            assert!((ess - r.ess).abs() <= 1e-9 * r.ess, "{ess} vs {}", r.ess);
            let o = r.optimizer.as_ref().expect("the optimiser ran");
            assert_eq!(o.evaluations, 12 * (10 + 4 * 10));
            assert_eq!(o.termination, [(Termination::MaxGenerations, 12)]);
        } else {
            assert!(r.optimizer.is_none() && !r.resampled);
            assert_eq!(r.log_likelihood_increment, 0.0);
        }
    }
}

#[test]
fn the_builder_mirrors_the_config() {
    let log = truncated(&SimConfig::paper(), 5, 800);
    let c = SlamConfig {
        optimizer: Some(Box::new(de(3))),
        ess_threshold: 0.5,
        ..cfg(8, 9)
    };
    let mut a = FastSlam::<TreeStore>::new(Algorithm::FastSlam2, &log, &c).unwrap();
    let mut b = FastSlamBuilder::new(&log)
        .particles(8)
        .seed(9)
        .ess_threshold(0.5)
        .optimizer(Box::new(de(3)))
        .build::<TreeStore>()
        .unwrap();
    for e in &log.events {
        assert_eq!(a.process(e).unwrap(), b.process(e).unwrap());
    }
    assert_eq!(a.pose_estimate(), b.pose_estimate());
    let err = FastSlamBuilder::new(&log)
        .algorithm(Algorithm::EkfSlam)
        .build::<TreeStore>()
        .unwrap_err();
    assert!(err.to_string().contains("algorithm"), "{err}");
}

#[test]
fn run_keeps_the_optimiser_report_of_every_epoch() {
    let log = truncated(&SimConfig::paper(), 6, 1500);
    let c = SlamConfig {
        optimizer: Some(Box::new(de(4))),
        ..cfg(10, 2)
    };
    let res = run(&Algorithm::FastSlam2, &log, &c).unwrap();
    // the same series, observed
    let mut f = FastSlamBuilder::new(&log)
        .config(c)
        .build::<TreeStore>()
        .unwrap();
    let history = Arc::new(Mutex::new(History::default()));
    f.observe(Box::new(history.clone()));
    for e in &log.events {
        f.process(e).unwrap();
    }
    let steps = history.lock().unwrap().steps.clone();
    assert_eq!(res.optimizer.len(), steps.len());
    assert_eq!(res.generations.len(), steps.len());
    for ((o, g), s) in res.optimizer.iter().zip(&res.generations).zip(&steps) {
        assert_eq!(*o, s.optimizer.clone().unwrap_or_default());
        assert_eq!(o.generations, *g);
    }
    let total: usize = res.optimizer.iter().map(|o| o.evaluations).sum();
    let ran = res.optimizer.iter().filter(|o| o.evaluations > 0).count();
    assert_eq!(total, ran * 10 * (10 + 4 * 10));
    assert_eq!(ran, res.ess_before_resample.len());
    // the plain filter: one empty report per epoch
    let plain = run(&Algorithm::FastSlam2, &log, &cfg(10, 2)).unwrap();
    assert_eq!(plain.optimizer.len(), plain.generations.len());
    assert!(plain.optimizer.iter().all(|o| o.evaluations == 0));
}
