//! `metapf._metapf`: the Rust half of the Python package `metapf`.
//!
//! Every function takes and returns plain values or JSON text; the Python
//! half (`python/pysrc/metapf/__init__.py`) turns those into numpy arrays
//! and dicts. JSON carries every `f64` exactly (serde_json writes the
//! shortest text that reads back to the same bits, and Python's `float`
//! reads it correctly rounded), so a result seen from Python is the Rust
//! result to the bit. The interpreter is released while Rust runs (and
//! entered again only to call a Python objective).

use metapf::filter::FilterBuilder;
use metapf::model::library::{BearingsOnly, LinearGaussian, Ungm};
use metapf::optim::objective::{Ackley, Objective, Rastrigin, Rosenbrock, Sphere};
use metapf::optim::{WeightOptimizer, config, minimize as rust_minimize, presets};

use metapf::rng::{purpose, stream};
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::log::SlamLog;
use metapf::slam::maps::map::Map;
use metapf::slam::run::run;
use metapf::slam::simulation::sim::{SimConfig, simulate as rust_simulate};
mod asktell;
mod model;
mod strategy;

use asktell::AskTell;
use metapf::filter::ParticleFilter;
use model::{PyModel, Vectorised};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use strategy::{Raised, parse_with, take};

/// The error slots of a run's Python callbacks (strategies, models): the
/// first exception one of them raised is raised again when the run
/// returns, whatever Rust made of the run.
#[derive(Default)]
struct Kept(Vec<Raised>);

impl Kept {
    /// The run's result, or the first kept Python exception.
    fn finish<T>(&self, r: metapf::Result<T>) -> PyResult<T> {
        for k in &self.0 {
            if let Some(e) = take(k) {
                return Err(e);
            }
        }
        r.map_err(err)
    }
}

