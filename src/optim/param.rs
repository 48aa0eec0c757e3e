//! Control parameters (`F`, `CR`, …) given as a fixed value or as a pool
//! drawn from per mutant vector (the paper's `F1`, `F2`, `CR1`, `CR2`).

use crate::error::{Error, Result};
use crate::rng::Rng;
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A control parameter: one fixed value, or a pool from which a value is
/// drawn uniformly at random for each mutant vector (section IV.B: "for each
/// mutant vector, the scaling factors are randomly chosen from a predefined
/// range of values").
///
/// In a config file a number is a fixed value and a list is a pool:
/// `f = 0.4` or `f = [0.1, 0.2, 0.3, 0.4, 0.5]`.
///
/// ```
/// use metapf::optim::Param;
/// let p: Param = serde_json::from_str("[0.8, 0.9]").unwrap();
/// assert_eq!(p, Param::Pool(vec![0.8, 0.9]));
/// assert_eq!(serde_json::from_str::<Param>("0.4").unwrap(), Param::Fixed(0.4));
/// assert!(p.validate("cr", 0.0, 1.0).is_ok());
/// assert!(Param::Pool(vec![]).validate("cr", 0.0, 1.0).is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum Param {
    /// Always this value (no random draw).
    Fixed(f64),
    /// A value drawn uniformly from the pool for each mutant vector.
    Pool(Vec<f64>),
}

impl Param {
    /// The paper's `F1 = {0.1, 0.2, 0.3, 0.4, 0.5}` (strategies 18a, 18b).
    pub fn f1() -> Self {
        Param::Pool(vec![0.1, 0.2, 0.3, 0.4, 0.5])
    }
    /// The paper's `F2 = {0.3, 0.4, 0.5, 0.6, 0.7}` (strategy 18c).
    pub fn f2() -> Self {
        Param::Pool(vec![0.3, 0.4, 0.5, 0.6, 0.7])
    }
    /// The paper's `CR1 = {0.8, 0.85, 0.9, 0.95, 1.0}` (strategies 18a, 18b).
    pub fn cr1() -> Self {
        Param::Pool(vec![0.8, 0.85, 0.9, 0.95, 1.0])
    }
    /// The paper's `CR2 = {0.4, 0.5, 0.6, 0.7, 0.8}` (strategy 18c).
    pub fn cr2() -> Self {
        Param::Pool(vec![0.4, 0.5, 0.6, 0.7, 0.8])
    }

    /// One value: the fixed one, or a uniform draw from the pool. A fixed
    /// value consumes no random number.
    #[inline]
    pub fn draw(&self, rng: &mut Rng) -> f64 {
        match self {
            Param::Fixed(v) => *v,
            Param::Pool(p) if p.len() == 1 => p[0],
            Param::Pool(p) => p[crate::optim::search::below(rng, p.len())],
        }
    }

    /// The values this parameter can take.
    pub fn values(&self) -> &[f64] {
        match self {
            Param::Fixed(v) => std::slice::from_ref(v),
            Param::Pool(p) => p,
        }
    }

    /// Checks that the pool is not empty and that every value is finite and
    /// in `[lo, hi]`; errors name `field` (and the pool index).
    pub fn validate(&self, field: &str, lo: f64, hi: f64) -> Result<()> {
        if let Param::Pool(p) = self
            && p.is_empty()
        {
            return Err(Error::config(
                field,
                "empty pool: give a value or a non-empty list of values",
            ));
        }
        for (k, &v) in self.values().iter().enumerate() {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                let name = match self {
                    Param::Fixed(_) => field.to_string(),
                    Param::Pool(_) => format!("{field}[{k}]"),
                };
                return Err(Error::config(
                    name,
                    format!("must be in [{lo}, {hi}], got {v}"),
                ));
            }
        }
        Ok(())
    }
}

impl From<f64> for Param {
    fn from(v: f64) -> Self {
        Param::Fixed(v)
    }
}

impl From<Vec<f64>> for Param {
    fn from(v: Vec<f64>) -> Self {
        Param::Pool(v)
    }
}

impl Serialize for Param {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Param::Fixed(v) => s.serialize_f64(*v),
            Param::Pool(p) => p.serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Param {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Param;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (fixed value) or a list of numbers (a pool)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Param, E> {
                Ok(Param::Fixed(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> std::result::Result<Param, E> {
                Ok(Param::Fixed(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> std::result::Result<Param, E> {
                Ok(Param::Fixed(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Param, A::Error> {
                let mut p = Vec::with_capacity(seq.size_hint().unwrap_or(5));
                while let Some(v) = seq.next_element::<f64>()? {
                    p.push(v);
                }
                Ok(Param::Pool(p))
            }
        }
        d.deserialize_any(V)
    }
}
