//! The consecutive-failure stop: after `limit` chat calls in a row end in a setup failure
//! ([`LlmError::is_setup_failure`]: the server, the key, the model or the quota is unusable),
//! every further call fails at once with [`LlmError::Halted`] instead of sending requests that
//! will fail the same way. Any other outcome (an answer, an empty answer, a 400 for one
//! request) resets the count.

use std::sync::{Mutex, PoisonError};

use crate::error::LlmError;

#[derive(Default)]
struct State {
    failures: u32,
    last: Option<String>,
}

/// Counts consecutive setup failures across every thread sharing a client.
pub(crate) struct Breaker {
    limit: u32,
    state: Mutex<State>,
}

impl Breaker {
    /// A breaker that trips after `limit` failures (`0`: never).
    pub fn new(limit: u32) -> Self {
        Self {
            limit,
            state: Mutex::new(State::default()),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// `Err(Halted)` once tripped.
    pub fn check(&self) -> Result<(), LlmError> {
        let s = self.lock();
        if self.limit > 0 && s.failures >= self.limit {
            return Err(LlmError::Halted {
                failures: s.failures,
                last: s.last.clone().unwrap_or_default(),
            });
        }
        Ok(())
    }

    /// Count the outcome of one call.
    pub fn observe<T>(&self, result: &Result<T, LlmError>) {
        let mut s = self.lock();
        match result {
            Err(LlmError::Halted { .. }) => {}
            Err(e) if e.is_setup_failure() => {
                s.failures += 1;
                s.last = Some(e.to_string());
            }
            _ => *s = State::default(),
        }
    }

    /// Consecutive setup failures so far.
    pub fn failures(&self) -> u32 {
        self.lock().failures
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn connect() -> Result<(), LlmError> {
        Err(LlmError::Connect {
            url: "u".into(),
            attempts: 1,
            message: "refused".into(),
        })
    }

    #[test]
    fn trips_after_the_limit_and_resets_on_anything_else() {
        let b = Breaker::new(2);
        b.observe(&connect());
        b.observe(&Ok::<(), LlmError>(()));
        b.observe(&connect());
        assert!(b.check().is_ok());
        b.observe(&connect());
        let err = b.check().unwrap_err();
        assert!(
            matches!(&err, LlmError::Halted { failures: 2, last } if last.contains("refused")),
            "{err}"
        );
        let never = Breaker::new(0);
        for _ in 0..10 {
            never.observe(&connect());
        }
        assert!(never.check().is_ok());
        let b = Breaker::new(1);
        b.observe(&Err::<(), _>(LlmError::EmptyContent {
            attempts: 1,
            finish_reason: "length".into(),
        }));
        assert!(b.check().is_ok());
    }
}
