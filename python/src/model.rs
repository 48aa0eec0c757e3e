//! A vectorised Python state model for the generic filter, in the style of
//! `particles` (Chopin): the whole particle set is one `N × D` array, and
//! each step calls Python twice (`transition`, `log_likelihood`).
//!
//! The Python side (`metapf.Filter`) wraps the user's model in an adaptor
//! with `initial(n, seed)`, `transition(t, x, seed)` and
//! `log_likelihood(t, x, y)` returning float64 arrays; `seed` is the
//! step's key (`derive_key(seed, [PROPOSE, t])`), from which the adaptor
//! seeds numpy's generator, so a run depends on the filter seed alone.
//! Everything Python returns is checked here (shape, NaN, infinities)
//! before the filter sees it; a failed step leaves the filter as it was.

use crate::strategy::{Raised, keep, shape};
use metapf::model::{GenomeModel, Proposal, StateModel, WholeSet};
use metapf::rng::Rng;
use metapf::{Error, Result};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// The model: `D` state values per particle, observations as vectors.
pub struct PyModel {
    /// The adaptor object.
    pub adaptor: Py<PyAny>,
    /// State dimension `D`.
    pub d: usize,
    /// Where a Python exception of a per-particle call (the optimiser
    /// stage's objective) is kept.
    pub raised: Raised,
}

/// A Python failure as a metapf error; the exception itself is kept in
/// `raised` and raised again by the binding.
fn python_failed(raised: &Raised, what: &str, t: usize, e: PyErr) -> Error {
    let msg = format!("the model's {what} raised at step {t}: {e}");
    keep(raised, e);
    Error::input("model", msg)
}

impl PyModel {
    /// Calls `method(*args)` and reads back an array of `n` rows of
    /// `cols` values (`cols == 0`: a 1-D array of `n`).
    fn call_rows<'py>(
        &self,
        py: Python<'py>,
        method: &str,
        args: impl pyo3::call::PyCallArgs<'py>,
        t: usize,
        n: usize,
        cols: usize,
    ) -> Result<Vec<f64>> {
        let v = self
            .adaptor
            .call_method1(py, method, args)
            .map_err(|e| python_failed(&self.raised, method, t, e))?;
        let a: PyReadonlyArrayDyn<'_, f64> = v.extract(py).map_err(|_| {
            Error::input(
                "model",
                format!("{method} at step {t}: expected a float array"),
            )
        })?;
        let want: Vec<usize> = if cols == 0 { vec![n] } else { vec![n, cols] };
        if a.shape() != want.as_slice() {
            let of = if cols == 0 {
                String::new()
            } else {
                format!(" of dimension {cols}")
            };
            return Err(Error::input(
                "model",
                format!(
                    "{method} at step {t} returned shape {} for {n} particles{of} (expected {})",
                    shape(a.shape()),
                    shape(&want)
                ),
            ));
        }
        Ok(a.as_array().iter().copied().collect())
    }

    /// The states as an `N × D` array.
    fn array<'py>(&self, py: Python<'py>, xs: &[Vec<f64>]) -> Result<Bound<'py, PyAny>> {
        let flat: Vec<f64> = xs.iter().flatten().copied().collect();
        PyArray1::from_vec(py, flat)
            .reshape([xs.len(), self.d])
            .map(|a| a.into_any())
            .map_err(|e| Error::input("model", e.to_string()))
    }

    fn states(&self, flat: &[f64], what: &str, t: usize) -> Result<Vec<Vec<f64>>> {
        if let Some(i) = flat.iter().position(|v| !v.is_finite()) {
            return Err(Error::input(
                "model",
                format!(
                    "{what} at step {t} returned {} for particle {} (state value {})",
                    flat[i],
                    i / self.d,
                    i % self.d
                ),
            ));
        }
        Ok(flat.chunks_exact(self.d).map(<[f64]>::to_vec).collect())
    }

    /// `log p(y_t | x_t)` of every row; NaN and `+inf` are errors naming
    /// the particle (`-inf`, an impossible particle, is allowed).
    fn log_likelihoods(
        &self,
        py: Python<'_>,
        t: usize,
        xs: &[Vec<f64>],
        y: &[f64],
    ) -> Result<Vec<f64>> {
        let x = self.array(py, xs)?;
        let y = PyArray1::from_slice(py, y);
        let ll = self.call_rows(py, "log_likelihood", (t, x, y), t, xs.len(), 0)?;
        if let Some(i) = ll.iter().position(|v| v.is_nan() || *v == f64::INFINITY) {
            return Err(Error::input(
                "model",
                format!(
                    "log_likelihood at step {t} returned {} for particle {i}",
                    ll[i]
                ),
            ));
        }
        Ok(ll)
    }
}

