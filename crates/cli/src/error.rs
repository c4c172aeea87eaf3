//! How the CLI reports failure: one line on stderr and an exit code (2 for bad input, 1 for anything else).

use wfiris_design::DesignError;
use wfiris_experiment::ExperimentError;
use wfiris_figures::FigureError;
use wfiris_gallery::GalleryError;
use wfiris_optics::OpticsError;
use wfiris_report::ReportError;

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

    /// The same error with `prefix` (an option's name, say) before its message.
    pub fn prefixed(self, prefix: &str) -> Self {
        match self {
            CliError::Input(m) => CliError::Input(format!("{prefix}{m}")),
            CliError::Failure(m) => CliError::Failure(format!("{prefix}{m}")),
        }
    }
}

/// Input errors (2) for what the user gave, failures (1) for the rest.
macro_rules! classify {
    ($($ty:ty => |$e:ident| $input:expr;)*) => {$(
        impl From<$ty> for CliError {
            fn from($e: $ty) -> Self {
                if $input {
                    CliError::Input($e.to_string())
                } else {
                    CliError::Failure($e.to_string())
                }
            }
        }
    )*};
}

classify! {
    // Every optics error comes from what the user gave: a camera, a distance, a sampling.
    OpticsError => |e| true;
    wfiris_iris::IrisError => |e| true;
    FigureError => |e| matches!(e, FigureError::Format { .. });
    GalleryError => |e| !matches!(e, GalleryError::Database { .. });
    DesignError => |e| !matches!(e, DesignError::Simulation(_) | DesignError::Recognition(_));
    ExperimentError => |e| matches!(
        e,
        ExperimentError::Eyes { .. } | ExperimentError::Invalid { .. } | ExperimentError::Optics(_)
    );
    wfiris_synth::SynthError => |e| matches!(e, wfiris_synth::SynthError::Invalid { .. });
    ReportError => |e| match &e {
        ReportError::Figure(f) => matches!(f, FigureError::Format { .. }),
        ReportError::Optics(_) | ReportError::NoMask(_) => true,
        ReportError::Design(d) => !matches!(d, DesignError::Simulation(_) | DesignError::Recognition(_)),
        _ => false,
    };
}

pub type CliResult<T = ()> = Result<T, CliError>;
