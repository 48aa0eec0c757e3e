//! Error metrics: positioning error (eq. 22), RMSE, NEES, and the
//! nearest-neighbour alignment of an estimated map with the true one, and
//! ([`align`]) the rigid 2-D alignment of an estimated path to a GPS track.
//!
//! ```
//! use metapf::metrics::{positioning_error, rmse};
//! use nalgebra::Vector2;
//! let pe = positioning_error(&Vector2::new(3.0, 0.0), &Vector2::new(0.0, 4.0));
//! assert_eq!(pe, [3.0, 4.0, 5.0]);
//! assert_eq!(rmse([3.0, 4.0].into_iter()), (12.5f64).sqrt());
//! ```

pub mod align;
mod alignment;
mod ancestry;
mod error;
mod nees;

pub use alignment::{NearestMatch, match_nearest};
pub use ancestry::Ancestry;
pub use error::{positioning_error, rmse};
pub use nees::{nees, nees2, nees3};
