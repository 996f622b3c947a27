//! What a run may take: every buffer whose size follows from the user's input is counted against
//! a memory budget before it is allocated, and allocated fallibly, so that no input can abort the
//! process; and work that no input should ask for (more steps per output step, noise samples per
//! step or fault jumps per step than any model needs) is refused up front.

use crate::error::{Error, Kind, Result};

/// The memory one call may allocate where no budget is given, bytes (4 GiB).
pub const DEFAULT_BUDGET: u64 = 4 << 30;

/// The most integration steps per output step: more is a smaller output step `dt`.
pub const MAX_SUBSTEPS: usize = 10_000;

/// The most white-noise road samples drawn per integration step.
pub const MAX_SAMPLES_PER_STEP: f64 = 10_000.0;

/// The most fault-mode jumps expected per integration step (the fastest leaving rate times
/// the step).
pub const MAX_JUMPS_PER_STEP: f64 = 100.0;

/// The most sinusoids of a spatial random road (each is evaluated at every stage).
pub const MAX_SINES: usize = 100_000;

/// `bytes` as a person reads them (decimal units).
pub fn human(bytes: f64) -> String {
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1000.0 && u + 1 < units.len() {
        v /= 1000.0;
        u += 1;
    }
    if u == 0 {
        format!("{v:.0} {}", units[u])
    } else {
        format!("{v:.1} {}", units[u])
    }
}

/// Refuses `bytes` (computed in floating point, so that no size overflows) beyond `budget`,
/// naming `argument` and what would need them.
pub fn check(argument: &str, what: &str, bytes: f64, budget: u64) -> Result<()> {
    if bytes.is_nan() || bytes > budget as f64 {
        return Err(Error::invalid(
            Kind::Settings,
            argument,
            format!(
                "{what} would need {}, more than the memory budget of {} (memory_budget)",
                human(bytes),
                human(budget as f64)
            ),
        ));
    }
    Ok(())
}

/// A vector of `len` copies of `value`, allocated fallibly: a typed error naming `argument`
/// when the memory is not there.
pub fn filled<T: Clone>(len: usize, value: T, argument: &str) -> Result<Vec<T>> {
    let mut v = Vec::new();
    reserve(&mut v, len, argument)?;
    v.resize(len, value);
    Ok(v)
}

/// Reserves room for `additional` more entries of `v`, or a typed error naming `argument`.
pub fn reserve<T>(v: &mut Vec<T>, additional: usize, argument: &str) -> Result<()> {
    v.try_reserve_exact(additional).map_err(|_| {
        Error::invalid(
            Kind::Settings,
            argument,
            format!(
                "could not allocate {}",
                human(additional as f64 * std::mem::size_of::<T>() as f64)
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_as_people_read_them() {
        assert_eq!(human(512.0), "512 B");
        assert_eq!(human(32e9), "32.0 GB");
        assert_eq!(human(8.8e12), "8.8 TB");
    }

    #[test]
    fn a_request_beyond_the_budget_is_refused_by_name() {
        let e = check("record_every", "the traces", 32e9, DEFAULT_BUDGET).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("record_every: the traces would need 32.0 GB"),
            "{text}"
        );
        assert!(text.contains("memory budget of 4.3 GB"), "{text}");
        assert!(check("x", "y", f64::NAN, 1).is_err());
        assert!(check("x", "y", 1e9, DEFAULT_BUDGET).is_ok());
    }

    #[test]
    fn an_allocation_the_machine_refuses_is_an_error() {
        let e = filled(usize::MAX / 2, 0u64, "count").unwrap_err();
        assert!(
            e.to_string().starts_with("count: could not allocate"),
            "{e}"
        );
        assert_eq!(filled(3, 1.5, "x").unwrap(), vec![1.5; 3]);
    }
}
