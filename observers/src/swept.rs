//! The swept path a study analysis reads along (`x` in its table): what
//! [`crate::BeverlooFit`] and [`crate::FieldDifference`] share.

use discflow_core::FieldError;

/// The swept paths, quoted, for messages.
pub(crate) fn list(swept: &[String]) -> String {
    if swept.is_empty() {
        "no swept path".into()
    } else {
        swept
            .iter()
            .map(|s| format!("`{s}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Checks `x`: a swept path, or absent when exactly one path is swept.
/// `what` says which path it is ("of the orifice width").
pub(crate) fn check(x: Option<&str>, swept: &[String], what: &str) -> Result<(), FieldError> {
    match x {
        Some(x) if !swept.iter().any(|s| s == x) => Err(FieldError::new(
            "x",
            format!("`{x}` is not swept; the sweep has {}", list(swept)),
        )),
        None if swept.len() != 1 => Err(FieldError::new(
            "x",
            format!(
                "expected the swept path {what} (the sweep has {})",
                list(swept)
            ),
        )),
        _ => Ok(()),
    }
}

/// The path `x` names, or the only swept one.
pub(crate) fn path(x: Option<&str>, swept: &[String], what: &str) -> Result<String, String> {
    match (x, swept) {
        (Some(x), _) => Ok(x.to_string()),
        (None, [only]) => Ok(only.clone()),
        _ => Err(format!(
            "expected the swept path {what} in `x` (the sweep has {})",
            list(swept)
        )),
    }
}