/// A metapf error as Python's `ValueError`, its message unchanged (it
/// names the field, file or value).
fn err(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn to_json<T: metapf::serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// A SLAM log (simulated or recorded), held by Rust.
#[pyclass(module = "metapf._metapf", frozen)]
struct Log {
    inner: Arc<SlamLog>,
}

#[pymethods]
impl Log {
    /// Control steps in the log.
    #[getter]
    fn control_steps(&self) -> usize {
        self.inner.control_steps()
    }

    /// Observation epochs (scans) in the log.
    #[getter]
    fn observation_epochs(&self) -> usize {
        self.inner.observation_epochs()
    }

    /// `{"truth": [[x, y, heading or null], …], "landmarks": [[x, y], …] or
    /// null, "initial_pose": [x, y, φ]}` as JSON.
    fn summary_json(&self) -> PyResult<String> {
        let truth: Vec<Value> = self
            .inner
            .truth
            .iter()
            .map(|f| json!([f.xy[0], f.xy[1], f.heading]))
            .collect();
        let landmarks = self
            .inner
            .landmarks
            .as_ref()
            .map(|l| l.iter().map(|p| [p[0], p[1]]).collect::<Vec<_>>());
        let p = self.inner.initial_pose;
        to_json(&json!({
            "truth": truth,
            "landmarks": landmarks,
            "initial_pose": [p[0], p[1], p[2]],
        }))
    }
}

/// Merges the JSON object `overrides` into the JSON form of `base`.
fn merged<T: metapf::serde::Serialize + metapf::serde::de::DeserializeOwned>(
    base: &T,
    overrides: &str,
    what: &str,
) -> PyResult<T> {
    let mut v = serde_json::to_value(base).map_err(err)?;
    let o: Value = serde_json::from_str(overrides).map_err(|e| err(format!("{what}: {e}")))?;
    match (v.as_object_mut(), o) {
        (Some(t), Value::Object(o)) => {
            for (k, x) in o {
                if !t.contains_key(&k) {
                    return Err(err(format!("{what}: unknown field `{k}`")));
                }
                t.insert(k, x);
            }
        }
        (_, Value::Null) => {}
        _ => return Err(err(format!("{what}: expected a dict of fields"))),
    }
    serde_json::from_value(v).map_err(|e| err(format!("{what}: {e}")))
}

/// Simulates a log on `map` (a `.mat` or `_landmarks.csv` file; `None`: the
/// built-in map) with simulator preset `preset` and the fields of the JSON
/// object `overrides`, from data seed `seed`.
#[pyfunction]
#[pyo3(signature = (map=None, preset="paper", overrides="{}", seed=0))]
fn simulate(
    py: Python<'_>,
    map: Option<PathBuf>,
    preset: &str,
    overrides: &str,
    seed: u64,
) -> PyResult<Log> {
    let sim: SimConfig = merged(&SimConfig::preset(preset).map_err(err)?, overrides, "sim")?;
    let map = match map {
        Some(p) => Map::load(&p).map_err(err)?,
        None => Map::builtin(),
    };
    let log = py.detach(|| rust_simulate(&map, &sim, seed)).map_err(err)?;
    Ok(Log {
        inner: Arc::new(log),
    })
}

/// Runs `algorithm` (`fastslam1`, `fastslam2`, `ekf-slam`, `smoother`,
/// `causal-smoother`) on `log` with the SLAM config `config` (JSON, the
/// fields of `metapf::slam::config::SlamConfig`); with `stage`, a Python
/// ask/tell optimiser factory run for `stage_generations` rounds is the
/// optimiser stage. Returns the run's result as JSON.
#[pyfunction]
#[pyo3(signature = (log, algorithm="fastslam2", config="{}", stage=None, stage_generations=5, stage_label="ask/tell", strategies=Vec::new()))]
#[allow(clippy::too_many_arguments)]
fn run_slam(
    py: Python<'_>,
    log: &Log,
    algorithm: &str,
    config: &str,
    stage: Option<Py<PyAny>>,
    stage_generations: usize,
    stage_label: &str,
    strategies: Vec<Py<PyAny>>,
) -> PyResult<String> {
    let alg: Algorithm = serde_json::from_value(Value::String(algorithm.into()))
        .map_err(|e| err(format!("algorithm: {e}")))?;
    let (cfg, raised) = parse_with(strategies, || {
        merged(&SlamConfig::default(), config, "config")
    });
    let mut cfg: SlamConfig = cfg?;
    if let Some(f) = stage {
        cfg.optimizer = Some(ask_tell(f, stage_generations, stage_label)?);
    }
    let log = log.inner.clone();
    let res = py.detach(|| run(&alg, &log, &cfg));
    to_json(&Kept(raised).finish(res)?)
}

/// The optimiser stage of a filter: a Python ask/tell factory, else an
/// optimiser spec (as for [`optimizer_json`]) with its Python strategies,
/// else none; with the error slots of its Python strategies.
fn stage_of(
    stage: Option<Py<PyAny>>,
    generations: usize,
    label: &str,
    optimizer: Option<&str>,
    strategies: Vec<Py<PyAny>>,
) -> PyResult<(Option<Box<dyn WeightOptimizer>>, Kept)> {
    match (stage, optimizer) {
        (Some(f), _) => Ok((Some(ask_tell(f, generations, label)?), Kept::default())),
        (None, Some(o)) => {
            let (o, k) = parse_optimizer(o, strategies)?;
            Ok((Some(o), k))
        }
        (None, None) => Ok((None, Kept::default())),
    }
}

fn ask_tell(
    factory: Py<PyAny>,
    generations: usize,
    label: &str,
) -> PyResult<Box<dyn WeightOptimizer>> {
    let o = AskTell {
        generations,
        label: label.to_string(),
        factory: Some(factory),
    };
    o.validate().map_err(err)?;
    Ok(Box::new(o))
}

/// An optimiser from a preset name (`de-fastslam`, `mde-fastslam2`, `pso`,
/// `ga`, `de-mc`, `none`, or a type tag), TOML text or JSON text, checked,
/// as JSON (what a `config["optimizer"]` holds).
#[pyfunction]
#[pyo3(signature = (spec, strategies=Vec::new()))]
fn optimizer_json(spec: &str, strategies: Vec<Py<PyAny>>) -> PyResult<String> {
    let (o, _) = parse_optimizer(spec, strategies)?;
    config::to_json_string(o.as_ref()).map_err(err)
}

/// A preset name, or a table (JSON or TOML text) read as paper-repro reads
/// an optimiser table: a `type` with its fields, or a `preset` plus fields
/// overriding it; unknown fields are refused. `strategies`: the Python
/// mutation strategies its `python` strategies name by slot.
fn parse_optimizer(
    spec: &str,
    strategies: Vec<Py<PyAny>>,
) -> PyResult<(Box<dyn WeightOptimizer>, Kept)> {
    let (o, raised) = parse_with(strategies, || read_optimizer(spec));
    Ok((o?, Kept(raised)))
}

fn read_optimizer(spec: &str) -> PyResult<Box<dyn WeightOptimizer>> {
    let t = spec.trim_start();
    let table: Option<toml::Table> = if t.starts_with('{') {
        let v: Value = serde_json::from_str(spec).map_err(|e| err(format!("optimizer: {e}")))?;
        Some(toml::Table::try_from(v).map_err(|e| err(format!("optimizer: {e}")))?)
    } else if spec.contains('=') {
        Some(toml::from_str(spec).map_err(|e| err(format!("optimizer: {e}")))?)
    } else {
        None
    };
    let o = match table {
        Some(t) => ::paper_repro::config::parse_optimizer(t, "optimizer"),
        None => presets::by_name(spec),
    }
    .map_err(err)?;
    o.validate().map_err(err)?;
    Ok(o)
}

/// Minimises `objective` (a name of metapf's classic functions, or a
/// Python callable taking a list of floats and returning a float) over the
/// box `bounds` (JSON `[[lo, hi], …]`) with `optimizer` (as for
/// [`optimizer_json`]), from `seed`, for at most `budget` evaluations:
/// [`metapf::optim::minimize`]. With `batch`, the callable takes an
/// `n × D` float64 array of genomes and returns `n` values, one call per
/// generation ([`metapf::optim::minimize_batch`]). Returns `{"x", "value",
/// "evaluations", "generations", "trace", "strategy", "selected_at"}` as
/// JSON. An exception in the objective (or a Python strategy) ends the
/// search and is raised again here.
#[pyfunction]
#[pyo3(signature = (objective, bounds, optimizer, seed, budget, batch=false, strategies=Vec::new()))]
#[allow(clippy::too_many_arguments)]
fn minimize(
    py: Python<'_>,
    objective: Bound<'_, PyAny>,
    bounds: &str,
    optimizer: &str,
    seed: u64,
    budget: usize,
    batch: bool,
    strategies: Vec<Py<PyAny>>,
) -> PyResult<String> {
    let bounds: Vec<(f64, f64)> =
        serde_json::from_str(bounds).map_err(|e| err(format!("bounds: {e}")))?;
    let (opt, kept) = parse_optimizer(optimizer, strategies)?;
    let m = if let Ok(name) = objective.extract::<String>() {
        let f: &(dyn Objective<f64> + Sync) = match name.as_str() {
            "sphere" => &Sphere,
            "rosenbrock" => &Rosenbrock,
            "rastrigin" => &Rastrigin,
            "ackley" => &Ackley,
            other => {
                return Err(err(format!(
                    "objective: unknown function `{other}` (sphere, rosenbrock, rastrigin, ackley, or a callable)"
                )));
            }
        };
        kept.finish(py.detach(|| rust_minimize(opt.as_ref(), f, &bounds, seed, budget)))?
    } else if batch {
        if !objective.is_callable() {
            return Err(err("objective: a batch objective must be a callable"));
        }
        let f: Py<PyAny> = objective.unbind();
        let raised = Raised::default();
        let call = |g: &[f64], d: usize, out: &mut [f64]| {
            if strategy::failed(&raised) {
                out.fill(f64::NAN);
                return;
            }
            let r = Python::attach(|py| -> PyResult<()> {
                let n = out.len();
                let x = PyArray1::from_slice(py, g).reshape([n, d])?;
                let v = f.call1(py, (x,))?;
                let a: PyReadonlyArrayDyn<'_, f64> = v.extract(py).map_err(|_| {
                    PyValueError::new_err("objective: expected a float array of values")
                })?;
                if a.shape() != [n] {
                    return Err(PyValueError::new_err(format!(
                        "objective: returned shape {} for {n} genomes (expected ({n},))",
                        strategy::shape(a.shape())
                    )));
                }
                for (o, v) in out.iter_mut().zip(a.as_array().iter()) {
                    *o = *v;
                }
                Ok(())
            });
            if let Err(e) = r {
                strategy::keep(&raised, e);
                out.fill(f64::NAN);
            }
        };
        let m =
            py.detach(|| metapf::optim::minimize_batch(opt.as_ref(), call, &bounds, seed, budget));
        Kept(vec![raised]).finish(Ok(()))?;
        kept.finish(m)?
    } else {
        if !objective.is_callable() {
            return Err(err("objective: neither a function name nor a callable"));
        }
        let f: Py<PyAny> = objective.unbind();
        let raised = Raised::default();
        let call = |x: &[f64]| -> f64 {
            if strategy::failed(&raised) {
                return f64::NAN;
            }
            Python::attach(|py| {
                match f
                    .call1(py, (x.to_vec(),))
                    .and_then(|v| v.extract::<f64>(py))
                {
                    Ok(v) => v,
                    Err(e) => {
                        strategy::keep(&raised, e);
                        f64::NAN
                    }
                }
            })
        };
        let m = py.detach(|| rust_minimize(opt.as_ref(), &call, &bounds, seed, budget));
        Kept(vec![raised]).finish(Ok(()))?;
        kept.finish(m)?
    };
    to_json(&json!({
        "x": m.x,
        "value": m.value,
        "evaluations": m.evaluations,
        "generations": m.generations,
        "trace": m.trace,
        "strategy": m.strategy,
        "selected_at": m.selected_at,
    }))
}

