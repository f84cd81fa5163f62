//! The API key: read from the environment, sent only in the `Authorization` header, and never
//! shown — its `Debug` is redacted, it has no `Display` and no `Serialize`, and [`ApiKey::redact`]
//! scrubs it from any text (server messages, response bodies) before that text is logged or put
//! into an error.

use std::fmt;

/// A secret bearer token for the chat-completions server.
#[derive(Clone, PartialEq, Eq)]
pub struct ApiKey(String);

/// What replaces the key wherever it would otherwise appear.
pub const REDACTED: &str = "[REDACTED]";

impl ApiKey {
    /// Wrap a key; `None` when it is empty or only whitespace (local servers need no key).
    pub fn new(key: impl Into<String>) -> Option<Self> {
        let key = key.into().trim().to_string();
        if key.is_empty() {
            None
        } else {
            Some(Self(key))
        }
    }

    /// The first non-empty variable among `names`, with the name it came from.
    pub fn from_env(names: &[String]) -> Option<(Self, String)> {
        names.iter().find_map(|name| {
            std::env::var(name)
                .ok()
                .and_then(Self::new)
                .map(|key| (key, name.clone()))
        })
    }

    /// The secret itself, for the `Authorization` header only.
    pub(crate) fn expose(&self) -> &str {
        &self.0
    }

    /// `text` with every occurrence of the key replaced by `[REDACTED]`.
    pub fn redact(&self, text: &str) -> String {
        if text.contains(&self.0) {
            text.replace(&self.0, REDACTED)
        } else {
            text.to_string()
        }
    }
}

impl fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ApiKey({REDACTED})")
    }
}

/// `text` with the key (if any) redacted.
pub(crate) fn redact_opt(key: Option<&ApiKey>, text: &str) -> String {
    match key {
        Some(key) => key.redact(text),
        None => text.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_key_is_none_and_debug_is_redacted() {
        assert!(ApiKey::new("  ").is_none());
        let key = ApiKey::new("sk-secret-123").unwrap();
        let shown = format!("{key:?} {:?}", Some(&key));
        assert!(!shown.contains("sk-secret-123"), "{shown}");
        assert!(shown.contains(REDACTED));
        assert_eq!(key.redact("bad key sk-secret-123!"), "bad key [REDACTED]!");
    }
}
