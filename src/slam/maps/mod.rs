//! Maps: the true one a log is simulated from and measured against, and
//! the landmark maps the estimators carry.
//!
//! | module | what |
//! |---|---|
//! | [`map`] | the true map: point landmarks and waypoints, from `.mat` or CSV files or built in |
//! | [`store`] | per-particle landmark storage: a copy-on-write radix tree or a flat vector |
//! | [`bound`] | a conservative summary of a group of landmarks, so that a search skips groups that hold nothing it looks for |

pub mod bound;
pub mod map;
pub mod store;
