//! Short or inconsistent input is refused with an error naming the file and
//! where: Victoria Park files that end early or are empty, truncated `.mat`
//! maps, a directory given as a map file.

use metapf::dataset::victoria::{self, VictoriaPark};
use metapf::slam::maps::map::Map;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("metapf-checks-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Three consistent synthetic files over `0..secs` s: odometry at 10 Hz,
/// one tree per scan at 5 Hz, GPS at 5 Hz.
fn synthetic(secs: f64) -> [String; 3] {
    let (mut i, mut m, mut g) = (String::new(), String::new(), String::new());
    let mut t = 0.0;
    while t <= secs {
        writeln!(i, "{t:.3} 1.0 0.01").unwrap();
        t += 0.1;
    }
    let mut t = 0.05;
    while t <= secs {
        writeln!(m, "{t:.3} 10.0 1.5 0.3").unwrap();
        writeln!(g, "{t:.3} 1.0 2.0").unwrap();
        t += 0.2;
    }
    [i, m, g]
}

fn write_set(dir: &Path, files: &[String; 3]) {
    for (name, text) in [victoria::INPUTS, victoria::MEASUREMENTS, victoria::GPS]
        .iter()
        .zip(files)
    {
        std::fs::write(dir.join(name), text).unwrap();
    }
}

#[test]
fn victoria_park_files_must_cover_the_same_span() {
    let dir = tmp("vp_span");
    let full = synthetic(60.0);
    write_set(&dir, &full);
    VictoriaPark::load(&dir).unwrap();
    // measurements.dat cut at a line boundary, half-way
    for (k, name) in [victoria::INPUTS, victoria::MEASUREMENTS, victoria::GPS]
        .iter()
        .enumerate()
    {
        let mut files = full.clone();
        let lines: Vec<&str> = full[k].lines().collect();
        files[k] = lines[..lines.len() / 2].join("\n") + "\n";
        write_set(&dir, &files);
        let e = VictoriaPark::load(&dir).unwrap_err().to_string();
        // the file, its last row (= line: the files have no header) and time
        let row = format!("(row {})", lines.len() / 2);
        assert!(
            e.contains(name) && e.contains("ends early") && e.contains(&row) && e.contains("t = "),
            "{name}: {e}"
        );
        // starting late is caught as well
        let mut files = full.clone();
        files[k] = lines[lines.len() / 2..].join("\n") + "\n";
        write_set(&dir, &files);
        let e = VictoriaPark::load(&dir).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("starts late"), "{name}: {e}");
        // an empty file
        let mut files = full.clone();
        files[k] = String::new();
        write_set(&dir, &files);
        let e = VictoriaPark::load(&dir).unwrap_err().to_string();
        assert!(
            e.contains(name) && e.contains("no data rows"),
            "{name}: {e}"
        );
    }
    // a GPS drop-out as long as the cut is not mistaken for one: the cut
    // is allowed when the file has a gap as long inside it
    let mut files = full.clone();
    let lines: Vec<&str> = full[2].lines().collect();
    let n = lines.len();
    let kept: Vec<&str> = lines[..n / 10]
        .iter()
        .chain(&lines[n / 2..n * 3 / 4])
        .copied()
        .collect();
    files[2] = kept.join("\n") + "\n";
    write_set(&dir, &files);
    VictoriaPark::load(&dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_real_measurements_cut_short_are_refused() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/victoria-park");
    if !src.join(victoria::MEASUREMENTS).is_file() {
        eprintln!("skipping: {} not present", src.display());
        return;
    }
    let dir = tmp("vp_real");
    for f in [victoria::INPUTS, victoria::GPS] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(src.join(victoria::MEASUREMENTS)).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let kept = lines.len() * 9 / 10;
    std::fs::write(
        dir.join(victoria::MEASUREMENTS),
        lines[..kept].join("\n") + "\n",
    )
    .unwrap();
    let e = VictoriaPark::load(&dir).unwrap_err().to_string();
    assert!(
        e.contains(victoria::MEASUREMENTS)
            && e.contains("ends early")
            && e.contains(&format!("(row {kept})")),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_truncated_mat_map_says_it_is_truncated() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/example_webmap.mat");
    if !src.is_file() {
        eprintln!("skipping: {} not present", src.display());
        return;
    }
    let bytes = std::fs::read(&src).unwrap();
    Map::from_mat(&src).unwrap();
    let dir = tmp("mat_cut");
    let p = dir.join("cut.mat");
    let (mut truncated, mut boundary) = (0, 0);
    for len in 0..bytes.len() {
        std::fs::write(&p, &bytes[..len]).unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        assert!(e.contains("cut.mat"), "{len}: {e}");
        if len == 0 {
            assert!(e.contains("empty"), "{e}");
        } else if e.contains("not found") {
            // cut exactly between two whole variables: said to look
            // truncated, with the missing variable and where the file ends
            assert!(
                e.contains("looks truncated") && e.contains(&format!("ends at byte {len} ")),
                "{len}: {e}"
            );
            boundary += 1;
        } else {
            // cut inside an element (or the header): says where
            assert!(e.contains(": truncated: "), "{len}: {e}");
            truncated += 1;
        }
    }
    // the element boundaries, walked here from the tags (128-byte header,
    // then 8-byte tag + data padded to 8 bytes; this file is little-endian
    // and uncompressed): every cut at one of them is such a case
    assert_eq!(&bytes[126..128], b"IM");
    let mut cuts = vec![128];
    while *cuts.last().unwrap() < bytes.len() {
        let at = *cuts.last().unwrap();
        let size = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().unwrap()) as usize;
        cuts.push(at + 8 + size.div_ceil(8) * 8);
    }
    assert_eq!(
        cuts.pop(),
        Some(bytes.len()),
        "the walk ends at the file's end"
    );
    assert_eq!(boundary, cuts.len(), "cuts {cuts:?}");
    assert_eq!(truncated, bytes.len() - 1 - boundary);
    for &len in &cuts {
        std::fs::write(&p, &bytes[..len]).unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        let missing = if len == 128 { "lm" } else { "wp" };
        assert!(
            e.contains(&format!("variable `{missing}` not found")) && e.contains("looks truncated"),
            "{len}: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_directory_is_not_a_map() {
    let dir = tmp("map_dir");
    for p in [dir.clone(), dir.join("x.mat")] {
        std::fs::create_dir_all(&p).unwrap();
        let e = Map::load(&p).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
