//! SLAM: the vehicle/sensor simulator, FastSLAM 2.0 (flagship), FastSLAM 1.0,
//! EKF-SLAM and the full-SLAM smoother.
//!
//! The modules, grouped by role. A log ([`log::SlamLog`]) comes from the
//! simulator or a recorded data set; [`run::run`] hands it to one estimator
//! with a [`config::SlamConfig`] and measures the result.
//!
//! | group | modules | what |
//! |---|---|---|
//! | run and settings | [`run`], [`config`], [`readings`] | run one estimator on one log; which estimator and its settings; the paper's readings as switches |
//! | data | [`log`] | the time-ordered controls, observations and ground truth every estimator consumes |
//! | [`simulation`] | [`simulation::sim`], [`simulation::vehicle`], [`simulation::ackermann`], [`simulation::sensor`] | the simulator and the vehicle and sensor models (the estimators predict and measure with the same models) |
//! | [`maps`] | [`maps::map`], [`maps::store`], [`maps::bound`] | the true map (landmarks, waypoints, map files) and the landmark maps the estimators carry (per-particle storage and its search bounds) |
//! | association | [`association`] | which landmark each measurement comes from (known, or nearest neighbour) |
//! | [`estimators`] | [`estimators::fastslam`], [`estimators::ekf`], [`estimators::smoother`], [`estimators::spd`] | FastSLAM 1.0/2.0, EKF-SLAM, the batch and causal smoothers; covariance health checks |

pub mod association;
pub mod config;
pub mod estimators;
pub mod log;
pub mod maps;
pub mod readings;
pub mod run;
pub mod simulation;
