use std::path::PathBuf;

/// Why a figure or a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Figure(#[from] wfiris_figures::FigureError),
    #[error(transparent)]
    Optics(#[from] wfiris_optics::OpticsError),
    #[error(transparent)]
    Image(#[from] wfiris_image::ImageError),
    #[error(transparent)]
    Capture(#[from] wfiris_capture::CaptureError),
    #[error(transparent)]
    Decode(#[from] wfiris_decode::DecodeError),
    #[error(transparent)]
    Experiment(#[from] wfiris_experiment::ExperimentError),
    #[error(transparent)]
    Design(#[from] wfiris_design::DesignError),
    #[error(transparent)]
    Recognition(#[from] wfiris_iris::IrisError),
    /// A camera without a phase mask has no mask figure.
    #[error("{0}: this camera has no phase mask")]
    NoMask(String),
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A figure asked for something the results do not hold.
    #[error("{0}")]
    Invalid(String),
    /// A report folder that is a file.
    #[error("{}: is a file, not a folder", .0.display())]
    NotAFolder(PathBuf),
    #[error("report template: {0}")]
    Template(#[from] minijinja::Error),
}

impl ReportError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

pub type Result<T, E = ReportError> = std::result::Result<T, E>;
