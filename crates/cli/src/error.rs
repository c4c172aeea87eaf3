//! How the CLI reports failure: one line on stderr and an exit code (2 for bad input, 1 for anything else).

use wfiris_figures::FigureError;
use wfiris_optics::OpticsError;

#[derive(Debug)]
pub enum CliError {
    /// The user's input is wrong: a value, a file, an option. Exit code 2.
    Input(String),
    /// The input was fine but the work failed (an output could not be written, say). Exit code 1.
    Failure(String),
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Failure(_) => 1,
        }
    }

    pub fn message(&self) -> &str {
        match self {
            CliError::Input(m) | CliError::Failure(m) => m,
        }
    }

    pub fn input(message: impl Into<String>) -> Self {
        CliError::Input(message.into())
    }

    pub fn failure(message: impl Into<String>) -> Self {
        CliError::Failure(message.into())
    }
}

impl From<OpticsError> for CliError {
    fn from(e: OpticsError) -> Self {
        // Every optics error comes from what the user gave: a camera, a distance, a sampling.
        CliError::Input(e.to_string())
    }
}

impl From<FigureError> for CliError {
    fn from(e: FigureError) -> Self {
        match e {
            FigureError::Format { .. } => CliError::Input(e.to_string()),
            _ => CliError::Failure(e.to_string()),
        }
    }
}

/// An error writing `path`.
pub fn write_error(path: &std::path::Path, e: impl std::fmt::Display) -> CliError {
    CliError::Failure(format!("{}: {e}", path.display()))
}

pub type CliResult<T = ()> = Result<T, CliError>;
