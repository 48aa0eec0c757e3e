//! Sizes checked against the machine's memory before anything is
//! allocated: a particle count, a map or a number of runs whose memory (a
//! lower bound the caller estimates) exceeds what the machine has is
//! refused with an error that names the field, instead of ending in an
//! allocation failure hours into a run.

use crate::error::{Error, Result};
use std::fmt::Display;

/// The machine's physical memory in bytes: Linux's `MemTotal`; elsewhere
/// 1 TiB (so only absurd sizes are refused).
pub fn machine_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("MemTotal:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(1 << 40, |kb| kb * 1024)
}

/// `bytes` in decimal units, one decimal: `12.3 GB`.
///
/// ```
/// assert_eq!(metapf::memory::show_bytes(999), "999.0 B");
/// assert_eq!(metapf::memory::show_bytes(16_000_000_000_000_000), "16.0 PB");
/// ```
pub fn show_bytes(bytes: u128) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    format!("{v:.1} {}", units[u])
}

/// Refuses `field` (= `value`) when it needs at least `bytes` (`why` says
/// how that bound was estimated) and the machine has less: the error names
/// the field and both amounts.
///
/// ```
/// use metapf::memory::fits;
/// assert!(fits("particles", 10, 240, "24 bytes a particle").is_ok());
/// let e = fits("particles", u64::MAX, u128::MAX, "24 bytes a particle").unwrap_err();
/// assert!(e.to_string().contains("particles"));
/// ```
pub fn fits(field: &str, value: impl Display, bytes: u128, why: &str) -> Result<()> {
    let have = machine_memory() as u128;
    if bytes > have {
        return Err(Error::config(
            field,
            format!(
                "{value} needs at least {} of memory ({why}), more than this machine's {}",
                show_bytes(bytes),
                show_bytes(have)
            ),
        ));
    }
    Ok(())
}
