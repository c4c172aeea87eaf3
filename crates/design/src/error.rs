use wfiris_experiment::ExperimentError;
use wfiris_optics::OpticsError;

/// Why a design could not be run.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    #[error("{origin}: {reason}")]
    Config { origin: String, reason: String },
    #[error("{field}: {reason}")]
    Invalid { field: String, reason: String },
    #[error(transparent)]
    Optics(#[from] OpticsError),
    /// The task check or the tolerance analysis could not simulate.
    #[error("simulation: {0}")]
    Simulation(#[from] ExperimentError),
    #[error("recognition: {0}")]
    Recognition(#[from] wfiris_iris::IrisError),
}
