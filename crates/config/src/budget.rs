//! The memory budget: the most memory one request may need, checked before anything large is allocated.
//!
//! It is, in order: what [`set_memory_budget_bytes`] set (the command line's `--memory-budget`), the environment's
//! `WFIRIS_MEMORY_BUDGET` (`8GiB`, `512 MB`, `2e9`), or half the machine's memory (`MemTotal` of
//! `/proc/meminfo`; 8 GiB where that cannot be read).

use std::sync::atomic::{AtomicU64, Ordering};

/// The budget where the machine's memory cannot be read, bytes.
pub const FALLBACK_BUDGET_BYTES: u64 = 8 << 30;

static BUDGET_BYTES: AtomicU64 = AtomicU64::new(0);

/// A request that would need more memory than the budget.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what}: needs about {}, more than the memory budget of {} (raise it with --memory-budget or \
     WFIRIS_MEMORY_BUDGET)",
    format_bytes(*needed_bytes),
    format_bytes(*budget_bytes)
)]
pub struct BudgetError {
    /// The setting or request at fault.
    pub what: String,
    pub needed_bytes: f64,
    pub budget_bytes: f64,
}

/// Sets the budget for this process (0: back to the environment's or the default).
pub fn set_memory_budget_bytes(bytes: u64) {
    BUDGET_BYTES.store(bytes, Ordering::Relaxed);
}

/// The budget in force, bytes.
pub fn memory_budget_bytes() -> u64 {
    match BUDGET_BYTES.load(Ordering::Relaxed) {
        0 => std::env::var("WFIRIS_MEMORY_BUDGET")
            .ok()
            .and_then(|t| parse_bytes(&t).ok())
            .unwrap_or_else(|| machine_memory_bytes().map_or(FALLBACK_BUDGET_BYTES, |m| m / 2)),
        b => b,
    }
}

fn machine_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Checks that `needed_bytes` (an estimate, computed in floating point so that it cannot overflow) fits the
/// budget; `what` names the request in the error.
pub fn check_memory(what: &str, needed_bytes: f64) -> Result<(), BudgetError> {
    let budget = memory_budget_bytes() as f64;
    if needed_bytes.is_finite() && needed_bytes <= budget {
        Ok(())
    } else {
        Err(BudgetError {
            what: what.to_string(),
            needed_bytes,
            budget_bytes: budget,
        })
    }
}

/// Reads an amount of memory: a number with an optional unit (B, kB, MB, GB, TB or KiB, MiB, GiB, TiB;
/// case-insensitive).
pub fn parse_bytes(text: &str) -> Result<u64, String> {
    let t = text.trim();
    // The unit starts after the number: its last digit or point (so that 2e9 is a number).
    let split = t
        .rfind(|c: char| c.is_ascii_digit() || c == '.')
        .map_or(0, |i| i + 1);
    let (number, unit) = t.split_at(split);
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| format!("'{text}' is not an amount of memory (e.g. 8GiB, 512MB)"))?;
    let scale = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "kb" => 1e3,
        "mb" => 1e6,
        "gb" => 1e9,
        "tb" => 1e12,
        "kib" => 1024.0,
        "mib" => 1024.0f64.powi(2),
        "gib" => 1024.0f64.powi(3),
        "tib" => 1024.0f64.powi(4),
        other => {
            return Err(format!(
                "unknown unit '{other}' in '{text}' (B, MB, GB, MiB, GiB, …)"
            ))
        }
    };
    let bytes = value * scale;
    if !(bytes.is_finite() && bytes >= 1.0 && bytes < 2f64.powi(63)) {
        return Err(format!("'{text}' is not a usable amount of memory"));
    }
    Ok(bytes as u64)
}

/// Bytes for people: "1.5 GB".
pub fn format_bytes(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut i = 0;
    while v.abs() >= 1000.0 && i + 1 < units.len() {
        v /= 1000.0;
        i += 1;
    }
    if !v.is_finite() {
        return "more than can be counted".into();
    }
    format!("{v:.1} {}", units[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn amounts_of_memory_parse_with_their_units() {
        assert_eq!(parse_bytes("512").unwrap(), 512);
        assert_eq!(parse_bytes("8GiB").unwrap(), 8 << 30);
        assert_eq!(parse_bytes("1.5 GB").unwrap(), 1_500_000_000);
        assert_eq!(parse_bytes("2e9").unwrap(), 2_000_000_000);
        for bad in ["", "lots", "-1GB", "1 parsec", "nan", "1e30 TiB"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
        assert_eq!(format_bytes(137.4e9), "137.4 GB");
    }

    #[test]
    fn a_request_over_the_budget_is_refused_with_the_estimate() {
        set_memory_budget_bytes(1 << 30);
        assert!(check_memory("small", 1e8).is_ok());
        let e = check_memory("sampling", 1.374e11).unwrap_err().to_string();
        assert!(
            e.starts_with("sampling: needs about 137.4 GB") && e.contains("1.1 GB"),
            "{e}"
        );
        assert!(check_memory("overflow", f64::INFINITY).is_err());
        set_memory_budget_bytes(0);
        assert!(memory_budget_bytes() > 0);
    }
}
