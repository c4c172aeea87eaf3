//! `wfiris design`: optimises a phase mask and its decoding filters for the iris task, writes a camera file every
//! other command accepts, and a report comparing it with `traditional` and `wfc-cubic`.

use std::path::PathBuf;

use clap::Args;
use wfiris_design::config::DEFAULT_CONFIG;
use wfiris_design::DesignConfig;
use wfiris_report::design::{run as run_design, summary, DesignRequest};

use crate::error::{CliError, CliResult};
use crate::output::{bar, check_writable, check_writable_dir, print, to_json, Format};

#[derive(Args)]
pub struct DesignArgs {
    /// Design file (TOML); the shipped default otherwise (see --print-config).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The designed camera file.
    #[arg(long, default_value = "wfc-designed.toml")]
    out: PathBuf,
    /// Report folder (figures, index.html, design.json); default: beside --out, named after it.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Prints the shipped default design file and exits.
    #[arg(long)]
    print_config: bool,
    /// Puts the base lens on this sensor preset (icx204: the paper's 1/3-in; icx285: 2/3-in), in place of the
    /// design file's `sensor`.
    #[arg(long)]
    sensor: Option<String>,
    /// Skips the Monte Carlo tolerance analysis.
    #[arg(long)]
    no_tolerance: bool,
    /// The report's comparison: distances (as `wfiris simulate`).
    #[arg(
        long = "distances-in",
        default_value = "18:28:0.5",
        allow_hyphen_values = true
    )]
    distances: String,
    /// The report's comparison: captures per eye and distance.
    #[arg(long, default_value_t = 10)]
    trials: usize,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

pub fn run(args: DesignArgs) -> CliResult {
    if args.print_config {
        return print(DEFAULT_CONFIG);
    }
    let compare_mm = crate::optics_cmd::distances_mm("--distances-in", &args.distances)?;
    if args.trials == 0 {
        return Err(CliError::input("--trials must be at least 1"));
    }
    let mut config = match &args.config {
        Some(path) => {
            let text = wfiris_config::read_settings_file(path)
                .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
            DesignConfig::from_toml(&text, &path.display().to_string())?
        }
        None => DesignConfig::from_toml(DEFAULT_CONFIG, "default design")?,
    };
    if let Some(name) = &args.sensor {
        // Refused here, before any work, if it names no preset.
        wfiris_optics::spec::SensorSpec::preset(name)?;
        config.sensor = Some(name.clone());
    }
    let report_dir = args
        .report
        .clone()
        .unwrap_or_else(|| DesignRequest::report_dir_beside(&args.out));
    check_writable(&args.out)?;
    check_writable_dir(&report_dir)?;
    let req = DesignRequest {
        config,
        camera_file: args.out.clone(),
        report_dir: report_dir.clone(),
        compare_distances_mm: compare_mm,
        compare_label: args.distances.clone(),
        trials: args.trials,
        tolerance: !args.no_tolerance,
    };
    let bar = bar();
    let report = run_design(&req, &|p| {
        crate::output::show(&bar, p.stage, p.done, p.total);
        if p.best_merit.is_finite() {
            bar.set_message(format!("{}: merit {:.4}", p.stage, p.best_merit));
        }
    })?;
    bar.finish_and_clear();
    match args.format {
        Format::Json => print(&to_json(&report)),
        _ => print(&summary(&report, &report_dir)?),
    }
}
