//! Errors of building populations.

/// Errors of population building.
#[derive(Debug, thiserror::Error)]
pub enum PopulationError {
    /// A parameter is out of range.
    #[error("{0}")]
    Invalid(String),
}
