//! SLAM: the vehicle/sensor simulator, FastSLAM 2.0 (flagship), FastSLAM 1.0
//! and EKF-SLAM.

pub mod ackermann;
pub mod ekf;
pub mod log;
pub mod map;
pub mod sensor;
pub mod sim;
pub mod smoother;
pub mod spd;
pub mod vehicle;

pub mod association;
pub mod bound;
pub mod config;
pub mod fastslam;
pub mod largemap;
pub mod readings;
pub mod run;
pub mod store;
