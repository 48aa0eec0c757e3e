//! Experiment configs (TOML files under `configs/`) and their validation.
//!
//! A config names the map, the simulator preset (plus overrides), the
//! filter settings, the algorithms with their optimisers (typetag tables
//! deserialised into `Box<dyn WeightOptimizer>`, or a preset name plus
//! overrides), the particle counts and runs, the figures and the particle
//! sweep of Fig. 5. [`Experiment::load`] checks everything that can be
//! checked without the SLAM layer; [`crate::execute::prepare`] checks the
//! rest (simulator preset and fields, filter name, map file contents) — both
//! before any run starts. Every error names the field at fault.

use crate::record::Overrides;
use metapf::optim::WeightOptimizer;
use metapf::{Error, Result};
use serde::Deserialize;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The configs compiled into the binary, by name (`--config paper` etc.).
pub const BUILTIN: [(&str, &str); 15] = [
    ("paper", include_str!("../configs/paper.toml")),
    (
        "paper-literal",
        include_str!("../configs/paper-literal.toml"),
    ),
    ("ablation", include_str!("../configs/ablation.toml")),
    ("readings", include_str!("../configs/readings.toml")),
    (
        "readings-two-loops",
        include_str!("../configs/readings-two-loops.toml"),
    ),
    ("literal", include_str!("../configs/literal.toml")),
    ("moves", include_str!("../configs/moves.toml")),
    (
        "moves-two-loops",
        include_str!("../configs/moves-two-loops.toml"),
    ),
    ("quick", include_str!("../configs/quick.toml")),
    ("floors", include_str!("../configs/floors.toml")),
    (
        "floors-two-loops",
        include_str!("../configs/floors-two-loops.toml"),
    ),
    (
        "victoria-park",
        include_str!("../configs/victoria-park.toml"),
    ),
    (
        "victoria-park-literal",
        include_str!("../configs/victoria-park-literal.toml"),
    ),
    (
        "victoria-park-moves",
        include_str!("../configs/victoria-park-moves.toml"),
    ),
    (
        "victoria-park-quick",
        include_str!("../configs/victoria-park-quick.toml"),
    ),
];

/// The names of [`BUILTIN`], comma-separated (for messages).
pub fn builtin_names() -> String {
    BUILTIN.map(|(n, _)| n).join(", ")
}

/// Where a config comes from: a built-in name or a file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConfigSource {
    /// One of [`BUILTIN`].
    Builtin(String),
    /// A TOML file.
    File(PathBuf),
}

impl ConfigSource {
    /// `paper`, `paper-literal`, `literal`, `ablation`, `readings`, `readings-two-loops`, `moves`, `moves-two-loops`, `quick`, `floors`,
    /// `floors-two-loops`, `victoria-park`, `victoria-park-literal`, `victoria-park-moves` and `victoria-park-quick` name the built-in configs;
    /// anything
    /// else is a path.
    pub fn parse(s: &str) -> ConfigSource {
        if BUILTIN.iter().any(|(n, _)| *n == s) {
            ConfigSource::Builtin(s.to_string())
        } else {
            ConfigSource::File(PathBuf::from(s))
        }
    }

    /// A label for reports (`builtin:paper` or the path).
    pub fn label(&self) -> String {
        match self {
            ConfigSource::Builtin(n) => format!("builtin:{n}"),
            ConfigSource::File(p) => p.display().to_string(),
        }
    }

    /// Parses a label written by [`ConfigSource::label`].
    pub fn from_label(label: &str) -> ConfigSource {
        match label.strip_prefix("builtin:") {
            Some(n) => ConfigSource::Builtin(n.to_string()),
            None => ConfigSource::File(PathBuf::from(label)),
        }
    }

    /// The config text.
    pub fn read(&self) -> Result<String> {
        match self {
            ConfigSource::Builtin(n) => BUILTIN
                .iter()
                .find(|(b, _)| b == n)
                .map(|(_, t)| t.to_string())
                .ok_or_else(|| {
                    Error::config(
                        "--config",
                        format!("no built-in config `{n}` (built-in: {})", builtin_names()),
                    )
                }),
            ConfigSource::File(p) => std::fs::read_to_string(p).map_err(|e| {
                Error::file(
                    p.display().to_string(),
                    format!(
                        "cannot read config ({e}); built-in configs: {}",
                        builtin_names()
                    ),
                )
            }),
        }
    }
}

/// Where the map comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MapSource {
    /// The project's own map (`metapf::slam::maps::map::Map::builtin`).
    Builtin,
    /// A `.mat` file or an `X_landmarks.csv` (with `X_waypoints.csv` beside it).
    File(PathBuf),
}

impl MapSource {
    /// A label for reports.
    pub fn label(&self) -> String {
        match self {
            MapSource::Builtin => "builtin".into(),
            MapSource::File(p) => p.display().to_string(),
        }
    }
}

/// A recorded data set as the experiment's data (`[data]`): every run
/// filters the same log, so runs differ only in the filter's seed.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedData {
    /// The reader: `victoria-park` (the one there is today).
    pub reader: String,
    /// The data set's directory.
    pub dir: PathBuf,
    /// Fields of `metapf::dataset::victoria::LogConfig` overriding its
    /// defaults (`seconds`, noise, range gates, GPS spike rejection).
    pub log: toml::Table,
}

/// The recorded-data readers `[data] reader` accepts.
pub const READERS: [&str; 1] = ["victoria-park"];

