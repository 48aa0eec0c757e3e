//! The SLAM estimators: each runs on a [`SlamLog`](crate::slam::log::SlamLog)
//! (usually through [`run::run`](crate::slam::run::run)).
//!
//! | module | what |
//! |---|---|
//! | [`fastslam`] | FastSLAM 2.0 (the flagship) and 1.0: the Rao-Blackwellised particle filter, with the optional optimiser stage |
//! | [`ekf`] | EKF-SLAM: one extended Kalman filter over the pose and every landmark |
//! | [`smoother`] | the full-SLAM batch smoother (the hindsight floor) and its causal variant |
//! | [`spd`] | covariance health: the symmetric-positive-definite checks FastSLAM and EKF-SLAM run |

pub mod ekf;
pub mod fastslam;
pub mod smoother;
pub mod spd;
