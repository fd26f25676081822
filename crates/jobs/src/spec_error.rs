//! The one error of a job specification: the offending field by its JSON pointer (RFC 6901)
//! and what is wrong with it.

use mammasim_study::FieldError;
use serde::Serialize;

#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize)]
#[error("{pointer}: {message}")]
pub struct SpecError {
    pub pointer: String,
    pub message: String,
}

impl SpecError {
    pub fn new(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            pointer: pointer.into(),
            message: message.into(),
        }
    }

    /// The same error one level up: `prefix` is the pointer of the value it was found in.
    pub fn within(self, prefix: &str) -> Self {
        Self::new(format!("{prefix}{}", self.pointer), self.message)
    }

    /// A study setting's error, placed at `prefix` (the settings value's pointer in the job).
    pub fn field(prefix: &str, e: FieldError) -> Self {
        Self::new(format!("{prefix}{}", e.field), e.message)
    }
}

/// `text` cut to at most `max` characters, with an ellipsis when cut: what an error quotes of
/// a request (a megabyte-long key is named by its start).
pub fn shorten(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}

/// Escapes a map key for use in a JSON pointer.
pub fn pointer_key(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}
