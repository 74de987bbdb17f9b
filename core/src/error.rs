//! Errors. Every error a user can cause names the field it comes from, so the
//! scenario loader can add the file, line and column.

use std::fmt;

/// A problem attributable to one field of a scenario.
///
/// `field` is a dotted path relative to where the error was raised
/// (`"sigma"` inside a proposal); callers prepend their own position with
/// [`FieldError::within`], so the user sees `model.proposal.sigma`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Dotted path of the field (`boundaries.1.height`); empty for the root.
    pub field: String,
    /// What is wrong and what was expected.
    pub message: String,
}

impl FieldError {
    /// An error about `field`.
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error seen from one level up: `prefix.field`.
    pub fn within(mut self, prefix: impl AsRef<str>) -> Self {
        let prefix = prefix.as_ref();
        self.field = match (prefix.is_empty(), self.field.is_empty()) {
            (true, _) => self.field,
            (false, true) => prefix.to_string(),
            (false, false) => format!("{prefix}.{}", self.field),
        };
        self
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for FieldError {}

/// Errors raised while building or running a replica.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration problem, attributable to one field.
    #[error("{0}")]
    Field(#[from] FieldError),
    /// The simulation itself failed (a blow-up, a broken invariant).
    #[error("step {step}: {message}")]
    Run {
        /// The step at which it was detected.
        step: u64,
        /// What went wrong.
        message: String,
    },
    /// The run was interrupted on request.
    #[error("interrupted")]
    Interrupted,
}

/// Result with the core [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that `value` is finite and strictly positive.
pub fn positive(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("expected a positive number, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and not negative.
pub fn non_negative(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("expected a number >= 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite.
pub fn finite(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            format!("expected a finite number, got {value}"),
        ))
    }
}
