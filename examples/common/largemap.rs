//! A large-map scenario: `N` landmarks at a fixed density along a long
//! straight corridor, so the number of landmarks in view stays the same
//! whatever `N` (for the landmark-storage benchmark of issue 6).
//!
//! The landmarks stand in two rows at `y = ±offset`, one pair every
//! `spacing` metres along `x`, in id order; all but the last `ahead` metres
//! of the corridor lie behind the origin (as if mapped earlier), so a
//! vehicle starting at the origin heading `+x` and driving `drive` metres
//! sees only the pairs ahead of it. [`Corridor::prior_map`] builds the map a
//! filter would hold after the earlier pass.
//!
//! A fixture, not library API: the `largemap` example, the store and
//! association benches and `tests/fastslam.rs` include this file by path
//! (`#[path = ...] mod largemap;`).

#![allow(dead_code)] // each includer uses part of it

use metapf::nalgebra::{Matrix2, Vector2};
use metapf::slam::maps::map::Map;
use metapf::slam::maps::store::{Landmark, LandmarkStore};
use metapf::{Error, Result};

/// The corridor scenario's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corridor {
    /// Number of landmarks `N` (even: pairs).
    pub landmarks: usize,
    /// Distance between pairs along `x` (m).
    pub spacing: f64,
    /// Half-width of the corridor: rows at `y = ±offset` (m).
    pub offset: f64,
    /// Length of corridor ahead of the origin (m).
    pub ahead: f64,
    /// Distance the vehicle drives (m): its only waypoint is `(drive, 0)`.
    pub drive: f64,
}

impl Corridor {
    /// `n` landmarks, a pair every 10 m, rows 5 m either side, 60 m ahead,
    /// a 20 m drive: with a 30 m sensor about six landmarks are in view at
    /// every scan. Errors when `n < 2` or odd.
    pub fn new(n: usize) -> Result<Self> {
        let c = Corridor {
            landmarks: n,
            spacing: 10.0,
            offset: 5.0,
            ahead: 60.0,
            drive: 20.0,
        };
        c.validate()?;
        Ok(c)
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        if self.landmarks < 2 || !self.landmarks.is_multiple_of(2) {
            return Err(Error::config(
                "landmarks",
                format!("an even number >= 2, got {}", self.landmarks),
            ));
        }
        for (f, v) in [
            ("spacing", self.spacing),
            ("offset", self.offset),
            ("ahead", self.ahead),
            ("drive", self.drive),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(f, format!("must be finite and > 0, got {v}")));
            }
        }
        Ok(())
    }

    /// The landmarks (id order = order along the corridor) and the single
    /// waypoint.
    pub fn map(&self) -> Result<Map> {
        self.validate()?;
        let pairs = self.landmarks / 2;
        let ahead = (self.ahead / self.spacing).ceil() as usize;
        let lms = (0..self.landmarks)
            .map(|k| {
                let p = (k / 2) as f64 - pairs as f64 + ahead as f64;
                let side = if k % 2 == 0 { 1.0 } else { -1.0 };
                Vector2::new(p * self.spacing, side * self.offset)
            })
            .collect();
        Map::new(lms, vec![Vector2::new(self.drive, 0.0)])
    }

    /// Every landmark of `map` at its true position with covariance
    /// `variance · I`, keyed by id: the map of a filter that has driven the
    /// corridor before.
    pub fn prior_map<S: LandmarkStore>(&self, map: &Map, variance: f64) -> S {
        let mut s = S::default();
        for (k, lm) in map.landmarks.iter().enumerate() {
            s.insert(k, Landmark::new(*lm, Matrix2::identity() * variance, 0));
        }
        s
    }
}
