//! Bad input is refused before anything is written, with a message naming
//! the field, the value and what to change: a course with no length
//! (case 8 of issue 28), sizes beyond the machine's memory (case 9).

mod common;

use common::*;
use paper_repro::{output, run};

/// Case 8: a map whose only waypoint is the start point is an error naming
/// the likely cause (not NaN results, and not `selection_phase`).
#[test]
fn case8_a_course_with_no_length_is_an_error_naming_the_cause() {
    let base = tmp("validation", "case8");
    let lm = base.join("m_landmarks.csv");
    std::fs::write(&lm, "x,y\n10,10\n20,5\n").unwrap();
    std::fs::write(base.join("m_waypoints.csv"), "x,y\n0,0\n").unwrap();
    let out = base.join("out");
    // quick has MDE with a selection phase counted in filter steps
    let mut o = quick(&out);
    o.overrides.map = Some(lm.display().to_string());
    let e = run(&o).unwrap_err().to_string();
    assert!(
        e.contains("--map") && e.contains("the course has no length"),
        "{e}"
    );
    assert!(!e.contains("selection_phase"), "{e}");
    assert!(!out.exists() && !output::staging_dir(&out).unwrap().exists());
}

/// Case 9: particles, `np` and runs are bounded by the machine's memory
/// before any allocation, the error naming the field and the estimate.
#[test]
fn case9_sizes_beyond_the_machine_are_refused_before_allocation() {
    let base = tmp("validation", "case9");
    let quick_text = builtin("quick");
    for (from, to, field) in [
        (
            "particles = [5, 10]",
            "particles = [1000000000000, 10]",
            "algorithms[0].particles",
        ),
        (
            "g_max = 4\n",
            "g_max = 4\nnp = 1000000000000\n",
            "algorithms[1].optimizer.np",
        ),
        ("runs = 2", "runs = 1000000000", "runs"),
    ] {
        assert!(quick_text.contains(from));
        let cfg = base.join("c.toml");
        std::fs::write(&cfg, quick_text.replacen(from, to, 1)).unwrap();
        let out = base.join("out");
        let mut o = quick(&out);
        o.config = paper_repro::config::ConfigSource::File(cfg);
        o.overrides.runs = None;
        let e = run(&o).unwrap_err().to_string();
        assert!(
            e.contains(&format!("`{field}`"))
                && e.contains("needs at least")
                && e.contains("of memory")
                && e.contains("this machine's"),
            "{field}: {e}"
        );
        assert!(!out.exists() && !output::staging_dir(&out).unwrap().exists());
    }
    // --runs names the option
    let mut o = quick(&base.join("out"));
    o.overrides.runs = Some(1_000_000_000);
    let e = run(&o).unwrap_err().to_string();
    assert!(e.contains("`--runs`") && e.contains("of memory"), "{e}");
}

fn exp_of(text: &str) -> metapf::Result<paper_repro::config::Experiment> {
    paper_repro::config::Experiment::from_toml(
        paper_repro::config::ConfigSource::Builtin("t".into()),
        text,
        &paper_repro::record::Overrides::default(),
    )
}

const SMALL: &str = "name = \"t\"\nruns = 1\nparticles = [5]\n[sim]\npreset = \"paper\"\n[[algorithms]]\nname = \"A\"\n";

