use crate::mode::DecodeMode;

/// Why a decoder could not be built or could not decode a frame.
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    #[error(transparent)]
    Optics(#[from] wfiris_optics::OpticsError),
    #[error("decoding {0}: needs the distances to design its filters over")]
    NoDistances(DecodeMode),
    #[error("decoding {0}: needs a distance estimator")]
    NoEstimator(DecodeMode),
    #[error("decoding {0}: takes a known distance (it has no scout filter for an estimate that reads the frame)")]
    NeedsKnownDistance(DecodeMode),
    /// A frame that is not what the camera gives (bit depth, size) or cannot be read as an image.
    #[error("{0}")]
    Frame(String),
    /// A frame file that cannot be read, or is not the camera's: the file and why.
    #[error("{path}: {reason}")]
    Io { path: String, reason: String },
}