impl RecordedData {
    /// A label for reports (`victoria-park:DIR`).
    pub fn label(&self) -> String {
        format!("{}:{}", self.reader, self.dir.display())
    }
}

/// One algorithm of an experiment.
#[derive(Debug, Clone)]
pub struct AlgorithmSpec {
    /// Display name; also the key of its rows and of its filter seed.
    pub name: String,
    /// The filter, as `metapf::slam::config::Algorithm` spells it (`fastslam2`, …).
    pub filter: String,
    /// The optimiser; `None` for the plain filter.
    pub optimizer: Option<Box<dyn WeightOptimizer>>,
    /// Filter settings that override the experiment's `[slam]` table.
    pub slam: toml::Table,
    /// Particle counts for the tables.
    pub particles: Vec<usize>,
    /// Runs per particle count for the tables.
    pub runs: usize,
    /// The paper's robot RMSE for each of `particles`, if published.
    pub paper_robot_rmse: Option<Vec<f64>>,
    /// The paper's landmark RMSE for each of `particles`, if published.
    pub paper_landmark_rmse: Option<Vec<f64>>,
    /// Free text for the report.
    pub description: Option<String>,
    /// The paper's per-axis bounds of its Figs. 3–4, if published.
    pub paper_max_pe: Option<PaperMaxPe>,
    /// The algorithm this one is compared with, run for run, in the report
    /// (index into the experiment's algorithms): its `k`-th particle count
    /// pairs with this one's `k`-th (e.g. FastSLAM 2.0 with as many
    /// particles as cost the CPU time of a move at 10 and 50).
    pub baseline: Option<usize>,
}

impl AlgorithmSpec {
    /// Whether the filter has no particles (one job per run; its records
    /// carry the placeholder count 1).
    pub fn particle_free(&self) -> bool {
        is_particle_free(&self.filter)
    }

    /// The particle count as shown in a table (`""`, rendered "—", for a
    /// filter without particles).
    pub fn particles_label(&self, particles: usize) -> String {
        if self.particle_free() {
            String::new()
        } else {
            particles.to_string()
        }
    }
}

/// Whether `filter` is an estimator without particles (EKF-SLAM, the
/// smoothers): one job per run, recorded with the placeholder count 1.
fn is_particle_free(filter: &str) -> bool {
    matches!(filter, "ekf-slam" | "smoother" | "causal-smoother")
}

/// Which runs Figs. 2–4 show.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureSpec {
    /// Particle count of the figure runs.
    pub particles: usize,
    /// Run index of the figure runs.
    pub run: usize,
    /// Indices (into [`Experiment::algorithms`]) of the algorithms shown.
    pub algorithms: Vec<usize>,
}

/// The particle sweep of Fig. 5 (robot RMSE vs particle count).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepSpec {
    /// Particle counts.
    pub particles: Vec<usize>,
    /// Runs per count (capped at `--runs`).
    pub runs: usize,
    /// Indices of the algorithms swept.
    pub algorithms: Vec<usize>,
}

/// A validated experiment.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Short name.
    pub name: String,
    /// Free text for the report.
    pub description: String,
    /// Where the config came from.
    pub source: ConfigSource,
    /// The config text, verbatim.
    pub toml_text: String,
    /// Command-line overrides applied.
    pub overrides: Overrides,
    /// Base seed `S`.
    pub seed: u64,
    /// Runs per algorithm and particle count (default for algorithms).
    pub runs: usize,
    /// The map.
    pub map: MapSource,
    /// Recorded data in place of a simulation (`[data]`); then `map`,
    /// `sim_preset` and `sim_overrides` are unused.
    pub recorded: Option<RecordedData>,
    /// Simulator preset name (`metapf::slam::simulation::sim::SimConfig::preset`).
    pub sim_preset: String,
    /// Simulator fields overriding the preset.
    pub sim_overrides: toml::Table,
    /// Filter settings (`SlamConfig` fields other than particles, seed and
    /// optimiser) for every algorithm.
    pub slam: toml::Table,
    /// The algorithms, in config order (the order of every table).
    pub algorithms: Vec<AlgorithmSpec>,
    /// Figures 1–4, if drawn.
    pub figures: Option<FigureSpec>,
    /// Fig. 5's sweep, if run.
    pub sweep: Option<SweepSpec>,
    /// File stem of the all-metrics table (`metrics` → `metrics.csv`).
    pub summary_name: String,
    /// Whether `table2.*` / `table3.*` are written.
    pub paper_tables: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default = "default_seed", deserialize_with = "seed_value")]
    seed: u64,
    runs: usize,
    particles: Vec<usize>,
    map: Option<String>,
    sim: Option<toml::Table>,
    data: Option<toml::Table>,
    #[serde(default)]
    slam: toml::Table,
    figures: Option<RawFigures>,
    sweep: Option<RawSweep>,
    #[serde(default)]
    output: RawOutput,
    algorithms: Vec<RawAlgorithm>,
}

fn default_seed() -> u64 {
    1
}

/// A seed: a TOML integer (0 to 2⁶³ − 1), or a string holding any `u64`
/// (TOML integers stop at 2⁶³ − 1; the command line's `--seed` takes any).
fn seed_value<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<u64, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Seed {
        Int(i64),
        Text(String),
    }
    match Seed::deserialize(d)? {
        Seed::Int(i) => u64::try_from(i).map_err(|_| {
            serde::de::Error::custom(format!(
                "{i} is negative; a seed is 0 to 18446744073709551615"
            ))
        }),
        Seed::Text(t) => t.trim().parse::<u64>().map_err(|e| {
            serde::de::Error::custom(format!(
                "`{t}` is not a seed ({e}); a seed is 0 to 18446744073709551615"
            ))
        }),
    }
}