/// Simulates `steps` steps of a model of the library (`ungm`,
/// `linear-gaussian`, `bearings-only`, its defaults) from data seed `seed`
/// (the stream `stream(seed, [DATA])`, as the examples and the arena
/// draw): `{"xs": …, "ys": …}` as JSON.
#[pyfunction]
fn simulate_model(model: &str, steps: usize, seed: u64) -> PyResult<String> {
    let mut rng = stream(seed, &[purpose::DATA]);
    match model {
        "ungm" => {
            let (xs, ys) = Ungm::default().simulate(steps, &mut rng);
            to_json(&json!({"xs": xs, "ys": ys}))
        }
        "linear-gaussian" => {
            let (xs, ys) = LinearGaussian::default().simulate(steps, &mut rng);
            to_json(&json!({"xs": xs, "ys": ys}))
        }
        "bearings-only" => {
            let (xs, ys) = BearingsOnly::default().simulate(steps, &mut rng);
            let xs: Vec<[f64; 4]> = xs.iter().map(|x| [x[0], x[1], x[2], x[3]]).collect();
            to_json(&json!({"xs": xs, "ys": ys}))
        }
        other => Err(err(format!(
            "model: unknown `{other}` (ungm, linear-gaussian, bearings-only)"
        ))),
    }
}