/// Seeds above 2⁶³ − 1 (which the command line takes) are written as
/// strings; the TOML error for a larger integer says so.
#[test]
fn seeds_above_the_toml_integer_range_are_taken_as_strings() {
    let e = exp_of(&format!("seed = \"18446744073709551615\"\n{SMALL}")).unwrap();
    assert_eq!(e.seed, u64::MAX);
    let e = exp_of(&format!("seed = 18446744073709551615\n{SMALL}"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("as a string") && e.contains("seed ="), "{e}");
    let e = exp_of(&format!("seed = -3\n{SMALL}"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`seed`") && e.contains("negative"), "{e}");
}

/// A noise standard deviation whose variance underflows is refused by
/// field before any job (it used to fail in the first job without naming
/// `sim.sigma_r`).
#[test]
fn a_noise_whose_variance_underflows_names_its_field() {
    let exp = exp_of(&SMALL.replace("preset = \"paper\"", "preset = \"paper\"\nsigma_r = 1e-200"))
        .unwrap();
    let e = paper_repro::execute::prepare(&exp).unwrap_err().to_string();
    assert!(e.contains("`sim.sigma_r`") && e.contains("1e-200"), "{e}");
}

/// A config's relative `map` is taken from the config file's folder, not
/// the working directory.
#[test]
fn a_relative_map_is_taken_from_the_config_folder() {
    let base = tmp("validation", "relmap");
    let sub = base.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    std::fs::write(sub.join("m_landmarks.csv"), "x,y\n20,5\n").unwrap();
    std::fs::write(sub.join("m_waypoints.csv"), "x,y\n40,0\n40,40\n0,40\n0,0\n").unwrap();
    let cfg = sub.join("c.toml");
    std::fs::write(&cfg, format!("map = \"m_landmarks.csv\"\n{SMALL}")).unwrap();
    let src = paper_repro::config::ConfigSource::File(cfg);
    let exp =
        paper_repro::config::Experiment::load(&src, &paper_repro::record::Overrides::default())
            .unwrap();
    assert_eq!(
        exp.map,
        paper_repro::config::MapSource::File(sub.join("m_landmarks.csv"))
    );
    paper_repro::execute::prepare(&exp).unwrap();
}

/// A TOML error on a 400 kB line is a short message.
#[test]
fn an_error_on_a_huge_line_is_short() {
    let long = format!("description = \"{}\" junk\n{SMALL}", "x".repeat(400_000));
    let e = exp_of(&long).unwrap_err().to_string();
    assert!(
        e.len() < 4_000 && e.contains("more characters"),
        "{} bytes",
        e.len()
    );
}

/// A MATLAB v7.3 (HDF5) map is named as such, with what to do.
#[test]
fn a_v73_mat_file_says_what_it_is() {
    let base = tmp("validation", "v73");
    let p = base.join("m.mat");
    let mut bytes = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2026 HDF5 schema 1.00 .".to_vec();
    bytes.resize(512, b' ');
    bytes.extend_from_slice(b"\x89HDF\r\n\x1a\n");
    bytes.resize(2048, 0);
    std::fs::write(&p, bytes).unwrap();
    let mut o = quick(&base.join("out"));
    o.overrides.map = Some(p.display().to_string());
    let e = run(&o).unwrap_err().to_string();
    assert!(
        e.contains("m.mat") && e.contains("v7.3") && e.contains("-v7"),
        "{e}"
    );
}

/// Algorithm names that would break a table's row are refused, names
/// differing only in whitespace are one name, and a `|` (the built-in
/// readings' separator) is kept and escaped in Markdown cells.
#[test]
fn algorithm_names_that_break_tables_or_differ_in_whitespace_are_refused() {
    let e = exp_of(&SMALL.replace("name = \"A\"", "name = \"A | b\"")).unwrap();
    assert_eq!(e.algorithms[0].name, "A | b");
    let t = paper_repro::tables::Table {
        header: vec!["name".into(), "v".into()],
        titles: vec!["Name".into(), "V".into()],
        rows: vec![vec![e.algorithms[0].name.clone(), "1".into()]],
    };
    let md = t.markdown();
    let row = md.lines().nth(2).unwrap();
    assert_eq!(row, "| A \\| b | 1 |", "{md}");
    // three unescaped `|`: two columns
    assert_eq!(row.replace("\\|", "").matches('|').count(), 3, "{md}");
    for bad in ["A\\nB", " A"] {
        let e = exp_of(&SMALL.replace("name = \"A\"", &format!("name = \"{bad}\"")))
            .unwrap_err()
            .to_string();
        assert!(e.contains("algorithms[0].name"), "{bad}: {e}");
    }
    let two = SMALL.replace("name = \"A\"", "name = \"X  Y\"") + "[[algorithms]]\nname = \"X Y\"\n";
    let e = exp_of(&two).unwrap_err().to_string();
    assert!(
        e.contains("algorithms[1].name") && e.contains("duplicate"),
        "{e}"
    );
}

/// A merge missing most of 100 000 shards says so in a short message.
#[test]
fn missing_shards_are_listed_briefly() {
    let base = tmp("validation", "shards");
    let s = base.join("s1");
    let mut o = quick(&s);
    o.shard = Some(paper_repro::jobs::Shard { k: 1, n: 100_000 });
    run(&o).unwrap();
    let e = paper_repro::merge::merge(&[s], &base.join("m"))
        .unwrap_err()
        .to_string();
    assert!(
        e.len() < 1_000 && e.contains("99989 more"),
        "{} bytes: {e}",
        e.len()
    );
}
