//! The memory budget: sizes that come from input (flags, files) are checked against it before anything
//! of that size is allocated, so that no input can make rph abort on a failed allocation.
//!
//! The budget is three quarters of the machine's physical memory (`MemTotal` in `/proc/meminfo`), or
//! 16 GiB where that cannot be read. Each command estimates its largest allocations from the run's
//! sizes with [`Estimate`] and calls [`check`] before its work starts.

/// Bytes allowed where the machine's memory cannot be read.
const FALLBACK_BYTES: u64 = 16 << 30;

/// Why a run was refused: what it would need, the budget, and which flags set its size.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what} would need about {:.1} GiB of memory, more than this machine's budget of {:.1} GiB (3/4 of its \
     memory): reduce {flags}",
    *.needed as f64 / GIB,
    *.budget as f64 / GIB
)]
pub struct BudgetError {
    /// What would be allocated.
    pub what: String,
    /// Bytes needed.
    pub needed: u64,
    /// Bytes allowed.
    pub budget: u64,
    /// The flags (or files) that set the size.
    pub flags: String,
}

const GIB: f64 = (1u64 << 30) as f64;

/// The budget in bytes.
pub fn budget_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
            let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib.saturating_mul(1024) / 4 * 3)
        })
        .unwrap_or(FALLBACK_BYTES)
}

/// A product of sizes that saturates instead of overflowing (a saturated estimate is refused).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Estimate(pub u64);

impl Estimate {
    /// `bytes` per element times each of `counts`.
    pub fn of(bytes: u64, counts: &[u64]) -> Self {
        Estimate(counts.iter().fold(bytes, |a, &c| a.saturating_mul(c)))
    }

    /// The sum of two estimates.
    pub fn plus(self, other: Estimate) -> Self {
        Estimate(self.0.saturating_add(other.0))
    }
}

/// Refuses `needed` bytes above the budget.
pub fn check(needed: Estimate, what: &str, flags: &str) -> Result<(), BudgetError> {
    let budget = budget_bytes();
    if needed.0 > budget {
        return Err(BudgetError { what: what.to_string(), needed: needed.0, budget, flags: flags.to_string() });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_saturate_and_are_refused_with_the_flags() {
        let e = Estimate::of(16, &[u64::MAX, 3]);
        assert_eq!(e, Estimate(u64::MAX));
        let err = check(e, "the scene", "--width / --height").unwrap_err();
        assert!(err.to_string().contains("the scene would need") && err.to_string().contains("reduce --width"));
        assert!(check(Estimate::of(8, &[1024, 1024]), "a small run", "-").is_ok());
        assert!(budget_bytes() >= 1 << 20);
    }
}
