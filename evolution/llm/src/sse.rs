//! Server-sent events, as chat-completions servers stream them: `data:` lines (several in one
//! event are joined with newlines), a blank line ending each event, `:` comment lines
//! (keep-alives) and other fields (`event:`, `id:`, `retry:`) ignored, `\r\n` or `\n` line
//! ends. Written by hand: it is twenty lines over `BufRead`, and the SSE crates are built for
//! async streams while this client is blocking.

use std::io::{self, BufRead};

/// Reads the `data` of one event at a time.
pub(crate) struct SseReader<R> {
    inner: R,
    line: Vec<u8>,
}

impl<R: BufRead> SseReader<R> {
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            line: Vec::new(),
        }
    }

    /// The next event's data, `None` at the end of the stream. Events without data (comments
    /// only) are skipped. I/O errors (a read timeout, a reset connection) are passed on.
    pub fn next_data(&mut self) -> io::Result<Option<String>> {
        let mut data: Option<String> = None;
        loop {
            self.line.clear();
            if self.inner.read_until(b'\n', &mut self.line)? == 0 {
                return Ok(data);
            }
            let text = String::from_utf8_lossy(&self.line);
            let line = text.trim_end_matches(['\n', '\r']);
            if line.is_empty() {
                if data.is_some() {
                    return Ok(data);
                }
                continue;
            }
            let (field, value) = match line.split_once(':') {
                Some((f, v)) => (f, v.strip_prefix(' ').unwrap_or(v)),
                None => (line, ""),
            };
            if field == "data" {
                match &mut data {
                    Some(d) => {
                        d.push('\n');
                        d.push_str(value);
                    }
                    None => data = Some(value.to_string()),
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(text: &str) -> Vec<String> {
        let mut r = SseReader::new(text.as_bytes());
        std::iter::from_fn(|| r.next_data().unwrap()).collect()
    }

    #[test]
    fn events_comments_multiline_and_crlf() {
        assert_eq!(
            all(
                ": keep-alive\n\ndata: {\"a\":1}\n\ndata:x\r\ndata: y\r\n\r\nevent: e\nid: 3\ndata: [DONE]\n"
            ),
            ["{\"a\":1}", "x\ny", "[DONE]"]
        );
        assert!(all(": only a comment\n\n\n").is_empty());
    }
}
