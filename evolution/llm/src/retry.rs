//! When to retry an HTTP attempt and how long to wait: exponential backoff with "equal jitter"
//! (half the delay fixed, half random) from a seeded RNG, and the server's `Retry-After`
//! (delta-seconds; an HTTP-date falls back to the backoff) capped by the config. A 429 that
//! says the quota or credit is used up is told apart from a rate limit, and a 504 (a gateway
//! gave up on a long generation) is not retried.

use std::time::Duration;

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Whether a status is worth retrying: 408, 409, 429 and every 5xx but 504.
pub(crate) fn retryable_status(status: u16) -> bool {
    matches!(status, 408 | 409 | 429) || ((500..600).contains(&status) && status != 504)
}

/// Error codes/types (OpenAI and gateways) that mean the account cannot pay for more calls.
const QUOTA_CODES: &[&str] = &[
    "insufficient_quota",
    "billing_hard_limit_reached",
    "billing_not_active",
];
/// Phrases in a 429's message that mean the same.
const QUOTA_PHRASES: &[&str] = &[
    "insufficient_quota",
    "exceeded your current quota",
    "billing",
    "credit balance is too low",
    "out of credits",
];
/// Phrases that make a quota message a temporary rate limit after all.
const TEMPORARY_PHRASES: &[&str] = &["retry in", "try again in", "per minute"];

/// Whether a 429 says the quota is exhausted (waiting will not help) rather than "slow down":
/// an `insufficient_quota`-style code or message, and no `Retry-After` nor "retry in …".
pub(crate) fn quota_exhausted(status: u16, body: &str, retry_after: Option<Duration>) -> bool {
    if status != 429 || retry_after.is_some() {
        return false;
    }
    let lower = body.to_ascii_lowercase();
    if TEMPORARY_PHRASES.iter().any(|p| lower.contains(p)) {
        return false;
    }
    let code = serde_json::from_str::<serde_json::Value>(body)
        .ok()
        .and_then(|v| {
            let e = v.get("error")?.clone();
            let pick = |k: &str| e.get(k).and_then(|c| c.as_str()).map(str::to_string);
            Some([pick("code"), pick("type")])
        })
        .unwrap_or_default();
    code.iter()
        .flatten()
        .any(|c| QUOTA_CODES.contains(&c.as_str()))
        || QUOTA_PHRASES.iter().any(|p| lower.contains(p))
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
        assert!(!retryable_status(504) && retryable_status(502));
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

#[cfg(test)]
mod quota_tests {
    use super::*;

    #[test]
    fn quota_is_told_apart_from_a_rate_limit() {
        let openai = r#"{"error":{"message":"You exceeded your current quota, please check your plan and billing details.","type":"insufficient_quota","code":"insufficient_quota"}}"#;
        assert!(quota_exhausted(429, openai, None));
        assert!(quota_exhausted(
            429,
            r#"{"error":{"message":"x","code":"insufficient_quota"}}"#,
            None
        ));
        assert!(!quota_exhausted(429, openai, Some(Duration::from_secs(1))));
        assert!(!quota_exhausted(500, openai, None));
        let per_minute =
            r#"{"error":{"message":"You exceeded your current quota. Please retry in 23.5s."}}"#;
        assert!(!quota_exhausted(429, per_minute, None));
        assert!(!quota_exhausted(
            429,
            r#"{"error":{"message":"Rate limit reached for requests"}}"#,
            None
        ));
    }
}