/// A message shortened for the terminal: each line at most
/// [`MESSAGE_LINE`] characters, at most [`MESSAGE_LINES`] lines (a TOML
/// error quotes its line, which may be megabytes long).
pub fn clip_message(text: &str) -> String {
    let mut out: Vec<String> = text
        .lines()
        .take(MESSAGE_LINES)
        .map(|l| {
            let n = l.chars().count();
            if n > MESSAGE_LINE {
                let head: String = l.chars().take(MESSAGE_LINE).collect();
                format!("{head}… ({} more characters)", n - MESSAGE_LINE)
            } else {
                l.to_string()
            }
        })
        .collect();
    let lines = text.lines().count();
    if lines > MESSAGE_LINES {
        out.push(format!("… ({} more lines)", lines - MESSAGE_LINES));
    }
    out.join("\n")
}

/// See [`clip_message`].
pub const MESSAGE_LINE: usize = 200;
/// See [`clip_message`].
pub const MESSAGE_LINES: usize = 20;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFigures {
    particles: usize,
    #[serde(default)]
    run: usize,
    algorithms: Option<Vec<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    particles: Vec<usize>,
    runs: usize,
    algorithms: Option<Vec<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    #[serde(default = "default_summary")]
    summary: String,
    #[serde(default = "default_true")]
    paper_tables: bool,
}

impl Default for RawOutput {
    fn default() -> Self {
        RawOutput {
            summary: default_summary(),
            paper_tables: true,
        }
    }
}

fn default_summary() -> String {
    "metrics".into()
}
fn default_true() -> bool {
    true
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAlgorithm {
    name: String,
    #[serde(default = "default_filter")]
    filter: String,
    optimizer: Option<toml::Table>,
    #[serde(default)]
    slam: toml::Table,
    particles: Option<Vec<usize>>,
    runs: Option<usize>,
    paper_robot_rmse: Option<Vec<f64>>,
    paper_landmark_rmse: Option<Vec<f64>>,
    description: Option<String>,
    baseline: Option<String>,
    paper_max_pe: Option<PaperMaxPe>,
}

/// The largest positioning error per axis the paper reports for one run of
/// an algorithm (its Figs. 3–4, text beside them: "less than … m in
/// X-axis and … in Y-axis"), at one particle count.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperMaxPe {
    /// The particle count of the figures.
    pub particles: usize,
    /// Robot `[x, y]` bounds (m).
    pub robot: [f64; 2],
    /// Landmark `[x, y]` bounds (m).
    pub landmark: [f64; 2],
}

fn default_filter() -> String {
    "fastslam2".into()
}

impl Experiment {
    /// Reads, parses and validates a config, applying the overrides.
    pub fn load(source: &ConfigSource, overrides: &Overrides) -> Result<Experiment> {
        let text = source.read()?;
        let exp = Experiment::from_toml(source.clone(), &text, overrides).map_err(|e| {
            // name the file of a config that does not parse or validate
            match source {
                ConfigSource::File(p) if matches!(e, Error::InvalidConfig { .. }) => {
                    Error::file_caused(p.display().to_string(), "", e)
                }
                _ => e,
            }
        })?;
        exp.check_map_file()?;
        Ok(exp)
    }

    /// Fails when the map is a file that does not exist (naming `--map` or
    /// `map`). Not part of [`Experiment::from_toml`], so a merge can rebuild
    /// an experiment on a machine without the map file.
    pub fn check_map_file(&self) -> Result<()> {
        if let MapSource::File(p) = &self.map
            && !p.is_file()
        {
            let field = if self.overrides.map.is_some() {
                "--map"
            } else {
                "map"
            };
            let why = if p.is_dir() {
                "is a directory, expected a map file"
            } else {
                "does not exist"
            };
            let note = if field == "map" && matches!(self.source, ConfigSource::File(_)) {
                " (a relative `map` is taken from the config file's folder)"
            } else {
                ""
            };
            return Err(Error::config(
                field,
                format!("map file `{}` {why}{note}", p.display()),
            ));
        }
        Ok(())
    }

