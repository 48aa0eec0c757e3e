//! COCO's noiseless BBOB suite through the COCO project's own bindings
//! (`coco-rs`): the functions, instances, optimal values and search box are
//! COCO's, not re-implemented here.

use metapf::{Error, Result};
use std::sync::{Mutex, MutexGuard, Once, PoisonError};

/// The dimensions COCO defines the BBOB suite in.
pub const DIMENSIONS: [usize; 6] = [2, 3, 5, 10, 20, 40];
/// BBOB's function count (f1 … f24).
pub const FUNCTIONS: usize = 24;

/// COCO's search box of every BBOB problem, `[-5, 5]^D`.
pub const BOX: (f64, f64) = (-5.0, 5.0);

static QUIET: Once = Once::new();
static COCO: Mutex<()> = Mutex::new(());

/// Holds COCO's C library for the caller alone. The library formats every
/// problem and observer name in one static buffer (`coco_vstrdupf`), so two
/// threads building problems at once can corrupt each other's names, and
/// COCO then ends the process. Building, dropping and logging hold this
/// lock; evaluating an unlogged problem does not need it.
pub fn coco_lock() -> MutexGuard<'static, ()> {
    COCO.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Checks one problem's coordinates before COCO sees them (COCO ends the
/// process on a bad suite option instead of returning an error).
pub fn check(function: usize, dimension: usize, instance: usize) -> Result<()> {
    if !(1..=FUNCTIONS).contains(&function) {
        return Err(Error::config(
            "bbob.functions",
            format!("f{function} is not a BBOB function: they are 1 to {FUNCTIONS}"),
        ));
    }
    if !DIMENSIONS.contains(&dimension) {
        return Err(Error::config(
            "bbob.dimensions",
            format!("COCO defines BBOB in dimensions {DIMENSIONS:?}, not {dimension}"),
        ));
    }
    if instance == 0 {
        return Err(Error::config(
            "bbob.instances",
            "instances are numbered from 1",
        ));
    }
    Ok(())
}

/// Calls `body` with BBOB function `function`, instance `instance` in
/// dimension `dimension`, its objective and its optimal value `f_opt`.
pub fn with_problem<T>(
    function: usize,
    dimension: usize,
    instance: usize,
    body: impl FnOnce(&mut dyn FnMut(&[f64]) -> f64, f64) -> T,
) -> Result<T> {
    with_logged_problem(function, dimension, instance, None, body)
}

/// [`with_problem`] with COCO's `observer` (its logger) attached to the
/// problem, when given: every evaluation is logged in COCO's data format.
pub fn with_logged_problem<T>(
    function: usize,
    dimension: usize,
    instance: usize,
    observer: Option<&mut coco_rs::Observer>,
    body: impl FnOnce(&mut dyn FnMut(&[f64]) -> f64, f64) -> T,
) -> Result<T> {
    check(function, dimension, instance)?;
    let logged = observer.is_some();
    // declared first, so on an early return it is released last
    let guard = coco_lock();
    // COCO prints an info line per suite; warnings and errors still show
    QUIET.call_once(|| coco_rs::LogLevel::Warning.set());
    let mut suite = coco_rs::Suite::new(
        coco_rs::suite::Name::Bbob,
        &format!("instances: {instance}"),
        &format!("dimensions: {dimension} function_indices: {function}"),
    )
    .ok_or_else(|| {
        Error::config(
            "bbob",
            format!("COCO built no suite for f{function}, D = {dimension}, instance {instance}"),
        )
    })?;
    let mut problem = suite.next_problem(observer).ok_or_else(|| {
        Error::config(
            "bbob",
            format!("COCO has no problem f{function}, D = {dimension}, instance {instance}"),
        )
    })?;
    let f_opt = problem.best_value();
    // a logger writes as the problem is evaluated: it keeps the lock
    let guard = if logged {
        Some(guard)
    } else {
        drop(guard);
        None
    };
    let mut y = [0.0];
    let mut f = |x: &[f64]| {
        problem.evaluate_function(x, &mut y);
        y[0]
    };
    let out = body(&mut f, f_opt);
    let _guard = guard.unwrap_or_else(coco_lock);
    // the problem goes before the suite, and with it the logger's last lines
    drop(problem);
    drop(suite);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// f1 is the sphere `‖x − x_opt‖² + f_opt`: it is `f_opt` nowhere we
    /// can guess, but it is at least `f_opt` everywhere and grows
    /// quadratically along any line.
    #[test]
    fn f1_is_a_shifted_sphere() {
        with_problem(1, 2, 1, |f, f_opt| {
            let a = f(&[0.0, 0.0]) - f_opt;
            let b = f(&[1.0, 0.0]) - f_opt;
            let c = f(&[2.0, 0.0]) - f_opt;
            let m = f(&[-1.0, 0.0]) - f_opt;
            assert!(a >= 0.0 && b >= 0.0 && c >= 0.0);
            // second difference of a quadratic with unit curvature per axis is 2·h²
            assert!(
                ((c - 2.0 * b + a) - 2.0).abs() < 1e-9,
                "{}",
                c - 2.0 * b + a
            );
            assert!(((b - 2.0 * a + m) - 2.0).abs() < 1e-9);
        })
        .unwrap();
    }

    #[test]
    fn instances_differ_and_repeat() {
        let v = |i| with_problem(3, 5, i, |f, _| f(&[0.5; 5])).unwrap();
        assert_ne!(v(1), v(2));
        assert_eq!(v(1).to_bits(), v(1).to_bits());
    }

    #[test]
    fn bad_coordinates_are_errors_not_exits() {
        assert!(check(25, 2, 1).unwrap_err().to_string().contains("f25"));
        assert!(
            check(1, 4, 1)
                .unwrap_err()
                .to_string()
                .contains("bbob.dimensions")
        );
        assert!(
            check(1, 2, 0)
                .unwrap_err()
                .to_string()
                .contains("bbob.instances")
        );
    }
}
