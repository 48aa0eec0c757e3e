//! The job list of an experiment, its seeds, and sharding.
//!
//! A job is one filter run: (algorithm, particle count, run index `k`). The
//! list is the union of the table runs (each algorithm's particle counts ×
//! its runs) and the Fig. 5 sweep (sweep counts × sweep runs), each job once,
//! sorted by (algorithm in config order, particles, run) — the order of
//! `runs.jsonl`.
//!
//! Seeds (common random numbers): the data of run `k` depends only on the
//! base seed `S` and `k`, so every algorithm and particle count in run `k`
//! filters the same simulated log; the filter's own seed depends on
//! `(S, k, particles)` and not on the algorithm, so in run `k` every
//! algorithm with the same particle count draws particle `i`'s proposal at
//! event `t` and the resampling at `t` from the same streams (metapf keys a
//! filter's draws by purpose, event and particle, `metapf::rng::stream`;
//! an optimiser's draws have a purpose of their own). Once an optimiser has
//! moved a particle the shared draws act on different states, so the
//! pairing gains less than it seems (CHANGELOG.md has the CI widths).

use crate::config::Experiment;
use crate::record::{RunRecord, Series};
use metapf::rng::derive_key;
use metapf::{Error, Result};
use std::collections::BTreeMap;

/// Tag of the data-seed derivation.
const TAG_DATA_SEED: u64 = 0xda7a;
/// Tag of the filter-seed derivation.
const TAG_FILTER_SEED: u64 = 0xf117;

/// One filter run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// Position in the full job list (the sharding key).
    pub index: usize,
    /// Index into [`Experiment::algorithms`].
    pub algorithm: usize,
    /// Particle count.
    pub particles: usize,
    /// Run index `k`.
    pub run: usize,
    /// Seed of the simulated data.
    pub data_seed: u64,
    /// Seed of the filter.
    pub filter_seed: u64,
    /// Whether the figures use this run (its [`crate::record::Series`] is kept).
    pub series: bool,
}

/// The data seed of run `k`.
pub fn data_seed(base: u64, k: usize) -> u64 {
    derive_key(base, &[TAG_DATA_SEED, k as u64])
}

/// The filter seed of run `k` with `particles` particles, the same for
/// every algorithm (common random numbers).
pub fn filter_seed(base: u64, k: usize, particles: usize) -> u64 {
    derive_key(base, &[TAG_FILTER_SEED, k as u64, particles as u64])
}

/// The full, sorted job list.
pub fn job_list(exp: &Experiment) -> Vec<Job> {
    let mut jobs = Vec::new();
    for (a, spec) in exp.algorithms.iter().enumerate() {
        // particles -> runs needed
        let mut need: BTreeMap<usize, usize> =
            spec.particles.iter().map(|&p| (p, spec.runs)).collect();
        if let Some(s) = exp.sweep.as_ref().filter(|s| s.algorithms.contains(&a)) {
            for &p in &s.particles {
                let r = need.entry(p).or_insert(0);
                *r = (*r).max(s.runs);
            }
        }
        for (p, runs) in need {
            for k in 0..runs {
                let series = exp
                    .figures
                    .as_ref()
                    .is_some_and(|f| f.algorithms.contains(&a) && f.particles == p && f.run == k);
                jobs.push(Job {
                    index: jobs.len(),
                    algorithm: a,
                    particles: p,
                    run: k,
                    data_seed: data_seed(exp.seed, k),
                    filter_seed: filter_seed(exp.seed, k, p),
                    series,
                });
            }
        }
    }
    jobs
}

/// Puts each record's line at its job's position in `jobs` (the full list or
/// one shard's): `None` where a job has no record. A record that is not one
/// of `jobs`, or appears twice, is an error naming it and `what` (where the
/// records came from).
pub fn place(
    exp: &Experiment,
    jobs: &[Job],
    records: Vec<(RunRecord, String)>,
    what: &str,
) -> Result<Vec<Option<String>>> {
    let index: BTreeMap<_, usize> = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| ((Some(j.algorithm), j.particles, j.run), i))
        .collect();
    let mut placed: Vec<Option<String>> = vec![None; jobs.len()];
    for (r, line) in records {
        let key = (exp.algorithm_index(&r.algorithm), r.particles, r.run);
        let job = format!("`{}` {} particles run {}", r.algorithm, r.particles, r.run);
        let Some(&i) = index.get(&key) else {
            return Err(Error::input(
                what,
                format!("{job} is not a job of this run"),
            ));
        };
        if placed[i].is_some() {
            return Err(Error::input(what, format!("{job} appears twice")));
        }
        let j = &jobs[i];
        if (r.data_seed, r.filter_seed) != (j.data_seed, j.filter_seed) {
            return Err(Error::input(
                what,
                format!(
                    "{job} has data seed {} and filter seed {}, this experiment's are {} and {}: \
                     a record of another experiment (another seed?)",
                    r.data_seed, r.filter_seed, j.data_seed, j.filter_seed
                ),
            ));
        }
        placed[i] = Some(line);
    }
    Ok(placed)
}