/// The bootstrap filter of the model library on observations `ys` (JSON
/// list) with `particles` particles, filter seed `seed` and an optional
/// optimiser stage (as for [`optimizer_json`]): the filter mean after each
/// step (bearings-only: the mean position `[x, y]`) as JSON. `stage`: a
/// Python ask/tell factory as the stage instead (see [`run_slam`]).
#[pyfunction]
#[pyo3(signature = (model, ys, particles, seed, optimizer=None, stage=None, stage_generations=5, stage_label="ask/tell", strategies=Vec::new()))]
#[allow(clippy::too_many_arguments)]
fn bootstrap_filter(
    py: Python<'_>,
    model: &str,
    ys: &str,
    particles: usize,
    seed: u64,
    optimizer: Option<&str>,
    stage: Option<Py<PyAny>>,
    stage_generations: usize,
    stage_label: &str,
    strategies: Vec<Py<PyAny>>,
) -> PyResult<String> {
    let ys: Vec<f64> = serde_json::from_str(ys).map_err(|e| err(format!("ys: {e}")))?;
    let (opt, kept) = stage_of(stage, stage_generations, stage_label, optimizer, strategies)?;
    match model {
        "ungm" | "linear-gaussian" => {
            let means = py.detach(|| {
                if model == "ungm" {
                    scalar_means(Ungm::default(), &ys, particles, seed, opt)
                } else {
                    scalar_means(LinearGaussian::default(), &ys, particles, seed, opt)
                }
            });
            to_json(&kept.finish(means)?)
        }
        "bearings-only" => {
            let est = py
                .detach(|| ::arena::suite::filter::bearings_only_track(&ys, particles, seed, opt));
            to_json(&kept.finish(est)?)
        }
        other => Err(err(format!(
            "model: unknown `{other}` (ungm, linear-gaussian, bearings-only)"
        ))),
    }
}

