//! The adapter to metapf's SLAM API — the only module that uses it.
//!
//! [`prepare`] resolves and validates everything the runs need (map,
//! simulator config, filter and its settings) before any run starts;
//! [`run_jobs`] simulates the data of each run index once (shared by every
//! algorithm and particle count: common random numbers) and runs the jobs in
//! parallel on the current rayon pool, handing each result on as it finishes.

use crate::config::{
    Experiment, MapSource, RecordedData, from_table, merge_tables, prefix, rename, to_table,
};
use crate::jobs::Job;
use crate::record::{MapData, RunRecord, Series};
use crate::stats::{mean, median};
use metapf::dataset::victoria::{self, LogConfig, VictoriaPark};
use metapf::metrics::align::aligned_error;
use metapf::slam::config::{Algorithm, SlamConfig};
use metapf::slam::log::{Event, SlamLog};
use metapf::slam::maps::map::Map;
use metapf::slam::run::{RunResult, run};
use metapf::slam::simulation::sim::{SimConfig, simulate};
use metapf::{Error, Result, memory};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// Everything resolved from an [`Experiment`], ready to run.
#[derive(Debug)]
pub struct Prepared<'e> {
    /// The experiment.
    pub exp: &'e Experiment,
    /// The map.
    pub map: Map,
    /// The map as stored in the outputs.
    pub map_data: MapData,
    /// Simulator settings.
    pub sim: SimConfig,
    /// Per algorithm: the filter and its settings (particles and seed are set
    /// per job).
    pub filters: Vec<(Algorithm, SlamConfig)>,
    /// The recorded log every run filters (an experiment with `[data]`);
    /// `None` when each run simulates its own.
    pub recorded: Option<Arc<SlamLog>>,
}

/// Resolves the map, the simulator preset plus overrides and each
/// algorithm's filter and settings, and validates them; every error names
/// its field (`map`, `sim.<field>`, `algorithms[i].filter`, `slam.<field>`…).
pub fn prepare(exp: &Experiment) -> Result<Prepared<'_>> {
    if let Some(data) = &exp.recorded {
        return prepare_recorded(exp, data);
    }
    let map = match &exp.map {
        MapSource::Builtin => Map::builtin(),
        MapSource::File(p) => {
            check_mat_version(p)?;
            Map::load(p)?
        }
    };
    let map_data = MapData {
        source: exp.map.label(),
        landmarks: map.landmarks.iter().map(|p| [p.x, p.y]).collect(),
        waypoints: map.waypoints.iter().map(|p| [p.x, p.y]).collect(),
        data_sha256: None,
    };

    let preset = SimConfig::preset(&exp.sim_preset).map_err(|e| prefix(e, "sim.preset", ""))?;
    let mut table = to_table(&preset, "sim")?;
    merge_tables(&mut table, exp.sim_overrides.clone());
    let sim: SimConfig = from_table(table, "sim")?;
    sim.validate().map_err(|e| prefix(e, "sim", ""))?;
    check_variances(&sim)?;

    let filters = filters(exp)?;
    check_sizes(exp, &map)?;
    let p = Prepared {
        exp,
        map,
        map_data,
        sim,
        filters,
        recorded: None,
    };
    // run 0's data: a course with no length leaves every metric undefined
    let log0 = simulate(&p.map, &p.sim, crate::jobs::data_seed(exp.seed, 0))?;
    if log0.control_steps() == 0 {
        let far = p.map.waypoints.iter().map(|w| w.norm()).fold(0.0, f64::max);
        return Err(Error::config(
            if exp.overrides.map.is_some() {
                "--map"
            } else {
                "map"
            },
            format!(
                "`{}`: the course has no length: its {} waypoint(s) lie within \
                 sim.at_waypoint = {} m of the start point (0, 0) (the farthest {far:.3} m \
                 away), so a run ends before its first control step and every metric would be \
                 undefined; give waypoints away from the start",
                exp.map.label(),
                p.map.waypoints.len(),
                p.sim.at_waypoint
            ),
        ));
    }
    check_selection_phases(&p, log0.observation_epochs())?;
    Ok(p)
}

