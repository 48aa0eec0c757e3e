//! A Python mutation strategy for metapf's DE: one call per generation with
//! every target's indices and `F` ([`MutationStrategy::by_generation`]).
//!
//! The Python side (`metapf.Strategy`) wraps the user's function as
//! `call(genomes, objectives, best, targets, r, f, seed)` returning an
//! `m × D` float64 array, mutant `q` for `targets[q]`. A raised exception or
//! a result of the wrong shape is kept (the first one) and the mutant is
//! the target itself, so the search moves nothing more; the binding raises
//! the kept error once the run returns.

use metapf::optim::algorithms::de::strategy::{
    GenerationContext, MutationContext, MutationStrategy,
};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex};

/// The first error a Python callback raised during a run.
pub type Raised = Arc<Mutex<Option<PyErr>>>;

/// Keeps `e` unless an earlier error is kept.
pub fn keep(raised: &Raised, e: PyErr) {
    let mut r = raised.lock().unwrap_or_else(|p| p.into_inner());
    if r.is_none() {
        *r = Some(e);
    }
}

/// Whether an error is kept.
pub fn failed(raised: &Raised) -> bool {
    raised.lock().unwrap_or_else(|p| p.into_inner()).is_some()
}

/// Takes the kept error.
pub fn take(raised: &Raised) -> Option<PyErr> {
    raised.lock().unwrap_or_else(|p| p.into_inner()).take()
}

/// `type = "python"`: made in Python only. In a config it is
/// `{"type": "python", "vectors": k, "label": …, "slot": s}`, where `slot`
/// names the `s`-th `metapf.Strategy` object handed to the binding with
/// the config ([`parse_with`]).
#[derive(Serialize, Deserialize)]
#[serde(from = "Spec")]
pub struct PyStrategy {
    /// Random vectors `x_r1 … x_rk` the engine draws for each target.
    pub vectors: usize,
    /// Display name.
    pub label: String,
    /// Which of the binding's Python strategies this is.
    pub slot: Option<usize>,
    /// `call(genomes, objectives, best, targets, r, f, seed)`.
    #[serde(skip)]
    pub call: Option<Py<PyAny>>,
    /// The first error of the run.
    #[serde(skip)]
    pub raised: Raised,
}

/// A [`PyStrategy`] as a config holds it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    vectors: usize,
    label: String,
    slot: Option<usize>,
}

/// The Python strategies of the config being read, by slot, and the error
/// slots handed out for them (see [`parse_with`]).
static PENDING: Mutex<Vec<(Py<PyAny>, Raised)>> = Mutex::new(Vec::new());

impl From<Spec> for PyStrategy {
    fn from(s: Spec) -> Self {
        let pending = PENDING.lock().unwrap_or_else(|p| p.into_inner());
        let found = s.slot.and_then(|k| pending.get(k));
        Self {
            vectors: s.vectors,
            label: s.label,
            slot: s.slot,
            call: found.map(|(c, _)| Python::attach(|py| c.clone_ref(py))),
            raised: found.map(|(_, r)| r.clone()).unwrap_or_default(),
        }
    }
}

/// Runs `parse` (which reads an optimiser config) with `strategies`
/// available to the `python` strategies in it; returns its result and one
/// error slot per strategy (shared by every copy the run makes).
pub fn parse_with<T>(strategies: Vec<Py<PyAny>>, parse: impl FnOnce() -> T) -> (T, Vec<Raised>) {
    let raised: Vec<Raised> = strategies.iter().map(|_| Raised::default()).collect();
    let mut pending = PENDING.lock().unwrap_or_else(|p| p.into_inner());
    *pending = strategies.into_iter().zip(raised.iter().cloned()).collect();
    drop(pending);
    let out = parse();
    PENDING.lock().unwrap_or_else(|p| p.into_inner()).clear();
    (out, raised)
}

impl std::fmt::Debug for PyStrategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PyStrategy")
            .field("vectors", &self.vectors)
            .field("label", &self.label)
            .finish()
    }
}

impl Clone for PyStrategy {
    fn clone(&self) -> Self {
        Self {
            vectors: self.vectors,
            label: self.label.clone(),
            slot: self.slot,
            call: self
                .call
                .as_ref()
                .map(|c| Python::attach(|py| c.clone_ref(py))),
            raised: self.raised.clone(),
        }
    }
}