    /// Parses and validates config text.
    pub fn from_toml(
        source: ConfigSource,
        text: &str,
        overrides: &Overrides,
    ) -> Result<Experiment> {
        let table: toml::Table = toml::from_str(text).map_err(|e| {
            let msg = e.to_string();
            let hint = if msg.contains("too large") {
                "\n(TOML integers stop at 9223372036854775807; write a larger seed as a string, \
                 e.g. `seed = \"18446744073709551615\"`; --seed takes any)"
            } else {
                ""
            };
            Error::file(
                source.label(),
                format!(
                    "not a valid experiment config: {}{hint}",
                    clip_message(&msg)
                ),
            )
        })?;
        let raw: RawExperiment = from_table(table, "")?;
        let runs = overrides.runs.unwrap_or(raw.runs);
        positive(
            runs,
            if overrides.runs.is_some() {
                "--runs"
            } else {
                "runs"
            },
        )?;
        counts(&raw.particles, "particles")?;
        nonempty(&raw.name, "name")?;
        let recorded = match raw.data {
            None => {
                if overrides.data.is_some() {
                    return Err(Error::config(
                        "--data",
                        "the experiment simulates its data ([sim]); --data applies to an \
                         experiment with a [data] table (e.g. --config victoria-park)",
                    ));
                }
                None
            }
            Some(t) => {
                if raw.sim.is_some() || raw.map.is_some() {
                    return Err(Error::config(
                        if raw.sim.is_some() { "sim" } else { "map" },
                        "an experiment on recorded data ([data]) has no simulator and no map: \
                         remove it, or remove [data] to simulate",
                    ));
                }
                if overrides.map.is_some() {
                    return Err(Error::config(
                        "--map",
                        "the experiment runs on recorded data ([data]); --map applies to a \
                         simulated experiment (use --data DIR to point at the data)",
                    ));
                }
                Some(recorded_data(t, &source, overrides)?)
            }
        };
        let raw_map = raw.map.unwrap_or_else(|| "builtin".into());
        let map = match (overrides.map.as_deref(), raw_map.as_str()) {
            (Some("builtin"), _) | (None, "builtin") => MapSource::Builtin,
            // --map: relative to the working directory
            (Some(p), _) => MapSource::File(PathBuf::from(p)),
            // the config's `map`: relative to the config file's folder
            (None, p) => MapSource::File(match &source {
                ConfigSource::File(cfg) if Path::new(p).is_relative() => cfg
                    .parent()
                    .filter(|d| !d.as_os_str().is_empty())
                    .map_or_else(|| PathBuf::from(p), |d| d.join(p)),
                _ => PathBuf::from(p),
            }),
        };
        let mut sim_overrides = match (raw.sim, &recorded) {
            (Some(t), _) => t,
            (None, Some(_)) => toml::Table::new(),
            (None, None) => {
                return Err(Error::config(
                    "sim",
                    "missing: an experiment simulates its data ([sim] with a `preset`) or reads \
                     recorded data ([data] with a `reader` and a `dir`)",
                ));
            }
        };
        let sim_preset = match sim_overrides.remove("preset") {
            Some(toml::Value::String(s)) => s,
            None if recorded.is_some() => String::new(),
            Some(v) => {
                return Err(Error::config(
                    "sim.preset",
                    format!("expected a preset name string, got `{v}`"),
                ));
            }
            None => {
                return Err(Error::config(
                    "sim.preset",
                    "missing (e.g. `preset = \"paper\"`)",
                ));
            }
        };
        for key in ["particles", "seed", "optimizer"] {
            if raw.slam.contains_key(key) {
                return Err(Error::config(
                    format!("slam.{key}"),
                    "set per algorithm / by the run, not in [slam]",
                ));
            }
        }

        let mut algorithms = Vec::with_capacity(raw.algorithms.len());
        let mut names = BTreeSet::new();
        if raw.algorithms.is_empty() {
            return Err(Error::config(
                "algorithms",
                "at least one [[algorithms]] entry is needed",
            ));
        }
        let mut baselines = Vec::new();
        for (i, a) in raw.algorithms.into_iter().enumerate() {
            let f = |k: &str| format!("algorithms[{i}].{k}");
            nonempty(&a.name, &f("name"))?;
            check_name(&a.name, &f("name"))?;
            // names that differ only in whitespace are one name
            let key = a.name.split_whitespace().collect::<Vec<_>>().join(" ");
            if !names.insert(key) {
                return Err(Error::config(
                    f("name"),
                    format!(
                        "duplicate algorithm name `{}` (names are compared with runs of \
                         whitespace as one space)",
                        a.name
                    ),
                ));
            }
            // an estimator without particles (EKF-SLAM, the smoothers) runs
            // once per run: it takes no particle count
            let particles = match (a.particles, is_particle_free(&a.filter)) {
                (None, true) => vec![1],
                (Some(_), true) => {
                    return Err(Error::config(
                        f("particles"),
                        format!(
                            "`{}` has no particles: leave `particles` out of its entry",
                            a.filter
                        ),
                    ));
                }
                (p, false) => p.unwrap_or_else(|| raw.particles.clone()),
            };
            counts(&particles, &f("particles"))?;
            let alg_runs = match a.runs {
                Some(r) => {
                    positive(r, &f("runs"))?;
                    r.min(runs)
                }
                None => runs,
            };
            for (key, vals) in [
                ("paper_robot_rmse", &a.paper_robot_rmse),
                ("paper_landmark_rmse", &a.paper_landmark_rmse),
            ] {
                if let Some(v) = vals {
                    if v.len() != particles.len() {
                        return Err(Error::config(
                            f(key),
                            format!(
                                "{} values for {} particle counts {:?}",
                                v.len(),
                                particles.len(),
                                particles
                            ),
                        ));
                    }
                    if v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
                        return Err(Error::config(f(key), "values must be positive and finite"));
                    }
                }
            }
            for key in ["particles", "seed", "optimizer"] {
                if a.slam.contains_key(key) {
                    return Err(Error::config(
                        f(&format!("slam.{key}")),
                        "set per algorithm / by the run, not in slam",
                    ));
                }
            }
            if let Some(m) = &a.paper_max_pe {
                if !particles.contains(&m.particles) {
                    return Err(Error::config(
                        f("paper_max_pe.particles"),
                        format!(
                            "{} is not among the particle counts {particles:?}",
                            m.particles
                        ),
                    ));
                }
                if m.robot
                    .iter()
                    .chain(&m.landmark)
                    .any(|v| !(v.is_finite() && *v > 0.0))
                {
                    return Err(Error::config(
                        f("paper_max_pe"),
                        "bounds must be positive and finite",
                    ));
                }
            }
            let optimizer = match a.optimizer {
                None => None,
                Some(t) => Some(parse_optimizer(t, &f("optimizer"))?),
            };
            algorithms.push(AlgorithmSpec {
                name: a.name,
                filter: a.filter,
                optimizer,
                slam: a.slam,
                particles,
                runs: alg_runs,
                paper_robot_rmse: a.paper_robot_rmse,
                paper_landmark_rmse: a.paper_landmark_rmse,
                description: a.description,
                paper_max_pe: a.paper_max_pe,
                baseline: None,
            });
            baselines.push(a.baseline);
        }
        for (i, b) in baselines.iter().enumerate() {
            let Some(name) = b else { continue };
            let field = format!("algorithms[{i}].baseline");
            let j = algorithms
                .iter()
                .position(|a| &a.name == name)
                .ok_or_else(|| {
                    Error::config(
                        &field,
                        format!("no algorithm named `{name}` in [[algorithms]]"),
                    )
                })?;
            if j == i {
                return Err(Error::config(field, "an algorithm is not its own baseline"));
            }
            let (n, m) = (algorithms[i].particles.len(), algorithms[j].particles.len());
            if n != m {
                return Err(Error::config(
                    field,
                    format!(
                        "`{name}` has {m} particle counts and this algorithm {n}: they pair by position"
                    ),
                ));
            }
            algorithms[i].baseline = Some(j);
        }
        let lookup = |list: &Option<Vec<String>>, field: &str| -> Result<Vec<usize>> {
            match list {
                None => Ok((0..algorithms.len()).collect()),
                Some(l) => {
                    if l.is_empty() {
                        return Err(Error::config(
                            field,
                            "empty list (omit it to use every algorithm)",
                        ));
                    }
                    l.iter()
                        .map(|n| {
                            algorithms.iter().position(|a| &a.name == n).ok_or_else(|| {
                                Error::config(
                                    field,
                                    format!("no algorithm named `{n}` in [[algorithms]]"),
                                )
                            })
                        })
                        .collect()
                }
            }
        };
        let figures = match raw.figures {
            None => None,
            Some(fig) => {
                let algs = lookup(&fig.algorithms, "figures.algorithms")?;
                for &a in &algs {
                    let spec = &algorithms[a];
                    if !spec.particles.contains(&fig.particles) {
                        return Err(Error::config(
                            "figures.particles",
                            format!(
                                "{} is not among the particle counts {:?} of `{}`",
                                fig.particles, spec.particles, spec.name
                            ),
                        ));
                    }
                    if fig.run >= spec.runs {
                        return Err(Error::config(
                            "figures.run",
                            format!(
                                "run {} does not exist: `{}` has {} runs",
                                fig.run, spec.name, spec.runs
                            ),
                        ));
                    }
                }
                Some(FigureSpec {
                    particles: fig.particles,
                    run: fig.run,
                    algorithms: algs,
                })
            }
        };
        let sweep = match raw.sweep {
            None => None,
            Some(s) => {
                counts(&s.particles, "sweep.particles")?;
                positive(s.runs, "sweep.runs")?;
                let algs = lookup(&s.algorithms, "sweep.algorithms")?;
                Some(SweepSpec {
                    particles: s.particles,
                    runs: s.runs.min(runs),
                    algorithms: algs,
                })
            }
        };
        let summary = raw.output.summary;
        let reserved = [
            "table2", "table3", "runs", "series", "REPORT", "run", "shard",
        ];
        if summary.is_empty()
            || reserved.contains(&summary.as_str())
            || !summary
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(Error::config(
                "output.summary",
                format!(
                    "`{summary}` is not a usable file stem (letters, digits, `_`, `-`; not one of {reserved:?})"
                ),
            ));
        }
        Ok(Experiment {
            name: raw.name,
            description: raw.description,
            source,
            toml_text: text.to_string(),
            overrides: overrides.clone(),
            seed: overrides.seed.unwrap_or(raw.seed),
            runs,
            map,
            recorded,
            sim_preset,
            sim_overrides,
            slam: raw.slam,
            algorithms,
            figures,
            sweep,
            summary_name: summary,
            paper_tables: raw.output.paper_tables,
        })
    }

    /// The algorithm index of a name.
    pub fn algorithm_index(&self, name: &str) -> Option<usize> {
        self.algorithms.iter().position(|a| a.name == name)
    }
}