/// Each algorithm's filter and settings (`[slam]` merged with its own
/// `slam`), validated for every particle count.
fn filters(exp: &Experiment) -> Result<Vec<(Algorithm, SlamConfig)>> {
    let mut filters = Vec::with_capacity(exp.algorithms.len());
    for (i, a) in exp.algorithms.iter().enumerate() {
        let field = format!("algorithms[{i}]");
        let alg =
            Algorithm::from_name(&a.filter).map_err(|e| rename(e, &format!("{field}.filter")))?;
        let mut table = to_table(&SlamConfig::default(), "slam")?;
        merge_tables(&mut table, exp.slam.clone());
        merge_tables(&mut table, a.slam.clone());
        let mut cfg: SlamConfig = from_table(table, &format!("{field}.slam"))?;
        cfg.optimizer = a.optimizer.clone();
        for &p in &a.particles {
            cfg.particles = p;
            cfg.validate().map_err(|e| prefix(e, &field, ""))?;
        }
        filters.push((alg, cfg));
    }
    Ok(filters)
}

/// [`prepare`] for an experiment on recorded data: reads the data set once
/// (every run filters the same log) and checks the filters against it.
fn prepare_recorded<'e>(exp: &'e Experiment, data: &RecordedData) -> Result<Prepared<'e>> {
    let mut table = to_table(&LogConfig::default(), "data")?;
    merge_tables(&mut table, data.log.clone());
    let cfg: LogConfig = from_table(table, "data")?;
    cfg.validate().map_err(|e| prefix(e, "data", ""))?;
    let field = if exp.overrides.data.is_some() {
        "--data"
    } else {
        "data.dir"
    };
    if !data.dir.is_dir() {
        return Err(Error::config(
            field,
            format!(
                "`{}` is not a directory (the {} data set's files: {}, {}, {})",
                data.dir.display(),
                data.reader,
                victoria::INPUTS,
                victoria::MEASUREMENTS,
                victoria::GPS
            ),
        ));
    }
    let vp = VictoriaPark::load(&data.dir).map_err(|e| rename(e, field))?;
    let log = vp
        .to_timed_log(&cfg)
        .map_err(|e| prefix(e, "data", ""))?
        .log;
    if log.truth.len() < 3 {
        return Err(Error::config(
            "data.seconds",
            format!(
                "the log has {} GPS fixes; the rigid alignment the metric needs takes at least 3",
                log.truth.len()
            ),
        ));
    }
    let filters = filters(exp)?;
    let map = Map {
        landmarks: Vec::new(),
        waypoints: Vec::new(),
    };
    check_sizes(exp, &map)?;
    let p = Prepared {
        exp,
        map,
        map_data: MapData {
            source: data.label(),
            landmarks: Vec::new(),
            waypoints: Vec::new(),
            data_sha256: Some(data_digest(&data.dir, &cfg)?),
        },
        sim: SimConfig::default(),
        filters,
        recorded: Some(Arc::new(log)),
    };
    let epochs = p.recorded.as_ref().map_or(0, |l| l.observation_epochs());
    check_selection_phases(&p, epochs)?;
    Ok(p)
}

/// SHA-256 of the Victoria Park files and the effective log settings.
fn data_digest(dir: &std::path::Path, cfg: &LogConfig) -> Result<String> {
    let mut parts = Vec::new();
    for f in [victoria::INPUTS, victoria::MEASUREMENTS, victoria::GPS] {
        let p = dir.join(f);
        parts.push(
            std::fs::read(&p).map_err(|e| Error::file(p.display().to_string(), e.to_string()))?,
        );
    }
    parts.push(serde_json::to_vec(cfg).map_err(|e| Error::input("data", e.to_string()))?);
    let refs: Vec<&[u8]> = parts.iter().map(Vec::as_slice).collect();
    Ok(crate::manifest::sha256_parts(&refs))
}

/// Refuses a MATLAB v7.3 `.mat` (an HDF5 file, which the MAT reader does
/// not read) with what to do, instead of a parser's message.
fn check_mat_version(path: &std::path::Path) -> Result<()> {
    use std::io::Read;
    let mut head = [0u8; 128];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .unwrap_or(0);
    let text = String::from_utf8_lossy(&head[..n]);
    if text.starts_with("MATLAB 7.3 MAT-file") || text.contains("HDF5 schema") {
        return Err(Error::file(
            path.display().to_string(),
            "is a MATLAB v7.3 MAT-file (HDF5), which paper-repro cannot read: save it as \
             version 7 or older (`save(file, 'lm', 'wp', '-v7')` in MATLAB) or as \
             NAME_landmarks.csv with NAME_waypoints.csv",
        ));
    }
    Ok(())
}