/// The series lines in job order (algorithm in config order, particles,
/// run), one per job: of lines for the same job (a job interrupted after its
/// series was journaled, then run again) the last is kept.
pub fn order_series(exp: &Experiment, series: Vec<(Series, String)>) -> Vec<String> {
    let by_job: BTreeMap<_, String> = series
        .into_iter()
        .map(|(s, l)| ((exp.algorithm_index(&s.algorithm), s.particles, s.run), l))
        .collect();
    by_job.into_values().collect()
}

/// Shard `k` of `n` (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard, 1..=n.
    pub k: usize,
    /// Number of shards.
    pub n: usize,
}

impl Shard {
    /// Parses `K/N` with `1 <= K <= N`.
    ///
    /// ```
    /// use paper_repro::jobs::Shard;
    /// assert_eq!(Shard::parse("2/4").unwrap(), Shard { k: 2, n: 4 });
    /// assert!(Shard::parse("0/4").is_err());
    /// assert!(Shard::parse("5/4").is_err());
    /// ```
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = |why: &str| {
            Error::config(
                "--shard",
                format!("`{s}`: {why} (expected K/N with 1 <= K <= N, e.g. 3/8)"),
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(|| bad("no `/`"))?;
        let k: usize = k.trim().parse().map_err(|_| bad("K is not a number"))?;
        let n: usize = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(bad("K out of range"));
        }
        Ok(Shard { k, n })
    }

    /// Whether job `index` of the full list belongs to this shard
    /// (`index % N == K − 1`: round robin, so every shard gets a mix of
    /// cheap and costly jobs).
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }

    /// The jobs of this shard.
    pub fn select(&self, jobs: &[Job]) -> Vec<Job> {
        jobs.iter()
            .filter(|j| self.contains(j.index))
            .cloned()
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ConfigSource, Experiment};
    use crate::record::Overrides;

    const CFG: &str = r#"
        name = "t"
        runs = 3
        particles = [10, 30]
        sim = { preset = "paper" }
        [figures]
        particles = 10
        algorithms = ["A"]
        [sweep]
        particles = [5, 10, 100]
        runs = 2
        [[algorithms]]
        name = "A"
        [[algorithms]]
        name = "B"
        particles = [30]
    "#;

    fn exp() -> Experiment {
        Experiment::from_toml(
            ConfigSource::Builtin("t".into()),
            CFG,
            &Overrides::default(),
        )
        .unwrap()
    }

    #[test]
    fn job_list_is_the_union_of_tables_and_sweep() {
        let jobs = job_list(&exp());
        let keys: Vec<(usize, usize, usize)> = jobs
            .iter()
            .map(|j| (j.algorithm, j.particles, j.run))
            .collect();
        let mut expect = Vec::new();
        for a in 0..2 {
            let mut ps: Vec<(usize, usize)> =
                vec![(5, 2), (10, if a == 0 { 3 } else { 2 }), (100, 2)];
            ps.push((30, 3));
            ps.sort();
            for (p, r) in ps {
                for k in 0..r {
                    expect.push((a, p, k));
                }
            }
        }
        assert_eq!(keys, expect);
        assert!(jobs.iter().enumerate().all(|(i, j)| j.index == i));
        // the only figure run: algorithm A, 10 particles, run 0
        let series: Vec<_> = jobs
            .iter()
            .filter(|j| j.series)
            .map(|j| (j.algorithm, j.particles, j.run))
            .collect();
        assert_eq!(series, vec![(0, 10, 0)]);
    }

    #[test]
    fn algorithms_share_the_data_seed_of_a_run_and_the_filter_seed_of_a_cell() {
        let jobs = job_list(&exp());
        for a in &jobs {
            for b in &jobs {
                assert_eq!(a.run == b.run, a.data_seed == b.data_seed);
                let same = (a.particles, a.run) == (b.particles, b.run);
                assert_eq!(same, a.filter_seed == b.filter_seed);
            }
        }
        assert_ne!(data_seed(1, 0), data_seed(2, 0));
        assert_ne!(filter_seed(1, 0, 10), filter_seed(2, 0, 10));
    }

    #[test]
    fn shards_partition_the_job_list() {
        let jobs = job_list(&exp());
        for n in 1..=5 {
            let mut seen = vec![0; jobs.len()];
            for k in 1..=n {
                for j in (Shard { k, n }).select(&jobs) {
                    seen[j.index] += 1;
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "n = {n}");
        }
        for bad in ["", "1", "a/2", "1/b", "0/3", "4/3", "1/0"] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.to_string().contains("--shard"), "{bad}: {e}");
        }
    }
}
