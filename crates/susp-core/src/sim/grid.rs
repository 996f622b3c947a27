//! The run's time grid: internal step i of length h starts at t_i = i h.

/// The end of internal step `i` of length `h`: the next step's start (i + 1) h, not t + h,
/// which can differ from it in the last bit; so a step's end reads the delay, the schedules
/// and the faults at the very time the next step starts.
#[inline(always)]
pub(super) fn step_end(i: u64, h: f64) -> f64 {
    step_time(i + 1, h)
}

/// The time i h of step (or sample) i of length h, the count converted through i64: one
/// instruction, where u64's takes five on x86 before AVX-512. Both round alike below 2^63,
/// and a run counts at most 1e16 steps (`check_settings`: 1e12 output steps of at most
/// `MAX_SUBSTEPS` internal ones).
#[inline(always)]
pub(super) fn step_time(i: u64, h: f64) -> f64 {
    i as i64 as f64 * h
}