/// Refuses a noise standard deviation whose variance is below the smallest
/// normal `f64` (it would make Q or R singular in the first job): the field
/// and the value are named.
fn check_variances(sim: &SimConfig) -> Result<()> {
    for (field, sigma, var) in [
        ("sim.sigma_v", sim.sigma_v, sim.sigma_v * sim.sigma_v),
        (
            "sim.sigma_g_deg",
            sim.sigma_g_deg,
            sim.sigma_g_deg.to_radians().powi(2),
        ),
        ("sim.sigma_r", sim.sigma_r, sim.sigma_r * sim.sigma_r),
        (
            "sim.sigma_b_deg",
            sim.sigma_b_deg,
            sim.sigma_b_deg.to_radians().powi(2),
        ),
    ] {
        if sigma > 0.0 && var < f64::MIN_POSITIVE {
            return Err(Error::config(
                field,
                format!(
                    "{sigma:e} is so small that its variance ({var:e}) is below the smallest \
                     normal number ({:e}), which makes the noise covariance singular; use at \
                     least 1e-150",
                    f64::MIN_POSITIVE
                ),
            ));
        }
    }
    Ok(())
}

/// Bytes of one FastSLAM particle with `landmarks` landmarks, a lower bound
/// (pose, and per landmark a mean and a 2x2 covariance).
const PARTICLE_BYTES: u128 = 24;
/// Bytes of one mapped landmark, a lower bound.
const LANDMARK_BYTES: u128 = 48;
/// Bytes of one optimiser genome (a pose), a lower bound.
const GENOME_BYTES: u128 = 24;
/// Bytes a job holds until the end of a run (its place in the job list and
/// its record line), a lower bound.
const JOB_BYTES: u128 = 200;

/// Bounds every size by the machine's memory before anything is
/// allocated: particles (per filter, with the map's landmarks), the
/// optimiser's population `np`, and the number of jobs (runs × particle
/// counts × algorithms).
fn check_sizes(exp: &Experiment, map: &Map) -> Result<()> {
    let lm = map.landmarks.len() as u128;
    let mut jobs: u128 = 0;
    for (i, a) in exp.algorithms.iter().enumerate() {
        let mut counts: std::collections::BTreeMap<usize, usize> =
            a.particles.iter().map(|&p| (p, a.runs)).collect();
        if let Some(s) = exp.sweep.as_ref().filter(|s| s.algorithms.contains(&i)) {
            for &p in &s.particles {
                let r = counts.entry(p).or_insert(0);
                *r = (*r).max(s.runs);
            }
        }
        for (&p, &runs) in &counts {
            let field = if a.particles.contains(&p) {
                format!("algorithms[{i}].particles")
            } else {
                "sweep.particles".into()
            };
            memory::fits(
                &field,
                p as u128,
                p as u128 * (PARTICLE_BYTES + lm * LANDMARK_BYTES),
                &format!(
                    "{PARTICLE_BYTES} bytes a particle plus {LANDMARK_BYTES} per landmark, {lm} \
                     landmarks"
                ),
            )?;
            jobs += runs as u128;
        }
        if let Some(opt) = &a.optimizer {
            let t = to_table(opt, "optimizer")?;
            if let Some(np) = t.get("np").and_then(|v| v.as_integer())
                && np > 0
            {
                memory::fits(
                    &format!("algorithms[{i}].optimizer.np"),
                    np as u128,
                    np as u128 * GENOME_BYTES,
                    &format!("{GENOME_BYTES} bytes a genome"),
                )?;
            }
        }
    }
    let runs_field = if exp.overrides.runs.is_some() {
        "--runs"
    } else {
        "runs"
    };
    memory::fits(
        runs_field,
        exp.runs as u128,
        jobs * JOB_BYTES,
        &format!(
            "{jobs} jobs (runs x particle counts x algorithms) of {JOB_BYTES} bytes each, held \
             until the end"
        ),
    )
}

