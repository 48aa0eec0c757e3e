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
