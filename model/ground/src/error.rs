use thiserror::Error;

/// Why a terrain could not be built or loaded.
#[derive(Debug, Error)]
pub enum TerrainError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// OS error.
        source: std::io::Error,
    },
    /// The file was read but its content is not a valid terrain.
    #[error("{path}: {reason}")]
    Format {
        /// File path.
        path: String,
        /// What is wrong, with a line number where known.
        reason: String,
    },
    /// The mesh itself is unusable (NaN, degenerate triangles, bad indices).
    #[error("invalid mesh: {0}")]
    Mesh(String),
    /// The `[terrain]` section is inconsistent.
    #[error("[terrain] {0}")]
    Config(String),
}
