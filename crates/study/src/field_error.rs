//! A setting out of range, named by its JSON pointer relative to the settings value it sits
//! in (`/dt_s` of [`crate::lean::DynamicsSettings`]); the job layer prefixes the pointer with
//! where that value sits in a job (`/settings/dynamics/dt_s`).

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct FieldError {
    /// RFC 6901 pointer relative to the settings value.
    pub field: String,
    pub message: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error one level up: `prefix` is the pointer of the value within its parent.
    pub fn within(self, prefix: &str) -> Self {
        Self {
            field: format!("{prefix}{}", self.field),
            message: self.message,
        }
    }
}