/// `[data]`: `reader`, `dir` (relative to the config file's folder, or
/// `--data` relative to the working directory) and the log settings.
fn recorded_data(
    mut t: toml::Table,
    source: &ConfigSource,
    overrides: &Overrides,
) -> Result<RecordedData> {
    let reader = match t.remove("reader") {
        Some(toml::Value::String(r)) if READERS.contains(&r.as_str()) => r,
        Some(v) => {
            return Err(Error::config(
                "data.reader",
                format!("`{v}` is not a reader; known: {}", READERS.join(", ")),
            ));
        }
        None => {
            return Err(Error::config(
                "data.reader",
                format!("missing; known: {}", READERS.join(", ")),
            ));
        }
    };
    let dir = match (t.remove("dir"), overrides.data.as_deref()) {
        (_, Some(d)) => PathBuf::from(d),
        (Some(toml::Value::String(d)), None) => match source {
            ConfigSource::File(cfg) if Path::new(&d).is_relative() => cfg
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map_or_else(|| PathBuf::from(&d), |p| p.join(&d)),
            _ => PathBuf::from(d),
        },
        (Some(v), None) => {
            return Err(Error::config(
                "data.dir",
                format!("expected a directory path string, got `{v}`"),
            ));
        }
        (None, None) => {
            return Err(Error::config(
                "data.dir",
                "missing: the directory of the data set's files (or --data DIR)",
            ));
        }
    };
    Ok(RecordedData {
        reader,
        dir,
        log: t,
    })
}

