//! Where a SLAM log comes from: the simulator of the paper's scenario and
//! the vehicle and sensor models. The estimators predict with the same
//! vehicle models and measure with the same sensor.
//!
//! | module | what |
//! |---|---|
//! | [`sim`] | the simulator: a vehicle steered around a waypoint loop, measured controls, range-bearing scans |
//! | [`vehicle`] | the [`vehicle::VehicleModel`] trait and the paper's bicycle model |
//! | [`ackermann`] | the Ackermann vehicle of the Victoria Park data set |
//! | [`sensor`] | the range-bearing sensor, its Jacobians and its inverse |

pub mod ackermann;
pub mod sensor;
pub mod sim;
pub mod vehicle;
