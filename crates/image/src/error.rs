use thiserror::Error;

/// Why an image could not be made, read or written.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ImageError {
    /// A file could not be read, decoded or written; `reason` says why.
    #[error("{path}: {reason}")]
    File { path: String, reason: String },
    /// Bytes held in memory are not a readable image; the reason, without a file name.
    #[error("{0}")]
    Decode(String),
    /// Samples or sizes that do not make an image.
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
}

impl ImageError {
    /// The same failure, naming the file it concerns.
    pub fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            ImageError::Decode(reason) => ImageError::File {
                path: path.display().to_string(),
                reason,
            },
            other => other,
        }
    }
}

pub type Result<T, E = ImageError> = std::result::Result<T, E>;
