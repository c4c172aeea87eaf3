use std::path::PathBuf;

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    #[error(transparent)]
    Optics(#[from] wfiris_optics::OpticsError),
    #[error("capture: {0}")]
    Capture(#[from] wfiris_capture::CaptureError),
    #[error(transparent)]
    Decode(#[from] wfiris_decode::DecodeError),
    /// The enrolment capture of `eye` could not be encoded.
    #[error("enrolment failed: {eye}: {source}")]
    Enrolment {
        eye: String,
        #[source]
        source: wfiris_iris::IrisError,
    },
    /// A folder of eyes, or an eye in it, cannot be used.
    #[error("{}: {reason}", path.display())]
    Eyes { path: PathBuf, reason: String },
    /// An eye image cannot be read or segmented (the error names the file).
    #[error(transparent)]
    EyeImage(wfiris_iris::IrisError),
    /// A capture series, or a frame of it, cannot be used.
    #[error("{}: {reason}", path.display())]
    Captures { path: PathBuf, reason: String },
    /// A setting is out of range.
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
}

impl ExperimentError {
    /// Whether the error comes from what the caller gave — eyes, captures, an eye image, a setting, a camera or a
    /// detector the capture cannot sample — rather than from the work itself: how the CLI (exit code 2) and the
    /// Python package (`ValueError`) tell them apart.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            ExperimentError::Eyes { .. }
                | ExperimentError::Captures { .. }
                | ExperimentError::EyeImage(_)
                | ExperimentError::Invalid { .. }
                | ExperimentError::Optics(_)
                | ExperimentError::Capture(_)
        )
    }
}