/// Refuses a multi-strategy DE whose strategy-selection phase no run can
/// finish (so selection would silently never happen): `selection_phase` at
/// least `g_max` when it counts generations, or at least the number of
/// observation epochs of the simulated run 0 (an upper bound on the
/// optimiser calls of a run) when it counts filter steps.
fn check_selection_phases(p: &Prepared<'_>, n: usize) -> Result<()> {
    for (i, a) in p.exp.algorithms.iter().enumerate() {
        let Some(opt) = &a.optimizer else { continue };
        let t = to_table(opt, "optimizer")?;
        let int = |k: &str| t.get(k).and_then(|v| v.as_integer()).unwrap_or(0);
        let phase = int("selection_phase");
        if phase <= 0 {
            continue;
        }
        let field = format!("algorithms[{i}].optimizer.selection_phase");
        match t.get("phase_unit").and_then(|v| v.as_str()) {
            Some("generations") if phase >= int("g_max") => {
                return Err(Error::config(
                    field,
                    format!(
                        "{phase} generations is not shorter than g_max = {}: the phase never \
                         ends, so no strategy would ever be selected (make it shorter, or 0 to \
                         switch selection off)",
                        int("g_max")
                    ),
                ));
            }
            Some("filter-steps") if phase as usize >= n => {
                return Err(Error::config(
                    field,
                    format!(
                        "{phase} filter steps is not shorter than a run: the simulated run 0 \
                         has {n} observation epochs (at most {n} optimiser calls), so the \
                         phase never ends and no strategy would ever be selected (make it \
                         shorter, or 0 to switch selection off)"
                    ),
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// What receives each finished job: its record and, for a figure run, its
/// series.
pub type Done<'a> = dyn Fn(&Job, RunRecord, Option<Series>) -> Result<()> + Sync + 'a;

/// Runs `jobs` in parallel on the current rayon pool and hands each
/// finished one to `done` (from the worker thread, in completion order); the
/// first error (naming its job), of a run or of `done`, stops the rest.
///
/// Memory: the jobs run in order of run index `k`, and the simulated log of
/// run `k` (shared by all its jobs) is dropped when its last job is done, so
/// only the logs of the runs in progress are held (about one per thread), and
/// no result is kept here: `done` streams it to disk.
pub fn run_jobs(p: &Prepared<'_>, jobs: &[Job], done: &Done<'_>) -> Result<()> {
    if let Some(log) = &p.recorded {
        return run_recorded(p, log, jobs, done);
    }
    let runs = jobs.iter().map(|j| j.run + 1).max().unwrap_or(0);
    let logs: Vec<Mutex<Option<Arc<SlamLog>>>> = (0..runs).map(|_| Mutex::new(None)).collect();
    let left: Vec<AtomicUsize> = (0..runs).map(|_| AtomicUsize::new(0)).collect();
    for j in jobs {
        left[j.run].fetch_add(1, Ordering::Relaxed);
    }
    let mut order: Vec<&Job> = jobs.iter().collect();
    order.sort_by_key(|j| (j.run, j.index));
    order.par_iter().try_for_each(|&job| {
        let log = {
            let mut slot = logs[job.run].lock().unwrap_or_else(|e| e.into_inner());
            match slot.as_ref() {
                Some(l) => l.clone(),
                None => {
                    let l = Arc::new(simulate(&p.map, &p.sim, job.data_seed).map_err(|e| {
                        Error::input(format!("simulated data of run {}", job.run), e.to_string())
                    })?);
                    *slot = Some(l.clone());
                    l
                }
            }
        };
        let (record, series) = run_one(p, job, &log).map_err(|e| {
            let a = &p.exp.algorithms[job.algorithm].name;
            Error::input(
                format!("`{a}`, {} particles, run {}", job.particles, job.run),
                e.to_string(),
            )
        })?;
        drop(log);
        if left[job.run].fetch_sub(1, Ordering::AcqRel) == 1 {
            *logs[job.run].lock().unwrap_or_else(|e| e.into_inner()) = None;
        }
        done(job, record, series)
    })
}

/// [`run_jobs`] on recorded data: every job filters `log`. Each job runs on
/// one thread of its own (a worker per thread of the current pool, each with
/// a one-thread pool inside, so a filter's own parallel loops stay on it), so
/// its thread CPU time is the job's CPU cost (`cpu_s`), unmixed with other
/// jobs' work; the results do not depend on it (they are the same to the bit
/// with any thread count). Jobs start in job order; the first error stops
/// the workers from taking more.
fn run_recorded(p: &Prepared<'_>, log: &SlamLog, jobs: &[Job], done: &Done<'_>) -> Result<()> {
    let workers = rayon::current_num_threads().min(jobs.len()).max(1);
    let next = AtomicUsize::new(0);
    let failed: Mutex<Option<Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let fail = |e: Error| {
                    let mut f = failed.lock().unwrap_or_else(|e| e.into_inner());
                    f.get_or_insert(e);
                };
                let pool = match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
                    Ok(pool) => pool,
                    Err(e) => return fail(Error::input("a worker's thread pool", e.to_string())),
                };
                loop {
                    if failed.lock().unwrap_or_else(|e| e.into_inner()).is_some() {
                        return;
                    }
                    let Some(job) = jobs.get(next.fetch_add(1, Ordering::SeqCst)) else {
                        return;
                    };
                    let ran = pool.install(|| {
                        let start = cpu_time::ThreadTime::now();
                        run_one(p, job, log).map(|(mut record, series)| {
                            record.cpu_s = Some(start.elapsed().as_secs_f64());
                            (record, series)
                        })
                    });
                    let result = ran
                        .map_err(|e| {
                            let a = &p.exp.algorithms[job.algorithm].name;
                            Error::input(
                                format!("`{a}`, {} particles, run {}", job.particles, job.run),
                                e.to_string(),
                            )
                        })
                        .and_then(|(record, series)| done(job, record, series));
                    if let Err(e) = result {
                        return fail(e);
                    }
                }
            });
        }
    });
    match failed.into_inner().unwrap_or_else(|e| e.into_inner()) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

fn run_one(p: &Prepared<'_>, job: &Job, log: &SlamLog) -> Result<(RunRecord, Option<Series>)> {
    let spec = &p.exp.algorithms[job.algorithm];
    let (alg, template) = &p.filters[job.algorithm];
    let mut cfg = template.clone();
    cfg.particles = job.particles;
    cfg.seed = job.filter_seed;
    let mut r = run(alg, log, &cfg)?;
    let mut max_error = None;
    if p.recorded.is_some() {
        // recorded data: the error against the reference (GPS) after the
        // rigid 2-D fit of the whole path, in place of the raw error; the
        // figures get the aligned path
        let est: Vec<_> = r.estimates.iter().map(|e| e.xy()).collect();
        let reference: Vec<_> = log.truth.iter().map(|f| f.xy).collect();
        let aligned = aligned_error(&est, &reference)?;
        let t = aligned.transform;
        for e in r.estimates.iter_mut() {
            let q = t.apply(&e.xy());
            (e.x, e.y) = (q.x, q.y);
        }
        for (pe, (e, f)) in r.pe.iter_mut().zip(r.estimates.iter().zip(&log.truth)) {
            let d = e.xy() - f.xy;
            *pe = [d.x.abs(), d.y.abs(), d.norm()];
        }
        r.robot_rmse = aligned.rmse;
        max_error = Some(aligned.max);
    }
    let mut record = record_of(spec.name.clone(), job, &cfg, &r);
    if p.recorded.is_some() {
        record.max_error = max_error;
        // the filter's covariance lives in its own frame and the reference
        // has noise of its own: no NEES against GPS
        record.nees_mean = None;
        record.nees_median = None;
        record.nees_undefined = r.nees.len();
        record.nees_in_band = None;
    }
    let series = job
        .series
        .then(|| series_of(spec.name.clone(), job, log, &r));
    Ok((record, series))
}

fn record_of(algorithm: String, job: &Job, cfg: &SlamConfig, r: &RunResult) -> RunRecord {
    let gens: Vec<f64> = r.generations.iter().map(|&g| g as f64).collect();
    let with_opt = cfg.optimizer.is_some();
    let finite_nees: Vec<f64> = r.nees.iter().copied().filter(|v| v.is_finite()).collect();
    RunRecord {
        algorithm,
        particles: job.particles,
        run: job.run,
        data_seed: job.data_seed,
        filter_seed: job.filter_seed,
        optimizer: cfg.optimizer.as_ref().map(|o| o.name()),
        robot_rmse: r.robot_rmse,
        landmark_rmse: r.landmark_rmse,
        map_size: r.map_size,
        nees_mean: mean(&finite_nees),
        nees_median: median(&finite_nees),
        nees_undefined: r.nees.len() - finite_nees.len(),
        nees_in_band: crate::floors::share_in_band(&finite_nees),
        ess_mean: mean(&r.ess_before_resample),
        ess_min: r.ess_before_resample.iter().copied().reduce(f64::min),
        resamples: r.resamples,
        unique_mean: mean(
            &r.unique_after_resample
                .iter()
                .map(|&u| u as f64)
                .collect::<Vec<_>>(),
        ),
        unique_min: r.unique_after_resample.iter().copied().min(),
        pose_spread_mean: mean(&r.pose_spread),
        distinct_ancestors: r.distinct_ancestors.clone(),
        common_ancestor_share: (!r.distinct_ancestors.is_empty()).then(|| {
            let within = r.common_ancestor_lag.iter().filter(|l| l.is_some()).count();
            within as f64 / r.common_ancestor_lag.len() as f64
        }),
        robot_max_pe: max_per_axis(&r.pe),
        landmark_max_pe: max_per_axis(&r.landmark_pe),
        block_move: r.block_move,
        generations_mean: if with_opt { mean(&gens) } else { None },
        generations_max: if with_opt {
            r.generations.iter().copied().max()
        } else {
            None
        },
        last_improvement_mean: last_improvement_mean(&r.optimizer),
        strategy: r.strategy.clone(),
        selected_at: r.selected_at,
        association: r.association,
        max_error: None,
        cpu_s: None,
        wall_time_s: r.wall_time_s,
    }
}

/// `Σ improving_generations / Σ searches` over a run's optimiser reports
/// (`None` when no search ran, e.g. without an optimiser).
fn last_improvement_mean(reports: &[metapf::optim::OptimReport]) -> Option<f64> {
    let searches: usize = reports
        .iter()
        .flat_map(|o| o.termination.iter().map(|&(_, n)| n))
        .sum();
    let improving: usize = reports.iter().map(|o| o.improving_generations).sum();
    (searches > 0).then(|| improving as f64 / searches as f64)
}

fn series_of(algorithm: String, job: &Job, log: &SlamLog, r: &RunResult) -> Series {
    // time after each event: the sum of the control periods so far
    let mut t_after = Vec::with_capacity(log.events.len());
    let mut t = 0.0;
    for e in &log.events {
        if let Event::Control { dt, .. } = e {
            t += dt;
        }
        t_after.push(t);
    }
    let truth_lm = log.landmarks.clone().unwrap_or_default();
    let landmarks: Vec<Option<[f64; 2]>> = r
        .landmark_estimates
        .iter()
        .map(|l| l.map(|v| [v.x, v.y]))
        .collect();
    let landmark_pe = landmarks
        .iter()
        .zip(&truth_lm)
        .map(|(e, t)| e.map(|e| [(e[0] - t.x).abs(), (e[1] - t.y).abs()]))
        .collect();
    Series {
        algorithm,
        particles: job.particles,
        run: job.run,
        t: log
            .truth
            .iter()
            .map(|f| t_after.get(f.after_event).copied().unwrap_or(t))
            .collect(),
        truth: log.truth.iter().map(|f| [f.xy.x, f.xy.y]).collect(),
        estimate: r.estimates.iter().map(|e| [e.x, e.y]).collect(),
        pe: r.pe.iter().map(|e| [e[0], e[1]]).collect(),
        landmarks,
        landmark_pe,
    }
}

/// `[max |ex|, max |ey|]` over the finite rows of `pe` (`None` when none is).
fn max_per_axis(pe: &[[f64; 3]]) -> Option<[f64; 2]> {
    pe.iter()
        .filter(|e| e[0].is_finite() && e[1].is_finite())
        .fold(None, |m: Option<[f64; 2]>, e| {
            let [x, y] = m.unwrap_or([0.0, 0.0]);
            Some([x.max(e[0].abs()), y.max(e[1].abs())])
        })
}
