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
use metapf::slam::log::SlamLog;
use metapf::slam::maps::map::Map;
use metapf::slam::run::{Algorithm, SlamConfig, run};
use metapf::slam::simulation::sim::{SimConfig, simulate as rust_simulate};
mod asktell;

use asktell::AskTell;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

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
/// fields of `metapf::slam::run::SlamConfig`); with `stage`, a Python
/// ask/tell optimiser factory run for `stage_generations` rounds is the
/// optimiser stage. Returns the run's result as JSON.
#[pyfunction]
#[pyo3(signature = (log, algorithm="fastslam2", config="{}", stage=None, stage_generations=5, stage_label="ask/tell"))]
fn run_slam(
    py: Python<'_>,
    log: &Log,
    algorithm: &str,
    config: &str,
    stage: Option<Py<PyAny>>,
    stage_generations: usize,
    stage_label: &str,
) -> PyResult<String> {
    let alg: Algorithm = serde_json::from_value(Value::String(algorithm.into()))
        .map_err(|e| err(format!("algorithm: {e}")))?;
    let mut cfg: SlamConfig = merged(&SlamConfig::default(), config, "config")?;
    if let Some(f) = stage {
        cfg.optimizer = Some(ask_tell(f, stage_generations, stage_label)?);
    }
    let log = log.inner.clone();
    let res = py.detach(|| run(&alg, &log, &cfg)).map_err(err)?;
    to_json(&res)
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
fn optimizer_json(spec: &str) -> PyResult<String> {
    let o = parse_optimizer(spec)?;
    config::to_json_string(o.as_ref()).map_err(err)
}

/// A preset name, or a table (JSON or TOML text) read as paper-repro reads
/// an optimiser table: a `type` with its fields, or a `preset` plus fields
/// overriding it; unknown fields are refused.
fn parse_optimizer(spec: &str) -> PyResult<Box<dyn WeightOptimizer>> {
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

/// The first error a Python objective raised, kept until the search ends.
type Raised = Mutex<Option<PyErr>>;

/// Minimises `objective` (a name of metapf's classic functions, or a
/// Python callable taking a list of floats and returning a float) over the
/// box `bounds` (JSON `[[lo, hi], …]`) with `optimizer` (as for
/// [`optimizer_json`]), from `seed`, for at most `budget` evaluations:
/// [`metapf::optim::minimize`]. Returns `{"x", "value", "evaluations",
/// "generations", "trace", "strategy", "selected_at"}` as JSON. An
/// exception in the objective ends the search and is raised again here.
#[pyfunction]
fn minimize(
    py: Python<'_>,
    objective: Bound<'_, PyAny>,
    bounds: &str,
    optimizer: &str,
    seed: u64,
    budget: usize,
) -> PyResult<String> {
    let bounds: Vec<(f64, f64)> =
        serde_json::from_str(bounds).map_err(|e| err(format!("bounds: {e}")))?;
    let opt = parse_optimizer(optimizer)?;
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
        py.detach(|| rust_minimize(opt.as_ref(), f, &bounds, seed, budget))
            .map_err(err)?
    } else {
        if !objective.is_callable() {
            return Err(err("objective: neither a function name nor a callable"));
        }
        let f: Py<PyAny> = objective.unbind();
        let raised: Raised = Mutex::new(None);
        let call = |x: &[f64]| -> f64 {
            Python::attach(|py| {
                let mut r = raised.lock().unwrap_or_else(|e| e.into_inner());
                if r.is_some() {
                    return f64::NAN;
                }
                match f
                    .call1(py, (x.to_vec(),))
                    .and_then(|v| v.extract::<f64>(py))
                {
                    Ok(v) => v,
                    Err(e) => {
                        *r = Some(e);
                        f64::NAN
                    }
                }
            })
        };
        let m = py.detach(|| rust_minimize(opt.as_ref(), &call, &bounds, seed, budget));
        if let Some(e) = raised.into_inner().unwrap_or_else(|e| e.into_inner()) {
            return Err(e);
        }
        m.map_err(err)?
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
#[pyo3(signature = (model, ys, particles, seed, optimizer=None, stage=None, stage_generations=5, stage_label="ask/tell"))]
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
) -> PyResult<String> {
    let ys: Vec<f64> = serde_json::from_str(ys).map_err(|e| err(format!("ys: {e}")))?;
    let opt = match stage {
        Some(f) => Some(ask_tell(f, stage_generations, stage_label)?),
        None => optimizer.map(parse_optimizer).transpose()?,
    };
    match model {
        "ungm" | "linear-gaussian" => {
            let means = py
                .detach(|| {
                    if model == "ungm" {
                        scalar_means(Ungm::default(), &ys, particles, seed, opt)
                    } else {
                        scalar_means(LinearGaussian::default(), &ys, particles, seed, opt)
                    }
                })
                .map_err(err)?;
            to_json(&means)
        }
        "bearings-only" => {
            let est = py
                .detach(|| ::arena::suite::filter::bearings_only_track(&ys, particles, seed, opt))
                .map_err(err)?;
            to_json(&est)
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
