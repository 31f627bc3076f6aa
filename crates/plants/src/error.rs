//! Errors of building, reading and writing plant models.

/// Errors from building, reading or writing plant models.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The axiom is malformed.
    #[error("axiom `{axiom}`: {why}")]
    Axiom {
        /// The axiom as written.
        axiom: String,
        /// What is wrong.
        why: String,
    },
    /// A production could not be parsed.
    #[error("rule `{rule}`: {why}")]
    Rule {
        /// The production as written.
        rule: String,
        /// What is wrong.
        why: String,
    },
    /// The turtle met a malformed symbol.
    #[error("turtle string at byte {at}: {why}")]
    Turtle {
        /// Byte offset.
        at: usize,
        /// What is wrong.
        why: String,
    },
    /// A size limit was hit.
    #[error("{what} exceeds the limit of {limit}")]
    TooLarge {
        /// What grew too large.
        what: &'static str,
        /// The limit.
        limit: usize,
    },
    /// A glTF file could not be read or is invalid.
    #[error("{file}: {why}")]
    Gltf {
        /// The file.
        file: String,
        /// What is wrong.
        why: String,
    },
    /// Input/output failed.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: String,
        /// The cause.
        source: std::io::Error,
    },
}
