//! The documented limits on what a user can ask for (README, "Limits"), and the memory a run
//! may use. Every tool checks its options against them before any work starts, so an absurd
//! number is a clear error instead of an abort, a stack overflow or a run that never ends.

use crate::error::{Error, Result};

/// Deepest nesting of brackets in a BSDF description (the importer's own limit, listed here
/// with the others).
pub use crate::importer::depth::MAX_NESTING;

/// Most worker threads (`--threads`).
pub const MAX_THREADS: usize = 512;

/// Most pixels of an image (`width × height`).
pub const MAX_PIXELS: usize = 1 << 28;

/// Most BSDF queries of one plot (`samples × width × height`): about an hour of work for a
/// costly model on one core.
pub const MAX_PLOT_QUERIES: u64 = 1 << 36;

/// Address space a worker thread takes besides what it allocates: its stack (2 MB) and the
/// malloc arena glibc reserves for it (64 MB on 64-bit systems), which count against
/// `ulimit -v` as soon as the thread first allocates.
pub const THREAD_RESERVE: u64 = 72 << 20;

/// Longest line of `bbm eval` input, in bytes.
pub const MAX_INPUT_LINE: usize = 4096;

/// A byte count for messages: `6.4 GB`, `512 MB`, `12 kB`.
pub fn format_bytes(n: u64) -> String {
    let units = [(1e12, "TB"), (1e9, "GB"), (1e6, "MB"), (1e3, "kB")];
    for (size, unit) in units {
        if n as f64 >= size {
            return format!("{:.1} {unit}", n as f64 / size);
        }
    }
    format!("{n} bytes")
}

/// The memory this process can still allocate, in bytes, when the system says: the smaller
/// of the memory available (`MemAvailable` of /proc/meminfo) and what the address-space limit
/// (`ulimit -v`) leaves beside what the process maps already. `None` when unknown.
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let available = meminfo
        .as_deref()
        .and_then(|m| kib_field(m, "MemAvailable:"));
    let limits = std::fs::read_to_string("/proc/self/limits").ok();
    let address_space = limits.as_deref().and_then(address_space_limit);
    let status = std::fs::read_to_string("/proc/self/status").ok();
    let mapped = status
        .as_deref()
        .and_then(|s| kib_field(s, "VmSize:"))
        .unwrap_or(0);
    let left = address_space.map(|l| l.saturating_sub(mapped));
    match (available, left) {
        (Some(a), Some(l)) => Some(a.min(l)),
        (a, l) => a.or(l),
    }
}

/// A `Name:   1234 kB` field of a /proc file, in bytes.
fn kib_field(text: &str, name: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(name))?;
    let kib: u64 = line[name.len()..].split_whitespace().next()?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}

/// The soft "Max address space" of /proc/self/limits, in bytes (`None` if unlimited).
fn address_space_limit(limits: &str) -> Option<u64> {
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    line["Max address space".len()..]
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Refuse a run that needs more memory than the system can give (`what` names the run, e.g.
/// "a 40000 x 6000 render"; `hint` says what to change).
pub fn check_memory(what: &str, needed: u64, hint: &str) -> Result<()> {
    check_memory_against(what, needed, available_memory(), hint)
}

fn check_memory_against(what: &str, needed: u64, available: Option<u64>, hint: &str) -> Result<()> {
    match available {
        Some(a) if needed > a => Err(Error::Usage(format!(
            "{what} needs about {} of memory, but only {} is available; {hint}",
            format_bytes(needed),
            format_bytes(a)
        ))),
        _ => Ok(()),
    }
}

/// The worker threads `--threads N` asks for (0: one per core), refused beyond
/// [`MAX_THREADS`].
pub fn check_threads(n: usize) -> Result<usize> {
    if n > MAX_THREADS {
        return Err(Error::Usage(format!(
            "--threads {n} is more than bbm runs ({MAX_THREADS} at most; 0, the default, \
             gives one per core)"
        )));
    }
    Ok(n)
}

/// The number of worker threads a `--threads` value gives.
pub fn resolved_threads(n: usize) -> usize {
    if n > 0 {
        n
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_read_like_a_person_writes_them() {
        assert_eq!(format_bytes(6_442_450_944), "6.4 GB");
        assert_eq!(format_bytes(512_000_000), "512.0 MB");
        assert_eq!(format_bytes(999), "999 bytes");
    }

    #[test]
    fn proc_fields_parse() {
        let meminfo = "MemTotal:       16314452 kB\nMemAvailable:    8000000 kB\n";
        assert_eq!(kib_field(meminfo, "MemAvailable:"), Some(8_192_000_000));
        let limits = "Limit                     Soft Limit           Hard Limit           Units     \n\
                      Max address space         4294967296           unlimited            bytes     \n";
        assert_eq!(address_space_limit(limits), Some(4_294_967_296));
        let open = "Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(address_space_limit(open), None);
    }

    #[test]
    fn memory_beyond_what_is_available_is_refused_with_both_numbers() {
        let e = check_memory_against("a render", 6_400_000_000, Some(4_000_000_000), "shrink it")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("6.4 GB") && e.contains("4.0 GB") && e.contains("shrink it"),
            "{e}"
        );
        assert!(check_memory_against("a render", 1000, Some(4000), "").is_ok());
        assert!(check_memory_against("a render", 1 << 50, None, "").is_ok());
    }

    #[test]
    fn threads_are_bounded() {
        assert_eq!(check_threads(0).unwrap(), 0);
        assert_eq!(check_threads(MAX_THREADS).unwrap(), MAX_THREADS);
        let e = check_threads(1_000_000_000_000).unwrap_err().to_string();
        assert!(e.contains("512 at most"), "{e}");
        assert!(resolved_threads(0) >= 1);
    }
}