fn positive(v: usize, field: &str) -> Result<()> {
    if v == 0 {
        Err(Error::config(field, "must be at least 1, got 0"))
    } else {
        Ok(())
    }
}

/// An algorithm name goes into table cells, file rows and seeds: no
/// control character (a newline breaks a row), no leading or trailing
/// whitespace. A `|` is escaped in Markdown cells ([`crate::tables::md_cell`]).
fn check_name(s: &str, field: &str) -> Result<()> {
    if let Some(c) = s.chars().find(|c| c.is_control()) {
        return Err(Error::config(
            field,
            format!(
                "{:?} contains {:?}, which breaks the tables' rows; use another character",
                s, c
            ),
        ));
    }
    if s.trim() != s {
        return Err(Error::config(
            field,
            format!("{s:?} has leading or trailing whitespace"),
        ));
    }
    Ok(())
}

fn nonempty(s: &str, field: &str) -> Result<()> {
    if s.trim().is_empty() {
        Err(Error::config(field, "must not be empty"))
    } else {
        Ok(())
    }
}

fn counts(v: &[usize], field: &str) -> Result<()> {
    if v.is_empty() {
        return Err(Error::config(field, "needs at least one particle count"));
    }
    if let Some(i) = v.iter().position(|&p| p == 0) {
        return Err(Error::config(
            format!("{field}[{i}]"),
            "a particle count must be at least 1, got 0",
        ));
    }
    let set: BTreeSet<_> = v.iter().collect();
    if set.len() != v.len() {
        return Err(Error::config(
            field,
            format!("duplicate particle counts in {v:?}"),
        ));
    }
    Ok(())
}

/// Deserialises an `[algorithms.optimizer]` table: either a typetag table
/// (`type = "de"`, …) or `preset = "NAME"` plus fields overriding the preset.
/// Unknown fields are errors (checked by re-serialising the result), and the
/// optimiser's own `validate()` runs; every error is prefixed with `field`.
pub fn parse_optimizer(mut table: toml::Table, field: &str) -> Result<Box<dyn WeightOptimizer>> {
    let full = match table.remove("preset") {
        Some(toml::Value::String(name)) => {
            if table.contains_key("type") {
                return Err(Error::config(
                    format!("{field}.type"),
                    "give either `preset` or `type`, not both",
                ));
            }
            let base = metapf::optim::presets::by_name(&name)
                .map_err(|e| rename(e, &format!("{field}.preset")))?;
            let mut base = to_table(&base, field)?;
            merge_tables(&mut base, table.clone());
            base
        }
        Some(v) => {
            return Err(Error::config(
                format!("{field}.preset"),
                format!("expected a preset name, got `{v}`"),
            ));
        }
        None => {
            if !table.contains_key("type") {
                return Err(Error::config(
                    format!("{field}.type"),
                    format!(
                        "missing: name an optimiser type or a preset ({})",
                        metapf::optim::presets::NAMES.join(", ")
                    ),
                ));
            }
            table.clone()
        }
    };
    // metapf's optimiser config reader deserialises and validates, naming fields
    let text = toml::to_string(&full).map_err(|e| Error::config(field, e.to_string()))?;
    let opt = metapf::optim::config::from_toml_str(&text).map_err(|e| prefix(e, field, ""))?;
    check_known(&table, &to_table(&opt, field)?, field)?;
    Ok(opt)
}

/// Deserialises a TOML table; a failure is a config error naming the field
/// path (`sim.sigma_v`, `algorithms[1].runs`) below `field`, as
/// `serde_path_to_error` records it.
pub fn from_table<T: serde::de::DeserializeOwned>(table: toml::Table, field: &str) -> Result<T> {
    serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        let path = [field, path.as_str()]
            .into_iter()
            .filter(|p| !p.is_empty() && *p != ".")
            .collect::<Vec<_>>()
            .join(".");
        // toml appends the keys (`in `sim``) on lines of their own; the path
        // says that, so the first line is kept
        let message = e.into_inner().message().to_string();
        Error::config(
            path,
            clip_message(message.lines().next().unwrap_or_default()),
        )
    })
}

/// Serialises any config value to a TOML table.
pub fn to_table<T: serde::Serialize + ?Sized>(v: &T, field: &str) -> Result<toml::Table> {
    toml::Table::try_from(v)
        .map_err(|e| Error::config(field, format!("cannot be written as TOML: {e}")))
}