/// The bootstrap filter of a scalar model on `ys`: the filter mean after
/// each step.
fn scalar_means<M>(
    model: M,
    ys: &[f64],
    particles: usize,
    seed: u64,
    opt: Option<Box<dyn WeightOptimizer>>,
) -> metapf::Result<Vec<f64>>
where
    M: metapf::model::GenomeModel<State = f64, Obs = f64> + 'static,
{
    let mut b = FilterBuilder::new(model).particles(particles).seed(seed);
    if let Some(o) = opt {
        b = b.optimizer(o);
    }
    Ok(b.build()?.run(ys, |x| *x)?.1)
}

/// The generic filter on a vectorised Python model (see [`model`]), step
/// by step: metapf's resampling, weights and optimiser stage around
/// Python's `initial`, `transition` and `log_likelihood` on all particles
/// at once.
#[pyclass(module = "metapf._metapf")]
struct Filter {
    inner: Mutex<ParticleFilter<PyModel, Vectorised>>,
    /// The weighted mean (before resampling) of the last step.
    mean: Arc<Mutex<Vec<f64>>>,
    /// The model's and the stage's Python error slots.
    kept: Kept,
    d: usize,
}

#[pymethods]
impl Filter {
    /// `adaptor`: the Python side's model adaptor; `d`: the state
    /// dimension; `optimizer`: an optimiser spec (as for
    /// [`optimizer_json`]) or `None`; `stage`: an ask/tell factory instead.
    #[new]
    #[pyo3(signature = (adaptor, d, particles, seed, resampler="systematic", ess_threshold=0.5, optimizer=None, weight_update=None, stage=None, stage_generations=5, stage_label="ask/tell", strategies=Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        adaptor: Py<PyAny>,
        d: usize,
        particles: usize,
        seed: u64,
        resampler: &str,
        ess_threshold: f64,
        optimizer: Option<&str>,
        weight_update: Option<&str>,
        stage: Option<Py<PyAny>>,
        stage_generations: usize,
        stage_label: &str,
        strategies: Vec<Py<PyAny>>,
    ) -> PyResult<Self> {
        if d == 0 {
            return Err(err("model: state dimension 0"));
        }
        let raised = Raised::default();
        let model = PyModel {
            adaptor,
            d,
            raised: raised.clone(),
        };
        let kind = serde_json::from_value(Value::String(resampler.into()))
            .map_err(|e| err(format!("resampler: {e}")))?;
        let mean = Arc::new(Mutex::new(vec![f64::NAN; d]));
        let mut b = FilterBuilder::new(model)
            .particles(particles)
            .seed(seed)
            .resampler(kind)
            .ess_threshold(ess_threshold)
            .proposal(Vectorised);
        let (opt, k) = stage_of(stage, stage_generations, stage_label, optimizer, strategies)?;
        if let Some(o) = opt {
            b = b.optimizer(o);
        }
        let mut kept = vec![raised];
        kept.extend(k.0);
        if let Some(w) = weight_update {
            let rule = serde_json::from_value(Value::String(w.into()))
                .map_err(|e| err(format!("weight_update: {e}")))?;
            b = b.weight_update(rule);
        }
        let mut inner = b.build().map_err(err)?;
        let sink = mean.clone();
        inner.observe(Box::new(
            move |_: &metapf::observe::StepReport, p: &metapf::particles::ParticleSet<Vec<f64>>| {
                let mut m = sink.lock().unwrap_or_else(|e| e.into_inner());
                for (j, v) in m.iter_mut().enumerate() {
                    *v = p.weighted_mean(|x| x[j]);
                }
            },
        ));
        Ok(Self {
            inner: Mutex::new(inner),
            mean,
            kept: Kept(kept),
            d,
        })
    }

    /// One step on observation `y`: `{"t", "ess", "resampled",
    /// "unique_ancestors", "log_likelihood_increment", "mean",
    /// "optimizer"}` as JSON. A failed step (the model raised, returned
    /// NaN or the wrong shape) raises and leaves the filter as it was
    /// before it.
    fn step(&self, py: Python<'_>, y: Vec<f64>) -> PyResult<String> {
        let mut f = self
            .inner
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the filter failed in another thread"))?;
        let filter: &mut ParticleFilter<PyModel, Vectorised> = &mut f;
        let r = py.detach(|| filter.step(&y));
        let r = self.kept.finish(r)?;
        let mean = self.mean.lock().unwrap_or_else(|e| e.into_inner()).clone();
        to_json(&json!({
            "t": r.t,
            "ess": r.ess,
            "resampled": r.resampled,
            "unique_ancestors": r.unique_ancestors,
            "log_likelihood_increment": r.log_likelihood_increment,
            "mean": mean,
            "optimizer": r.optimizer,
        }))
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> usize {
        self.inner.try_lock().map(|f| f.steps()).unwrap_or(0)
    }

    /// `log p̂(y_{0:t})` so far.
    #[getter]
    fn log_likelihood(&self) -> f64 {
        self.inner
            .try_lock()
            .map(|f| f.log_likelihood())
            .unwrap_or(f64::NAN)
    }

    /// The particles after the last step (row-major `N × D`) and their
    /// normalised log-weights, or `None` before the first step.
    fn particles(&self) -> Option<(Vec<f64>, Vec<f64>)> {
        let f = self.inner.try_lock().ok()?;
        let p = f.particles()?;
        let xs = p.states().iter().flatten().copied().collect();
        Some((xs, p.log_weights().to_vec()))
    }

    /// The state dimension.
    #[getter]
    fn dim(&self) -> usize {
        self.d
    }
}

