//! The write path's steps and the test hooks that stop a process at one
//! of them: the crash-consistency tests kill a run at every step (each
//! journaled job, each file written, each step of the commit) and check
//! that the output is then complete or absent, never partial.

use std::path::PathBuf;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Test hook: when set to `N`, the process aborts (no clean-up runs, as if
/// killed) at the `N`-th step of its write path (each journaled job, each
/// file written, each step of the commit; see [`crash_point`]).
pub const ABORT_AT_STEP_ENV: &str = "PAPER_REPRO_ABORT_AT_STEP";
/// Test hook: when set to `STEP:PATH`, the process stops at the write-path
/// step named `STEP`, creates `PATH.reached`, and waits until `PATH` exists.
pub const HOLD_AT_ENV: &str = "PAPER_REPRO_HOLD_AT";
/// Test hook: when set, every write-path step is printed to stderr as
/// `step N: NAME`.
pub const TRACE_STEPS_ENV: &str = "PAPER_REPRO_TRACE_STEPS";

/// A step of the write path: counts it, and applies the test hooks
/// [`ABORT_AT_STEP_ENV`], [`HOLD_AT_ENV`] and [`TRACE_STEPS_ENV`] (no effect
/// when they are not set).
pub fn crash_point(name: &str) {
    struct Hooks {
        abort_at: Option<usize>,
        hold: Option<(String, PathBuf)>,
        trace: bool,
    }
    static STEP: AtomicUsize = AtomicUsize::new(0);
    static HOOKS: OnceLock<Hooks> = OnceLock::new();
    let h = HOOKS.get_or_init(|| Hooks {
        abort_at: std::env::var(ABORT_AT_STEP_ENV)
            .ok()
            .and_then(|v| v.parse().ok()),
        hold: std::env::var(HOLD_AT_ENV).ok().and_then(|v| {
            v.split_once(':')
                .map(|(s, p)| (s.to_string(), PathBuf::from(p)))
        }),
        trace: std::env::var_os(TRACE_STEPS_ENV).is_some(),
    });
    let n = STEP.fetch_add(1, Ordering::SeqCst) + 1;
    if h.trace {
        eprintln!("step {n}: {name}");
    }
    if h.abort_at == Some(n) {
        eprintln!("{ABORT_AT_STEP_ENV}: aborting at step {n} ({name})");
        std::process::abort();
    }
    if let Some((step, path)) = &h.hold
        && step == name
    {
        let mut reached = path.clone().into_os_string();
        reached.push(".reached");
        let _ = std::fs::write(&reached, name);
        while !path.exists() {
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
    }
}
