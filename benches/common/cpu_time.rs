//! A criterion measurement that reads the process's CPU time instead of the
//! wall clock, so a benchmark on a machine shared with other jobs measures
//! the work done, not the time spent waiting for a core. Reported beside the
//! wall-clock numbers; it does not remove slow-downs from a busy sibling
//! hyperthread or shared caches.

use criterion::Throughput;
use criterion::measurement::{Measurement, ValueFormatter, WallTime};

/// Process CPU time (all threads, user + system), in nanoseconds.
#[derive(Debug, Clone, Copy, Default)]
pub struct CpuTime;

#[cfg(target_os = "linux")]
fn cpu_now_ns() -> u64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock_id: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_PROCESS_CPUTIME_ID: i32 = 2;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec (time_t and long are 64-bit
    // on the 64-bit Linux targets this is compiled for).
    let rc = unsafe { clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_PROCESS_CPUTIME_ID) failed");
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(not(target_os = "linux"))]
fn cpu_now_ns() -> u64 {
    // no portable CPU clock in std: fall back to the wall clock
    use std::sync::OnceLock;
    use std::time::Instant;
    static START: OnceLock<Instant> = OnceLock::new();
    START.get_or_init(Instant::now).elapsed().as_nanos() as u64
}

/// Formats like criterion's wall-clock measurement (values in ns).
struct NsFormatter;

impl ValueFormatter for NsFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        WallTime.formatter().scale_values(typical, values)
    }
    fn scale_throughputs(&self, typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        WallTime.formatter().scale_throughputs(typical, t, values)
    }
    fn scale_for_machines(&self, values: &mut [f64]) -> &'static str {
        WallTime.formatter().scale_for_machines(values)
    }
}

impl Measurement for CpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        cpu_now_ns()
    }
    fn end(&self, start: u64) -> u64 {
        cpu_now_ns().saturating_sub(start)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NsFormatter
    }
}

/// Defines the bench's `main`: `$bench(c, $name)` on the wall clock, then
/// `$bench(c, "cpu/" + $name)` on process CPU time ([`CpuTime`]), where
/// `$bench` is generic over criterion's `Measurement`.
macro_rules! wall_and_cpu_main {
    ($bench:ident, $name:literal) => {
        fn wall(c: &mut criterion::Criterion) {
            $bench(c, $name);
        }

        fn cpu(c: &mut criterion::Criterion<$crate::common::cpu_time::CpuTime>) {
            $bench(c, concat!("cpu/", $name));
        }

        criterion::criterion_group!(wall_clock, wall);
        criterion::criterion_group! {
            name = cpu_time;
            config = criterion::Criterion::default()
                .with_measurement($crate::common::cpu_time::CpuTime);
            targets = cpu
        }
        criterion::criterion_main!(wall_clock, cpu_time);
    };
}
pub(crate) use wall_and_cpu_main;