/// Runs a paper-repro experiment (`config`: a built-in name or a TOML file)
/// into `out`, exactly as the `paper-repro` binary does; returns
/// `{"out", "jobs_run", "jobs_resumed", "elapsed_s"}` as JSON.
#[pyfunction(name = "paper_repro")]
#[pyo3(signature = (config, out, threads=None, runs=None, seed=None, map=None))]
fn run_paper_repro(
    py: Python<'_>,
    config: &str,
    out: PathBuf,
    threads: Option<usize>,
    runs: Option<usize>,
    seed: Option<u64>,
    map: Option<String>,
) -> PyResult<String> {
    let opts = ::paper_repro::RunOptions {
        config: ::paper_repro::config::ConfigSource::parse(config),
        overrides: ::paper_repro::record::Overrides {
            runs,
            seed,
            map,
            data: None,
        },
        out,
        threads,
        shard: None,
        quiet: true,
        resume: false,
    };
    let o = py.detach(|| ::paper_repro::run(&opts)).map_err(err)?;
    to_json(&json!({
        "out": o.out,
        "jobs_run": o.jobs_run,
        "jobs_resumed": o.jobs_resumed,
        "elapsed_s": o.elapsed_s,
    }))
}

/// Runs an arena comparison (`config`: `default` or a TOML file) into
/// `out`, as the `arena` binary does; COCO's logs (`coco_logs`) need the
/// arena program, `exe`. Returns the output directory.
#[pyfunction(name = "arena")]
#[pyo3(signature = (config, out, threads=None, exe=None))]
fn run_arena(
    py: Python<'_>,
    config: &str,
    out: PathBuf,
    threads: Option<usize>,
    exe: Option<PathBuf>,
) -> PyResult<String> {
    let opts = ::arena::run::Options {
        config: if config == "default" {
            ::arena::config::Source::Default
        } else {
            ::arena::config::Source::File(Path::new(config).to_path_buf())
        },
        out,
        threads,
        shard: None,
        quiet: true,
        resume: false,
        exe,
    };
    let o = py.detach(|| ::arena::run::run(&opts)).map_err(err)?;
    Ok(o.display().to_string())
}

/// The Rust half of the `metapf` package.
#[pymodule]
fn _metapf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Log>()?;
    m.add_class::<Filter>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(run_slam, m)?)?;
    m.add_function(wrap_pyfunction!(optimizer_json, m)?)?;
    m.add_function(wrap_pyfunction!(minimize, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_model, m)?)?;
    m.add_function(wrap_pyfunction!(bootstrap_filter, m)?)?;
    m.add_function(wrap_pyfunction!(run_paper_repro, m)?)?;
    m.add_function(wrap_pyfunction!(run_arena, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
