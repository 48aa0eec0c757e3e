//! What every example's command line shares: `--optimizer NAME|FILE` and
//! the exit status. Included with `#[path = "common/cli.rs"] mod cli;` (and
//! by `tests/examples_cli.rs`, which checks it).
#![allow(dead_code)] // each example uses part of it

use metapf::optim::WeightOptimizer;
use metapf::optim::{config, presets};
use std::fmt::Display;
use std::path::Path;
use std::process::ExitCode;

/// `--optimizer`: a file (`.toml` or `.json`, an optimiser config) when one
/// exists at that path or the argument ends in `.toml`/`.json`, else a
/// preset name (`metapf::optim::presets::by_name`). `none` is no optimiser.
pub fn optimizer(arg: &str) -> metapf::Result<Option<Box<dyn WeightOptimizer>>> {
    let looks_like_file = [".toml", ".json"].iter().any(|e| arg.ends_with(e));
    let opt = if looks_like_file || Path::new(arg).is_file() {
        if arg.ends_with(".json")
            && let Ok(text) = std::fs::read_to_string(arg)
        {
            // TOML refuses a key given twice; JSON readers take the last
            no_duplicate_keys(&text).map_err(|e| metapf::Error::file(arg, e))?;
        }
        // every error of the reader names the file (and the field)
        config::from_file(arg)?
    } else {
        presets::by_name(arg)?
    };
    Ok((opt.name() != "none").then_some(opt))
}

/// The example's exit status: on an error its `Display` text on stderr
/// and status 1.
pub fn exit<E: Display>(result: Result<(), E>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// A clap value parser for counts that must be at least 1 (`--runs`,
/// `--particles`, `--steps`): `0` is refused with a message, not run.
pub fn positive(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(format!("`{s}` is not a count: {e}")),
    }
}

/// Refuses a simulated course with no control step (every waypoint at the
/// start point): every metric of a run on it would be undefined.
pub fn course_has_length(log: &metapf::slam::log::SlamLog, map: &str) -> metapf::Result<()> {
    if log.control_steps() == 0 {
        return Err(metapf::Error::config(
            "--map",
            format!(
                "`{map}`: the course has no length: every waypoint is within reach of the start \
                 point (0, 0), so the run ends before its first control step and every metric \
                 would be undefined; give waypoints away from the start"
            ),
        ));
    }
    Ok(())
}

/// Refuses a JSON text in which an object repeats a key (serde_json would
/// silently keep the last value); the error names the key. Text that is
/// not JSON passes (the reader reports that).
pub fn no_duplicate_keys(text: &str) -> Result<(), String> {
    use serde::de::{Deserializer, MapAccess, SeqAccess, Visitor};
    struct Check(String);
    impl<'de> Visitor<'de> for Check {
        type Value = ();
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("any JSON value")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
            let mut seen = std::collections::BTreeSet::new();
            while let Some(key) = map.next_key::<String>()? {
                let path = if self.0.is_empty() {
                    key.clone()
                } else {
                    format!("{}.{key}", self.0)
                };
                if !seen.insert(key) {
                    return Err(serde::de::Error::custom(format!(
                        "duplicate key `{path}` (JSON readers keep the last value silently)"
                    )));
                }
                map.next_value_seed(Seed(path))?;
            }
            Ok(())
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            let mut i = 0;
            while seq
                .next_element_seed(Seed(format!("{}[{i}]", self.0)))?
                .is_some()
            {
                i += 1;
            }
            Ok(())
        }
        fn visit_bool<E>(self, _: bool) -> Result<(), E> {
            Ok(())
        }
        fn visit_i64<E>(self, _: i64) -> Result<(), E> {
            Ok(())
        }
        fn visit_u64<E>(self, _: u64) -> Result<(), E> {
            Ok(())
        }
        fn visit_f64<E>(self, _: f64) -> Result<(), E> {
            Ok(())
        }
        fn visit_str<E>(self, _: &str) -> Result<(), E> {
            Ok(())
        }
        fn visit_unit<E>(self) -> Result<(), E> {
            Ok(())
        }
    }
    struct Seed(String);
    impl<'de> serde::de::DeserializeSeed<'de> for Seed {
        type Value = ();
        fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
            d.deserialize_any(Check(self.0))
        }
    }
    let mut de = serde_json::Deserializer::from_str(text);
    match serde::de::DeserializeSeed::deserialize(Seed(String::new()), &mut de) {
        Err(e) if e.to_string().contains("duplicate key") => Err(e.to_string()),
        _ => Ok(()),
    }
}
