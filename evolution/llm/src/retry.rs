//! When to retry an HTTP attempt and how long to wait: exponential backoff with "equal jitter"
//! (half the delay fixed, half random) from a seeded RNG, and the server's `Retry-After`
//! (delta-seconds; an HTTP-date falls back to the backoff) capped by the config.

use std::time::Duration;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Whether a status is worth retrying: 408, 409, 429 and every 5xx.
pub(crate) fn retryable_status(status: u16) -> bool {
    matches!(status, 408 | 409 | 429) || (500..600).contains(&status)
}

/// `Retry-After` as a duration, when it is a number of seconds.
pub(crate) fn parse_retry_after(value: &str) -> Option<Duration> {
    let secs: f64 = value.trim().parse().ok()?;
    (secs.is_finite() && secs >= 0.0).then(|| Duration::from_secs_f64(secs))
}

/// Delay before retry number `retry` (1-based): `min(max, base·2^(retry-1))`, half of it
/// jittered.
pub(crate) fn backoff(retry: u32, base_s: f64, max_s: f64, rng: &mut ChaCha8Rng) -> Duration {
    let exp = base_s * 2f64.powi(retry.saturating_sub(1).min(30) as i32);
    let full = exp.min(max_s).max(0.0);
    let jittered = full / 2.0 + rng.random_range(0.0..=1.0) * full / 2.0;
    Duration::from_secs_f64(jittered)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn statuses_retry_after_and_backoff_bounds() {
        assert!(retryable_status(429) && retryable_status(503) && retryable_status(408));
        assert!(!retryable_status(400) && !retryable_status(401) && !retryable_status(404));
        assert_eq!(parse_retry_after(" 2 "), Some(Duration::from_secs(2)));
        assert_eq!(parse_retry_after("0.25"), Some(Duration::from_millis(250)));
        assert_eq!(parse_retry_after("Wed, 21 Oct 2015 07:28:00 GMT"), None);
        assert_eq!(parse_retry_after("-1"), None);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        for retry in 1..=10 {
            let d = backoff(retry, 1.0, 30.0, &mut rng).as_secs_f64();
            let full = (2f64.powi(retry as i32 - 1)).min(30.0);
            assert!(d >= full / 2.0 && d <= full, "retry {retry}: {d}");
        }
    }
}
