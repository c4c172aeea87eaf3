//! How the CLI reports failure: one line on stderr and an exit code a script can branch on (docs/formats.md):
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success; for `verify`, a match; for `identify`, an accepted candidate |
//! | 1 | a valid comparison that did not match (`verify` reject, `identify` with no accepted candidate) |
//! | 2 | bad input: an option, a value, a file the user gave; an image refused as an eye, by segmentation or by the settings' `[quality]` policy (a rejected capture: the input, not the work, is at fault) |
//! | 3 | I/O or storage: an output that cannot be written, a gallery that is locked or cannot be written |
//! | 4 | any other failure of the work itself |

use wfiris_design::DesignError;
use wfiris_experiment::ExperimentError;
use wfiris_figures::FigureError;
use wfiris_gallery::GalleryError;
use wfiris_optics::OpticsError;
use wfiris_report::ReportError;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Exit code 2.
    Input,
    /// Exit code 3.
    Storage,
    /// Exit code 4.
    Failure,
}

#[derive(Debug)]
pub struct CliError {
    pub kind: Kind,
    message: String,
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self.kind {
            Kind::Input => 2,
            Kind::Storage => 3,
            Kind::Failure => 4,
        }
    }

    /// The message, on one line.
    pub fn message(&self) -> String {
        self.message.replace(['\n', '\r'], " ")
    }

    pub fn input(message: impl Into<String>) -> Self {
        Self::new(Kind::Input, message)
    }

    pub fn storage(message: impl Into<String>) -> Self {
        Self::new(Kind::Storage, message)
    }

    pub fn failure(message: impl Into<String>) -> Self {
        Self::new(Kind::Failure, message)
    }

    fn new(kind: Kind, message: impl Into<String>) -> Self {
        Self {
            kind,
            message: message.into(),
        }
    }

    /// The same error with `prefix` (an option's name, say) before its message.
    pub fn prefixed(self, prefix: &str) -> Self {
        Self::new(self.kind, format!("{prefix}{}", self.message))
    }
}

/// The kind of each library error: what the user gave (input), what could not be stored or written (storage),
/// the rest (failure).
macro_rules! classify {
    ($($ty:ty => |$e:ident| $kind:expr;)*) => {$(
        impl From<$ty> for CliError {
            fn from($e: $ty) -> Self {
                let kind = $kind;
                CliError::new(kind, $e.to_string())
            }
        }
    )*};
}

fn figure_kind(e: &FigureError) -> Kind {
    match e {
        FigureError::Format { .. } => Kind::Input,
        FigureError::Draw { .. } => Kind::Storage,
        FigureError::Empty(_) => Kind::Failure,
    }
}

fn design_kind(e: &DesignError) -> Kind {
    match e {
        DesignError::Simulation(x) => experiment_kind(x),
        DesignError::Recognition(_) => Kind::Failure,
        _ => Kind::Input,
    }
}

fn experiment_kind(e: &ExperimentError) -> Kind {
    if e.is_bad_input() {
        Kind::Input
    } else {
        Kind::Failure
    }
}

classify! {
    // Every optics error comes from what the user gave: a camera, a distance, a sampling.
    OpticsError => |e| Kind::Input;
    wfiris_iris::IrisError => |e| Kind::Input;
    // A frame that is not the camera's, a decoding the options cannot give.
    wfiris_decode::DecodeError => |e| Kind::Input;
    // A camera or detector the capture cannot sample, a target that does not fit its sensor.
    wfiris_capture::CaptureError => |e| Kind::Input;
    // A frame whose edge cannot be measured.
    wfiris_image::edge::EdgeError => |e| Kind::Input;
    FigureError => |e| figure_kind(&e);
    GalleryError => |e| match e {
        // The gallery file itself: locked, unwritable, damaged, or another program's (docs/formats.md, exit 3). A
        // missing gallery, or a folder or device given as one, is bad input.
        GalleryError::Locked(_)
        | GalleryError::Database { .. }
        | GalleryError::Damaged { .. }
        | GalleryError::BadTemplate { .. } => Kind::Storage,
        _ => Kind::Input,
    };
    DesignError => |e| design_kind(&e);
    ExperimentError => |e| experiment_kind(&e);
    wfiris_synth::SynthError => |e| match e {
        wfiris_synth::SynthError::Invalid { .. } => Kind::Input,
        _ => Kind::Storage,
    };
    ReportError => |e| match &e {
        ReportError::Figure(f) => figure_kind(f),
        ReportError::Optics(_) | ReportError::NoMask(_) | ReportError::NotAFolder(_) => {
            Kind::Input
        }
        ReportError::Design(d) => design_kind(d),
        ReportError::Experiment(x) => experiment_kind(x),
        ReportError::Io { .. } | ReportError::Image(_) => Kind::Storage,
        _ => Kind::Failure,
    };
}

pub type CliResult<T = ()> = Result<T, CliError>;
