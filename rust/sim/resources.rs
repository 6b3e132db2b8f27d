//! What a run may take from the machine: memory for its result columns, checked before they are
//! allocated, and cooperative cancellation of long loops.
//!
//! A result that cannot fit is a clear [`EmbError::InvalidInput`] naming the argument that sets
//! its size, never an allocation abort. Long loops call a [`Poll`] every [`POLL_EVERY`] units of
//! work (a current-loop period or a sample, ≈ 1–5 µs each); the Python layer's poll checks for
//! Ctrl-C at most every few tens of milliseconds and stops the loop with [`EmbError::Interrupted`].

use crate::error::{EmbError, Result};

/// Called by long loops between units of work; an error ends the loop with that error.
pub type Poll<'a> = dyn FnMut() -> Result<()> + 'a;

/// Units of work between two calls of a [`Poll`].
pub const POLL_EVERY: u64 = 1024;

/// Results up to this size [bytes] are not checked against the memory available.
const ALWAYS_AVAILABLE: u64 = 64 << 20;

/// A poll that never stops anything (pure-Rust callers, tests).
pub fn never() -> impl FnMut() -> Result<()> {
    || Ok(())
}

/// Check that `rows` rows of `bytes_per_row` bytes fit in the memory this process can still get;
/// returns `rows` as a usize. `name` is the argument that sets the row count (`duration`, `torque`).
pub fn check_rows(name: &'static str, rows: u64, bytes_per_row: u64) -> Result<usize> {
    let bytes = rows.checked_mul(bytes_per_row).filter(|b| *b <= isize::MAX as u64);
    if bytes.is_some_and(|b| b <= ALWAYS_AVAILABLE) {
        return Ok(rows as usize); // not worth reading /proc (tens of µs) for
    }
    let available = available_memory();
    match (bytes, available) {
        (Some(b), Some(a)) if b <= a => Ok(rows as usize),
        (Some(_), None) => Ok(rows as usize),
        (needed, available) => Err(EmbError::InvalidInput {
            name,
            reason: format!(
                "the result would take {} ({rows} rows of {bytes_per_row} bytes), more than the {} this \
                 process can allocate: shorten the run, lower the record rate, or advance it in chunks",
                needed.map_or_else(|| "more than 2^63 bytes".to_string(), format_bytes),
                available.map_or_else(|| "address space".to_string(), format_bytes),
            ),
        }),
    }
}

fn format_bytes(bytes: u64) -> String {
    let b = bytes as f64;
    match b {
        b if b >= 1e12 => format!("{:.1} TB", b / 1e12),
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        _ => format!("{bytes} B"),
    }
}

/// The memory still available to this process: the smaller of the system's available memory
/// and what the address-space limit (`ulimit -v`) leaves beside the process' present size, where
/// the platform tells (Linux); None elsewhere.
pub fn available_memory() -> Option<u64> {
    let system = proc_field("/proc/meminfo", "MemAvailable:").map(|kb| kb.saturating_mul(1024));
    let limit = std::fs::read_to_string("/proc/self/limits").ok().and_then(|text| {
        let line = text.lines().find(|line| line.starts_with("Max address space"))?;
        line.split_whitespace().nth(3)?.parse::<u64>().ok()
    });
    let size = proc_field("/proc/self/status", "VmSize:").map_or(0, |kb| kb.saturating_mul(1024));
    [system, limit.map(|l| l.saturating_sub(size)), cgroup_headroom()].into_iter().flatten().min()
}

/// What the process' memory cgroup still allows, if it sets a limit: v2 `memory.max` −
/// `memory.current`, or v1 `memory.limit_in_bytes` − `memory.usage_in_bytes` (the cgroup's own
/// folder, or the mount's root where a container shows only its own cgroup there).
fn cgroup_headroom() -> Option<u64> {
    let membership = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let read = |path: String| std::fs::read_to_string(path).ok().and_then(|t| t.trim().parse::<u64>().ok());
    let headroom = |limit: Option<u64>, usage: Option<u64>| Some(limit?.saturating_sub(usage?));
    for line in membership.lines() {
        if let Some(path) = line.strip_prefix("0::") {
            let folder = format!("/sys/fs/cgroup{}", path.trim());
            // "max" (no limit) does not parse: no headroom to report.
            if let Some(h) = headroom(read(format!("{folder}/memory.max")), read(format!("{folder}/memory.current"))) {
                return Some(h);
            }
        } else if let Some(path) = line.split(':').nth(2).filter(|_| line.split(':').nth(1) == Some("memory")) {
            for folder in [format!("/sys/fs/cgroup/memory{}", path.trim()), "/sys/fs/cgroup/memory".to_string()] {
                let limit = read(format!("{folder}/memory.limit_in_bytes"));
                if let Some(h) = headroom(limit, read(format!("{folder}/memory.usage_in_bytes"))) {
                    return Some(h);
                }
            }
        }
    }
    None
}

/// The number of a `key:  N kB` line of a /proc file.
fn proc_field(path: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(path).ok()?;
    let rest = text.lines().find_map(|line| line.strip_prefix(key))?;
    rest.trim().trim_end_matches("kB").trim().parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_result_beyond_memory_is_an_error_naming_the_argument() {
        let error = check_rows("duration", 1_000_000_000_000, 88).unwrap_err();
        let message = error.to_string();
        assert!(
            message.contains("duration") && message.contains("88.0 TB"),
            "{message}"
        );
        assert!(check_rows("torque", u64::MAX, 8).is_err());
        assert_eq!(check_rows("torque", 1000, 48).unwrap(), 1000);
    }

    #[test]
    fn memory_is_known_on_linux() {
        if cfg!(target_os = "linux") {
            assert!(available_memory().is_some_and(|b| b > 1 << 20));
        }
    }
}