impl StateModel for PyModel {
    type State = Vec<f64>;
    type Obs = Vec<f64>;

    // The per-particle methods serve the optimiser stage only (the filter
    // itself goes through `Vectorised::propose_set`); an exception there
    // is kept and the value is NaN, which the stage refuses by name.

    fn initial(&self, rng: &mut Rng) -> Vec<f64> {
        let seed = metapf::rand::RngExt::random::<u64>(rng);
        Python::attach(|py| {
            self.call_rows(py, "initial", (1usize, seed), 0, 1, self.d)
                .unwrap_or_else(|_| vec![f64::NAN; self.d])
        })
    }

    fn transition(&self, t: usize, prev: &Vec<f64>, rng: &mut Rng) -> Vec<f64> {
        let seed = metapf::rand::RngExt::random::<u64>(rng);
        Python::attach(|py| {
            self.array(py, std::slice::from_ref(prev))
                .and_then(|x| self.call_rows(py, "transition", (t, x, seed), t, 1, self.d))
                .unwrap_or_else(|_| vec![f64::NAN; self.d])
        })
    }

    fn log_likelihood(&self, t: usize, x: &Vec<f64>, y: &Vec<f64>) -> f64 {
        Python::attach(|py| {
            self.log_likelihoods(py, t, std::slice::from_ref(x), y)
                .map(|v| v[0])
                .unwrap_or(f64::NAN)
        })
    }
}

impl GenomeModel for PyModel {
    fn genome_dim(&self) -> usize {
        self.d
    }
    fn genome(&self, x: &Vec<f64>, out: &mut [f64]) {
        out.copy_from_slice(x);
    }
    fn set_genome(&self, x: &mut Vec<f64>, g: &[f64]) {
        x.copy_from_slice(g);
    }
}

/// The bootstrap proposal of a [`PyModel`], one Python call per step for
/// the whole set.
#[derive(Debug, Clone, Copy, Default)]
pub struct Vectorised;

impl Proposal<PyModel> for Vectorised {
    fn propose(
        &self,
        model: &PyModel,
        t: usize,
        prev: &Vec<f64>,
        _y: &Vec<f64>,
        rng: &mut Rng,
    ) -> (Vec<f64>, f64) {
        (model.transition(t, prev, rng), 0.0)
    }

    fn propose_set(
        &self,
        m: &PyModel,
        set: WholeSet<'_, PyModel>,
        states: &mut Vec<Vec<f64>>,
        lw: &mut Vec<f64>,
    ) -> Option<Result<()>> {
        let (t, n) = (set.t, set.n);
        Some(Python::attach(|py| {
            let (xs, base) = match set.prev {
                None => {
                    let flat = m.call_rows(py, "initial", (n, set.key), t, n, m.d)?;
                    (m.states(&flat, "initial", t)?, None)
                }
                Some((prev, prev_lw)) => {
                    let x = m.array(py, prev)?;
                    let flat = m.call_rows(py, "transition", (t, x, set.key), t, n, m.d)?;
                    (m.states(&flat, "transition", t)?, Some(prev_lw))
                }
            };
            let ll = m.log_likelihoods(py, t, &xs, set.y)?;
            let uniform = -(n as f64).ln();
            lw.clear();
            lw.extend(
                ll.iter()
                    .enumerate()
                    .map(|(i, &l)| base.map_or(uniform, |b| b[i]) + l),
            );
            *states = xs;
            Ok(())
        }))
    }
}