/// What one call hands Python.
struct Call<'a> {
    genomes: &'a [f64],
    objectives: &'a [f64],
    d: usize,
    best: usize,
    targets: &'a [usize],
    r: Vec<usize>,
    f: &'a [f64],
    seed: u64,
}

impl PyStrategy {
    /// Calls Python; on any failure keeps the error and returns `None`.
    fn run(&self, c: Call<'_>, out: &mut [f64]) -> Option<()> {
        if failed(&self.raised) {
            return None;
        }
        let call = self.call.as_ref()?;
        let (m, d, k) = (c.targets.len(), c.d, self.vectors);
        let res = Python::attach(|py| -> PyResult<()> {
            let np = c.objectives.len();
            let genomes = PyArray1::from_slice(py, &c.genomes[..np * d]).reshape([np, d])?;
            let objectives = PyArray1::from_slice(py, c.objectives);
            let targets = PyArray1::from_slice(py, c.targets);
            let r = PyArray1::from_vec(py, c.r).reshape([m, k])?;
            let f = PyArray1::from_slice(py, c.f);
            let v = call.call1(py, (genomes, objectives, c.best, targets, r, f, c.seed))?;
            let a: PyReadonlyArrayDyn<'_, f64> = v.extract(py).map_err(|_| {
                PyValueError::new_err(format!(
                    "strategy `{}`: expected a float array of mutants",
                    self.label
                ))
            })?;
            if a.shape() != [m, d] {
                return Err(PyValueError::new_err(format!(
                    "strategy `{}`: returned shape {} for {m} targets of dimension {d} (expected ({m}, {d}))",
                    self.label,
                    shape(a.shape())
                )));
            }
            out.copy_from_slice(a.as_slice()?);
            Ok(())
        });
        res.map_err(|e| keep(&self.raised, e)).ok()
    }

    /// Random-vector slots of target `q` without the skipped ones.
    fn slots(&self, r: &[usize]) -> Vec<usize> {
        r[..self.vectors].to_vec()
    }
}

#[typetag::serde(name = "python")]
impl MutationStrategy for PyStrategy {
    fn name(&self) -> String {
        self.label.clone()
    }

    fn vectors(&self) -> usize {
        self.vectors
    }

    fn by_generation(&self) -> bool {
        true
    }

    fn validate(&self) -> metapf::Result<()> {
        if self.call.is_none() {
            return Err(metapf::Error::config(
                "type",
                "a `python` strategy is made in Python (metapf.Strategy), not read from a file",
            ));
        }
        Ok(())
    }

    fn mutate(&self, ctx: &mut MutationContext<'_>, out: &mut [f64]) {
        let seed = metapf::rand::RngExt::random::<u64>(ctx.rng);
        let c = Call {
            genomes: ctx.genomes,
            objectives: ctx.objectives,
            d: ctx.d,
            best: ctx.best,
            targets: &[ctx.target],
            r: self.slots(ctx.r),
            f: &[ctx.f],
            seed,
        };
        if self.run(c, out).is_none() {
            out.copy_from_slice(ctx.x_i());
        }
    }

    fn mutate_generation(&self, ctx: &mut GenerationContext<'_>, out: &mut [f64]) {
        let seed = metapf::rand::RngExt::random::<u64>(ctx.rng);
        let w = ctx.width;
        let r = (0..ctx.targets.len())
            .flat_map(|q| self.slots(&ctx.r[q * w..q * w + w]))
            .collect();
        let c = Call {
            genomes: ctx.genomes,
            objectives: ctx.objectives,
            d: ctx.d,
            best: ctx.best,
            targets: ctx.targets,
            r,
            f: ctx.f,
            seed,
        };
        if self.run(c, out).is_none() {
            let d = ctx.d;
            for (q, &i) in ctx.targets.iter().enumerate() {
                out[q * d..q * d + d].copy_from_slice(&ctx.genomes[i * d..i * d + d]);
            }
        }
    }
}

/// A shape as Python writes it: `(3,)`, `(2, 4)`.
pub fn shape(s: &[usize]) -> String {
    match s {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            s.iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
