//! Fuzzing the file readers (proptest): arbitrary bytes, and arbitrary
//! mutations (byte changes, insertions, deletions, truncation) of valid
//! files, fed to the CSV map, `.mat` map, Victoria Park and optimiser-config
//! readers. Each must return, never panic, and an error must name the file.
//!
//! Case counts (kept modest for the default suite; raise [`CASES`]
//! to fuzz longer): 200 per property, 8 properties (1,600 cases).

use metapf::dataset::victoria::{self, VictoriaPark};
use metapf::slam::maps::map::Map;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

/// Cases per property.
const CASES: u32 = 200;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("metapf-fuzz-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One edit of a byte string.
#[derive(Debug, Clone)]
enum Edit {
    Set(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Truncate(usize),
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    let edit = prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Insert(i, b)),
        any::<usize>().prop_map(Edit::Delete),
        any::<usize>().prop_map(Edit::Truncate),
        // structural characters of the formats, more often than chance
        (
            any::<usize>(),
            prop::sample::select(b",\n .-e0x#[]=\"".to_vec())
        )
            .prop_map(|(i, b)| Edit::Set(i, b)),
    ];
    prop::collection::vec(edit, 1..8)
}

fn mutate(valid: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut v = valid.to_vec();
    for e in edits {
        let n = v.len().max(1);
        match *e {
            Edit::Set(i, b) if !v.is_empty() => v[i % n] = b,
            Edit::Insert(i, b) => v.insert(i % (v.len() + 1), b),
            Edit::Delete(i) if !v.is_empty() => {
                v.remove(i % n);
            }
            Edit::Truncate(i) => v.truncate(i % (v.len() + 1)),
            _ => {}
        }
    }
    v
}

/// The reader's result on `bytes` written to `path`: Ok, or an error that
/// names the file.
fn names_file<T>(path: &Path, bytes: &[u8], read: impl Fn(&Path) -> metapf::Result<T>) {
    std::fs::write(path, bytes).unwrap();
    if let Err(e) = read(path) {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            e.to_string().contains(&name),
            "error does not name {name}: {e}"
        );
    }
}

const LANDMARKS: &str = "x,y\n1.5,2.0\n-3,4e1\n10,0.25\n";
const WAYPOINTS: &str = "x,y\n40,0\n40,40\n0,40\n0,0\n";

fn mat_bytes() -> Option<Vec<u8>> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/example_webmap.mat");
    std::fs::read(p).ok()
}

const INPUTS: &str = "0.000 1.0 0.01\n0.025 1.0 0.01\n0.050 1.0 0.02\n0.075 1.0 0.0\n";
const MEAS: &str = "0.010 10.0 1.5 0.3\n0.010 20.0 1.6 0.4\n0.060 30.0 0.5 0.2\n";
const GPS: &str = "0.000 1.0 2.0\n0.020 1.1 2.0\n0.070 1.2 2.0\n";

const OPTIMIZER: &str = r#"
type = "mde"
np = 12
g_max = 20
selection_phase = 5
[[strategies]]
strategy = { type = "best/1" }
f = [0.1, 0.2, 0.3]
cr = [0.8, 0.9, 1.0]
[[strategies]]
strategy = { type = "mean/hdif-ldif" }
f = 0.5
cr = 0.6
"#;

/// The optimiser-config reader: every error is an [`metapf::Error::File`]
/// naming the file (a parsed config that is wrong also names the field).
fn optimizer_case(name: &str, bytes: &[u8]) {
    let p = dir(name).join("o.toml");
    std::fs::write(&p, bytes).unwrap();
    match metapf::optim::config::from_file(&p) {
        Ok(_) => {}
        Err(metapf::Error::File { path, reason, .. }) => {
            assert!(
                path.ends_with("o.toml") && !reason.is_empty(),
                "{path}: {reason}"
            )
        }
        Err(e) => panic!("an error that does not name the file: {e}"),
    }
}

fn victoria_case(name: &str, which: usize, bytes: &[u8]) {
    let d = dir(name);
    for (k, (f, text)) in [
        (victoria::INPUTS, INPUTS),
        (victoria::MEASUREMENTS, MEAS),
        (victoria::GPS, GPS),
    ]
    .iter()
    .enumerate()
    {
        let content = if k == which { bytes } else { text.as_bytes() };
        std::fs::write(d.join(f), content).unwrap();
    }
    if let Err(e) = VictoriaPark::load(&d) {
        let f = [victoria::INPUTS, victoria::MEASUREMENTS, victoria::GPS][which];
        let e = e.to_string();
        // the error names the damaged file, or (a span check) another one
        assert!(
            e.contains(f) || e.contains("ends early") || e.contains("starts late"),
            "{e}"
        );
        assert!(e.contains(".dat"), "{e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn csv_map_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let d = dir("csv_bytes");
        std::fs::write(d.join("m_waypoints.csv"), WAYPOINTS).unwrap();
        names_file(&d.join("m_landmarks.csv"), &bytes, Map::load);
    }

    #[test]
    fn csv_map_mutations(e in edits(), waypoints in any::<bool>()) {
        let d = dir("csv_mut");
        let (target, other, other_text) = if waypoints {
            ("m_waypoints.csv", "m_landmarks.csv", LANDMARKS)
        } else {
            ("m_landmarks.csv", "m_waypoints.csv", WAYPOINTS)
        };
        std::fs::write(d.join(other), other_text).unwrap();
        let valid = if waypoints { WAYPOINTS } else { LANDMARKS };
        let bytes = mutate(valid.as_bytes(), &e);
        std::fs::write(d.join(target), &bytes).unwrap();
        if let Err(err) = Map::load(&d.join("m_landmarks.csv")) {
            prop_assert!(err.to_string().contains(target), "{err}");
        }
    }

    #[test]
    fn mat_map_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        names_file(&dir("mat_bytes").join("m.mat"), &bytes, Map::load);
    }

    #[test]
    fn mat_map_mutations(e in edits()) {
        let Some(valid) = mat_bytes() else { return Ok(()) };
        names_file(&dir("mat_mut").join("m.mat"), &mutate(&valid, &e), Map::load);
    }

    #[test]
    fn victoria_park_arbitrary_bytes(which in 0..3usize, bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        victoria_case("vp_bytes", which, &bytes);
    }

    #[test]
    fn victoria_park_mutations(which in 0..3usize, e in edits()) {
        let valid = [INPUTS, MEAS, GPS][which];
        victoria_case("vp_mut", which, &mutate(valid.as_bytes(), &e));
    }

    #[test]
    fn optimizer_config_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        optimizer_case("opt_bytes", &bytes);
    }

    #[test]
    fn optimizer_config_mutations(e in edits()) {
        optimizer_case("opt_mut", &mutate(OPTIMIZER.as_bytes(), &e));
    }
}
