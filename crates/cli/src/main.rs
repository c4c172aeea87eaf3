//! `wfiris`: the command-line front end. It parses arguments, calls the libraries and prints their results; every
//! error becomes one line on stderr and an exit code a script can branch on (`error.rs`, docs/formats.md).

mod demo;
mod design_cmd;
mod error;
mod frames_cmd;
mod gallery_cmd;
mod iris_cmd;
mod optics_cmd;
mod output;
mod simulate_cmd;
mod synth_cmd;
mod volume_cmd;

use clap::{Parser, Subcommand};

use error::{CliError, CliResult};

#[derive(Parser)]
#[command(
    name = "wfiris",
    version,
    about = "Wavefront Coded iris recognition: optics, capture, recognition"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// The most memory one request may use (e.g. 8GiB); default WFIRIS_MEMORY_BUDGET, or half the machine's.
    #[arg(long, global = true, value_name = "BYTES")]
    memory_budget: Option<String>,
}

#[derive(Subcommand)]
enum Command {
    /// Camera models: presets, PSF, MTF and PTF through focus, figures.
    Optics {
        #[command(subcommand)]
        command: optics_cmd::OpticsCommand,
    },
    /// Runs the built-in demonstration and writes report/index.html.
    Demo(demo::DemoArgs),
    /// Segments, normalises and encodes eye images; prints circles, eyelids and quality as JSON.
    Segment(iris_cmd::SegmentArgs),
    /// Genuine/impostor evaluation over a folder with one sub-folder per eye.
    Evaluate(iris_cmd::EvaluateArgs),
    /// Writes synthetic eye images (with ground truth JSON) in the evaluation layout.
    Synth(synth_cmd::SynthArgs),
    /// Enrols images of one eye into a gallery (all or none).
    Enroll(gallery_cmd::EnrollArgs),
    /// 1:1: compares an image with an enrolled identity.
    Verify(gallery_cmd::VerifyArgs),
    /// 1:N: ranks the gallery's identities against an image.
    Identify(gallery_cmd::IdentifyArgs),
    /// The imaging-volume experiment: iris score against object distance per camera.
    Simulate(simulate_cmd::SimulateArgs),
    /// Where in (x, y, z) a person is recognised by each camera: whole face frames over a grid of head positions,
    /// each decoded, searched for eyes, encoded and scored; the recognised volume in in³ and cm³ with its interval.
    Volume(volume_cmd::VolumeArgs),
    /// Optimises a phase mask and its decoding filters for iris recognition; writes a camera file and a report.
    Design(design_cmd::DesignArgs),
    /// Writes the simulation's raw frames of an eye through a camera at distances (one PNG, or a series with a
    /// manifest).
    Capture(frames_cmd::CaptureArgs),
    /// Decodes a camera's raw frame through its decoding filters and writes it.
    Decode(frames_cmd::DecodeArgs),
    /// Lists or removes enrolments.
    Gallery {
        #[command(subcommand)]
        command: gallery_cmd::GalleryCommand,
    },
}

/// What a command that compares found: a match (exit 0) or a valid non-match (exit 1).
pub enum Decision {
    Accept,
    Reject,
}

fn run(cli: Cli) -> CliResult<Decision> {
    if let Some(text) = &cli.memory_budget {
        let bytes = wfiris_config::budget::parse_bytes(text)
            .map_err(|e| CliError::input(format!("--memory-budget: {e}")))?;
        wfiris_config::budget::set_memory_budget_bytes(bytes);
    } else if let Ok(text) = std::env::var("WFIRIS_MEMORY_BUDGET") {
        // A budget that cannot be read is an error, not the default in silence.
        wfiris_config::budget::parse_bytes(&text)
            .map_err(|e| CliError::input(format!("WFIRIS_MEMORY_BUDGET: {e}")))?;
    }
    let done = |r: CliResult| r.map(|()| Decision::Accept);
    match cli.command {
        Command::Optics { command } => done(optics_cmd::run(command)),
        Command::Demo(args) => done(demo::run(args)),
        Command::Segment(args) => done(iris_cmd::segment(args)),
        Command::Evaluate(args) => done(iris_cmd::run_evaluate(args)),
        Command::Synth(args) => done(synth_cmd::run(args)),
        Command::Enroll(args) => done(gallery_cmd::enroll(args)),
        Command::Verify(args) => gallery_cmd::verify(args),
        Command::Identify(args) => gallery_cmd::identify(args),
        Command::Gallery { command } => done(gallery_cmd::gallery(command)),
        Command::Simulate(args) => done(simulate_cmd::run(args)),
        Command::Volume(args) => done(volume_cmd::run(args)),
        Command::Design(args) => done(design_cmd::run(args)),
        Command::Capture(args) => done(frames_cmd::capture(args)),
        Command::Decode(args) => done(frames_cmd::decode(args)),
    }
}

/// mimalloc instead of the system allocator: the pipeline allocates and frees image-sized buffers for every eye, and
/// glibc's returns those pages to the kernel and faults them in again each time (≈ 10 % of one core's time in
/// `evaluate`, docs/benchmarks.md).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // One line, as every other error: clap's message (up to its first blank line), without the usage.
            let text = e.to_string();
            let message: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            eprintln!(
                "wfiris: error: {} (see --help)",
                message.join(" ").trim_start_matches("error: ")
            );
            std::process::exit(2);
        }
    };
    match run(cli) {
        Ok(Decision::Accept) => {}
        Ok(Decision::Reject) => std::process::exit(1),
        Err(e) => {
            eprintln!("wfiris: error: {}", e.message());
            std::process::exit(e.exit_code());
        }
    }
}