/// Deep-merges `over` into `base` (tables recursively, other values replaced).
pub fn merge_tables(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Fails on a key of `user` that does not appear in `known` (the
/// re-serialised result), naming it and listing the known keys.
pub fn check_known(user: &toml::Table, known: &toml::Table, field: &str) -> Result<()> {
    for (k, v) in user {
        let path = format!("{field}.{k}");
        match known.get(k) {
            None => {
                let keys: Vec<&str> = known.keys().map(|s| s.as_str()).collect();
                return Err(Error::config(
                    path,
                    format!("unknown field; known fields: {}", keys.join(", ")),
                ));
            }
            Some(toml::Value::Table(kt)) => {
                if let toml::Value::Table(ut) = v {
                    check_known(ut, kt, &path)?;
                }
            }
            Some(toml::Value::Array(ka)) => {
                if let toml::Value::Array(ua) = v {
                    for (i, (u, kk)) in ua.iter().zip(ka).enumerate() {
                        if let (toml::Value::Table(ut), toml::Value::Table(kt)) = (u, kk) {
                            check_known(ut, kt, &format!("{path}[{i}]"))?;
                        }
                    }
                }
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Replaces the field of a config error (other errors become config errors
/// of `field`).
pub fn rename(e: Error, field: &str) -> Error {
    match e {
        Error::InvalidConfig { reason, .. } => Error::config(field, reason),
        other => Error::config(field, other.to_string()),
    }
}

/// Prefixes the field of a config error (`field.sub.inner`).
pub fn prefix(e: Error, field: &str, sub: &str) -> Error {
    let join = |inner: &str| {
        [field, sub, inner]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(".")
    };
    match e {
        Error::InvalidConfig {
            field: inner,
            reason,
        } => Error::config(join(&inner), reason),
        other => Error::config(join(""), other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
        name = "t"
        runs = 2
        particles = [5, 10]
        sim = { preset = "paper" }
        [[algorithms]]
        name = "A"
        paper_robot_rmse = [1.0, 2.0]
    "#;

    fn load(text: &str) -> Result<Experiment> {
        Experiment::from_toml(
            ConfigSource::Builtin("t".into()),
            text,
            &Overrides::default(),
        )
    }

    /// The error of `BASE` with `from` replaced by `to`.
    fn err_of(from: &str, to: &str) -> Error {
        assert!(BASE.contains(from), "{from}");
        load(&BASE.replace(from, to)).unwrap_err()
    }

    fn field(e: &Error) -> String {
        match e {
            Error::InvalidConfig { field, .. } => field.clone(),
            Error::File { reason, .. } => reason.clone(),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn an_estimator_without_particles_takes_no_particle_count() {
        let ekf = BASE.to_string() + "[[algorithms]]\nname = \"E\"\nfilter = \"ekf-slam\"\n";
        let e = load(&ekf).unwrap();
        assert_eq!(e.algorithms[1].particles, vec![1]);
        assert!(e.algorithms[1].particle_free());
        assert_eq!(e.algorithms[0].particles, vec![5, 10]);
        let given = ekf + "particles = [1]\n";
        let err = load(&given).unwrap_err();
        assert_eq!(field(&err), "algorithms[1].particles");
        assert!(err.to_string().contains("has no particles"), "{err}");
    }

    #[test]
    fn baselines_and_per_axis_bounds_are_checked_by_name() {
        let two = BASE.to_string() + "[[algorithms]]\nname = \"B\"\nparticles = [40, 90]\n";
        let ok = two.replace(
            "paper_robot_rmse = [1.0, 2.0]",
            "paper_robot_rmse = [1.0, 2.0]\nbaseline = \"B\"\npaper_max_pe = { particles = 10, robot = [1.0, 0.5], landmark = [2.0, 1.0] }",
        );
        let e = load(&ok).unwrap();
        assert_eq!(e.algorithms[0].baseline, Some(1));
        assert_eq!(
            e.algorithms[0].paper_max_pe.as_ref().unwrap().robot,
            [1.0, 0.5]
        );
        let bad = |from: &str, to: &str| {
            assert!(ok.contains(from), "{from}");
            field(&load(&ok.replace(from, to)).unwrap_err())
        };
        assert_eq!(
            bad("baseline = \"B\"", "baseline = \"C\""),
            "algorithms[0].baseline"
        );
        assert_eq!(
            bad("baseline = \"B\"", "baseline = \"A\""),
            "algorithms[0].baseline"
        );
        assert_eq!(bad("[40, 90]", "[40]"), "algorithms[0].baseline");
        assert_eq!(
            bad("particles = 10, robot", "particles = 7, robot"),
            "algorithms[0].paper_max_pe.particles"
        );
        assert_eq!(
            bad("robot = [1.0, 0.5]", "robot = [1.0, -0.5]"),
            "algorithms[0].paper_max_pe"
        );
    }

    #[test]
    fn base_config_loads() {
        let e = load(BASE).unwrap();
        assert_eq!((e.runs, e.seed, e.algorithms.len()), (2, 1, 1));
        assert_eq!(e.algorithms[0].filter, "fastslam2");
        assert_eq!(e.map, MapSource::Builtin);
    }

    #[test]
    fn every_bad_value_names_its_field() {
        assert_eq!(field(&err_of("runs = 2", "runs = 0")), "runs");
        assert_eq!(field(&err_of("[5, 10]", "[5, 0]")), "particles[1]");
        assert_eq!(field(&err_of("[5, 10]", "[]")), "particles");
        assert_eq!(field(&err_of("[5, 10]", "[5, 5]")), "particles");
        assert_eq!(
            field(&err_of("[1.0, 2.0]", "[1.0]")),
            "algorithms[0].paper_robot_rmse"
        );
        assert_eq!(
            field(&err_of("[1.0, 2.0]", "[1.0, -2.0]")),
            "algorithms[0].paper_robot_rmse"
        );
        assert_eq!(
            field(&err_of("{ preset = \"paper\" }", "{ loops = 1 }")),
            "sim.preset"
        );
        assert_eq!(field(&err_of("runs = 2", "runs = 2\nrunz = 3")), "runz");
        assert_eq!(field(&err_of("runs = 2", "runs = \"two\"")), "runs");
        let e = err_of(
            "paper_robot_rmse = [1.0, 2.0]",
            "paper_robot_rmse = [1.0, \"x\"]",
        );
        assert_eq!(field(&e), "algorithms[0].paper_robot_rmse[1]");
        let dup = BASE.to_string() + "[[algorithms]]\nname = \"A\"\n";
        assert_eq!(field(&load(&dup).unwrap_err()), "algorithms[1].name");
        let fig = BASE.to_string() + "[figures]\nparticles = 7\n";
        assert_eq!(field(&load(&fig).unwrap_err()), "figures.particles");
        let fig = BASE.to_string() + "[figures]\nparticles = 5\nrun = 2\n";
        assert_eq!(field(&load(&fig).unwrap_err()), "figures.run");
        let sw = BASE.to_string() + "[sweep]\nparticles = [5]\nruns = 1\nalgorithms = [\"Z\"]\n";
        assert_eq!(field(&load(&sw).unwrap_err()), "sweep.algorithms");
        let out = BASE.to_string() + "[output]\nsummary = \"table2\"\n";
        assert_eq!(field(&load(&out).unwrap_err()), "output.summary");
        let seed = BASE.to_string() + "[slam]\nseed = 3\n";
        assert_eq!(field(&load(&seed).unwrap_err()), "slam.seed");
    }

    #[test]
    fn sim_and_slam_tables_name_the_field() {
        let mut t = to_table(&metapf::slam::simulation::sim::SimConfig::default(), "sim").unwrap();
        t.insert("speed".into(), toml::Value::String("fast".into()));
        let e = from_table::<metapf::slam::simulation::sim::SimConfig>(t, "sim").unwrap_err();
        assert_eq!(field(&e), "sim.speed");
        assert!(e.to_string().contains("\"fast\""), "{e}");
    }

    #[test]
    fn optimizer_tables_are_checked() {
        let with = |t: &str| BASE.to_string() + "[algorithms.optimizer]\n" + t + "\n";
        let e = load(&with("type = \"de\"\nf = nan")).unwrap_err();
        assert_eq!(field(&e), "algorithms[0].optimizer.f");
        assert!(e.to_string().contains("got NaN"), "{e}");
        assert!(
            load(&with("type = \"none\"")).unwrap().algorithms[0]
                .optimizer
                .is_some()
        );
        assert!(
            load(&with("preset = \"none\"")).unwrap().algorithms[0]
                .optimizer
                .is_some()
        );
        let e = load(&with("type = \"no-such-optimiser\"")).unwrap_err();
        assert_eq!(field(&e), "algorithms[0].optimizer.type");
        assert!(e.to_string().contains("no-such-optimiser"), "{e}");
        assert_eq!(
            field(&load(&with("preset = \"nope\"")).unwrap_err()),
            "algorithms[0].optimizer.preset"
        );
        assert_eq!(
            field(&load(&with("np = 3")).unwrap_err()),
            "algorithms[0].optimizer.type"
        );
        assert_eq!(
            field(&load(&with("preset = \"none\"\ntype = \"none\"")).unwrap_err()),
            "algorithms[0].optimizer.type"
        );
        // a preset with overrides
        let de = load(&with(
            "preset = \"de-fastslam\"\ng_max = 7\nearly_stop = { tolerance = 1e-6, patience = 3 }",
        ))
        .unwrap();
        let t = to_table(de.algorithms[0].optimizer.as_ref().unwrap(), "x").unwrap();
        assert_eq!(t["g_max"].as_integer(), Some(7));
        assert_eq!(t["early_stop"]["patience"].as_integer(), Some(3));
        assert_eq!(t["np"].as_integer(), Some(10), "the preset's NP is kept");
        let e = load(&with("preset = \"de-fastslam\"\npatiense = 3")).unwrap_err();
        assert_eq!(field(&e), "algorithms[0].optimizer.patiense");
        let e = load(&with(
            "preset = \"mde-fastslam2\"\nearly_stop = { tolerance = 0.0, patience = 0 }",
        ))
        .unwrap_err();
        assert_eq!(field(&e), "algorithms[0].optimizer.early_stop.patience");
        let e = load(&with("preset = \"de-fastslam\"\nnp = 0")).unwrap_err();
        assert!(field(&e).starts_with("algorithms[0].optimizer.np"), "{e}");
    }

    #[test]
    fn overrides_apply_and_cap() {
        let text = BASE.to_string() + "[sweep]\nparticles = [5]\nruns = 5\n";
        let o = Overrides {
            runs: Some(3),
            seed: Some(9),
            map: None,
            data: None,
        };
        let e = Experiment::from_toml(ConfigSource::Builtin("t".into()), &text, &o).unwrap();
        assert_eq!((e.runs, e.seed, e.sweep.unwrap().runs), (3, 9, 3));
        let o = Overrides {
            runs: Some(0),
            ..Overrides::default()
        };
        let e = Experiment::from_toml(ConfigSource::Builtin("t".into()), BASE, &o).unwrap_err();
        assert_eq!(field(&e), "--runs");
        let o = Overrides {
            map: Some("/no/such/map.mat".into()),
            ..Overrides::default()
        };
        let e = Experiment::from_toml(ConfigSource::Builtin("t".into()), BASE, &o).unwrap();
        assert_eq!(field(&e.check_map_file().unwrap_err()), "--map");
    }

    #[test]
    fn builtin_configs_parse() {
        for (name, _) in BUILTIN {
            let src = ConfigSource::parse(name);
            assert_eq!(ConfigSource::from_label(&src.label()), src);
            Experiment::load(&src, &Overrides::default()).unwrap();
        }
        assert_eq!(
            ConfigSource::parse("x.toml"),
            ConfigSource::File("x.toml".into())
        );
    }
}
