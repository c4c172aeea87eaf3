//! `wfiris optics ...`: camera presets and files, PSF, MTF and PTF through focus, and their figures.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use wfiris_optics::range::{parse_distances_mm, parse_number_list};
use wfiris_optics::spec::PRESETS;
use wfiris_optics::units::{LengthUnit, MM_PER_IN};
use wfiris_optics::{mtf_table, Camera, CameraSpec};
use wfiris_report::charts::{mask_map, through_focus_chart, write_psf_png};
use wfiris_report::templates::render;

use crate::error::{CliError, CliResult};
use crate::output::{check_figure_path, print, to_json, Format};

#[derive(Subcommand)]
pub enum OpticsCommand {
    /// Lists the built-in cameras.
    List,
    /// Prints a camera as a TOML file (a preset resolved, ready to copy and edit).
    Show {
        /// Preset name or camera file.
        optics: String,
    },
    /// MTF along fx (fy = 0) through focus, normalised to 1 at zero frequency.
    Mtf(MtfArgs),
    /// The PSF at one distance, as PNG and/or JSON/CSV.
    Psf(PsfArgs),
    /// Figures: MTF or PTF through focus, or the mask surface (PNG or SVG by extension).
    Plot(PlotArgs),
}

#[derive(Args)]
pub struct MtfArgs {
    /// Preset name or camera file.
    #[arg(long)]
    optics: String,
    /// Object distances: a list (18,21.5,28) or a range start:stop:step, both ends included; inches unless a unit
    /// follows (e.g. 460:710:10mm).
    #[arg(
        long = "distances-in",
        alias = "distances",
        value_name = "LIST|RANGE",
        allow_hyphen_values = true
    )]
    distances: String,
    /// Spatial frequencies at the sensor, cycles/mm: a list or a range.
    #[arg(
        long = "freqs-lpmm",
        value_name = "LIST|RANGE",
        allow_hyphen_values = true
    )]
    freqs: String,
    /// Multiply in the pixel-aperture MTF.
    #[arg(long)]
    pixel: bool,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

#[derive(Args)]
pub struct PsfArgs {
    #[arg(long)]
    optics: String,
    /// Object distance; inches unless a unit follows.
    #[arg(
        long = "distance-in",
        alias = "distance",
        value_name = "D",
        allow_hyphen_values = true
    )]
    distance: String,
    /// Side of the square window written out, µm at the sensor (default: the centred square holding 99.5 % of
    /// the energy).
    #[arg(long)]
    window_um: Option<f64>,
    /// Write the PSF image here (PNG).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Show the PNG on a log scale (4 decades).
    #[arg(long)]
    log: bool,
    /// Print the PSF samples in this format (JSON with metadata, or CSV x_um,y_um,intensity).
    #[arg(long, value_enum)]
    format: Option<Format>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlotKind {
    /// MTF along fx through focus (the paper's Figs. 14 and 16).
    Mtf,
    /// Phase of the OTF along fx through focus (Fig. 19), where the MTF is above 1 %.
    Ptf,
    /// Mask surface sag in µm (Fig. 15).
    Mask,
}

#[derive(Args)]
pub struct PlotArgs {
    #[arg(long)]
    optics: String,
    #[arg(long, value_enum)]
    kind: PlotKind,
    /// Object distances (MTF and PTF); inches unless a unit follows.
    #[arg(
        long = "distances-in",
        alias = "distances",
        default_value = "18:28:1",
        allow_hyphen_values = true
    )]
    distances: String,
    /// Highest frequency on the axis, cycles/mm (default: half the diffraction cutoff).
    #[arg(long)]
    max_freq_lpmm: Option<f64>,
    /// Multiply in the pixel-aperture MTF.
    #[arg(long)]
    pixel: bool,
    /// Output file, .png or .svg.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(command: OpticsCommand) -> CliResult {
    match command {
        OpticsCommand::List => list(),
        OpticsCommand::Show { optics } => show(&optics),
        OpticsCommand::Mtf(args) => mtf(args),
        OpticsCommand::Psf(args) => psf(args),
        OpticsCommand::Plot(args) => plot(args),
    }
}

fn list() -> CliResult {
    let mut out = String::new();
    for name in PRESETS {
        writeln!(out, "{name:<15} {}", CameraSpec::preset(name)?.description).unwrap();
    }
    print(&out)
}

fn show(optics: &str) -> CliResult {
    let camera = Camera::resolve(optics)?;
    let mut out = format!(
        "# wfiris camera file: {}\n# derived: EPD {:.4} mm, diffraction cutoff {:.1} lp/mm, pixel Nyquist {:.1} lp/mm, \
         magnification {:.4} at focus\n",
        camera.name(),
        camera.epd_mm(),
        camera.cutoff_lpmm(),
        camera.sensor().nyquist_lpmm(),
        camera.magnification(camera.focus_distance_mm())?
    );
    if let (Some(s), Some(m)) = (camera.mask_stats(), camera.mask()) {
        writeln!(
            out,
            "# mask: {:.2} waves peak-to-valley at {} nm = {:.2} um of {}; max slope {:.2} mrad",
            s.pv_waves,
            camera.wavelength_nm(),
            s.pv_sag_um,
            m.material.name(),
            s.max_slope_mrad
        )
        .unwrap();
    }
    out.push_str(&camera.spec().to_toml());
    print(&out)
}

/// Distances in mm from an option value (inches by default).
pub fn distances_mm(option: &str, text: &str) -> CliResult<Vec<f64>> {
    Ok(parse_distances_mm(option, text, LengthUnit::Inch)?)
}

fn round_to(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

#[derive(Serialize)]
struct MtfReport<'a> {
    optics: &'a str,
    pixel: bool,
    freqs_lpmm: &'a [f64],
    rows: Vec<MtfRow>,
}

#[derive(Serialize)]
struct MtfRow {
    distance_in: f64,
    distance_mm: f64,
    w020_waves: f64,
    w040_waves: f64,
    mtf: Vec<f64>,
}

fn mtf(args: MtfArgs) -> CliResult {
    let camera = Camera::resolve(&args.optics)?;
    let distances = distances_mm("--distances-in", &args.distances)?;
    let freqs = parse_number_list("--freqs-lpmm", &args.freqs)?;
    if let Some(f) = freqs.iter().find(|f| **f < 0.0) {
        return Err(CliError::input(format!(
            "--freqs-lpmm: frequencies must be ≥ 0, got {f}"
        )));
    }
    for &d in &distances {
        camera.check_distance(d)?;
    }
    let rows: Vec<MtfRow> = mtf_table(&camera, &distances, &freqs, args.pixel)?
        .into_iter()
        .map(|r| MtfRow {
            distance_in: round_to(r.distance_mm / MM_PER_IN, 9),
            distance_mm: round_to(r.distance_mm, 9),
            w020_waves: r.w020_waves,
            w040_waves: r.w040_waves,
            mtf: r.mtf,
        })
        .collect();
    let report = MtfReport {
        optics: camera.name(),
        pixel: args.pixel,
        freqs_lpmm: &freqs,
        rows,
    };
    print(&match args.format {
        Format::Json => to_json(&report),
        Format::Csv => render("mtf.csv", &report)?,
        Format::Table => render("mtf.txt", &report)?,
    })
}

#[derive(Serialize)]
struct PsfReport<'a> {
    optics: &'a str,
    distance_in: f64,
    w020_waves: f64,
    dx_um: f64,
    size: usize,
    rms_radius_um: f64,
    centroid_um: (f64, f64),
    /// Rows from y = −window/2 up, each from x = −window/2; the chief ray at index size/2.
    psf: Vec<Vec<f32>>,
}

fn psf(args: PsfArgs) -> CliResult {
    let camera = Camera::resolve(&args.optics)?;
    let d = match distances_mm("--distance-in", &args.distance)?.as_slice() {
        [one] => *one,
        many => {
            return Err(CliError::input(format!(
                "--distance-in: give one distance, got {}",
                many.len()
            )))
        }
    };
    camera.check_distance(d)?;
    if let Some(w) = args.window_um.filter(|w| !(w.is_finite() && *w > 0.0)) {
        return Err(CliError::input(format!(
            "--window-um: must be > 0, got {w}"
        )));
    }
    if args.out.is_none() && args.format.is_none() {
        return Err(CliError::input(
            "nothing to do: give --out FILE.png and/or --format json|csv",
        ));
    }
    if let Some(path) = &args.out {
        check_figure_path(path)?;
    }
    let full = camera.psf(d)?;
    let side = match args.window_um {
        Some(w) => ((w / full.dx_um()).round() as usize).max(1),
        None => full.energy_window(0.995),
    };
    let psf = full.crop(side);
    if let Some(path) = &args.out {
        write_psf_png(&psf, path, args.log)?;
    }
    let rows = || psf.data().chunks(psf.size());
    match args.format {
        None => Ok(()),
        Some(Format::Json) | Some(Format::Table) => print(&to_json(&PsfReport {
            optics: camera.name(),
            distance_in: round_to(d / MM_PER_IN, 9),
            w020_waves: camera.w020_waves(d)?,
            dx_um: psf.dx_um(),
            size: psf.size(),
            rms_radius_um: full.rms_radius_um(),
            centroid_um: full.centroid_um(),
            psf: rows().map(|r| r.to_vec()).collect(),
        })),
        Some(Format::Csv) => {
            let mut s = String::from("x_um,y_um,intensity\n");
            for (iy, row) in rows().enumerate() {
                for (ix, v) in row.iter().enumerate() {
                    writeln!(s, "{:.4},{:.4},{v:e}", psf.coord_um(ix), psf.coord_um(iy)).unwrap();
                }
            }
            print(&s)
        }
    }
}

fn plot(args: PlotArgs) -> CliResult {
    let camera = Camera::resolve(&args.optics)?;
    check_figure_path(&args.out)?;
    if args.kind == PlotKind::Mask {
        return Ok(mask_map(&camera)?.render(&args.out)?);
    }
    let distances = distances_mm("--distances-in", &args.distances)?;
    let max = args.max_freq_lpmm.unwrap_or(camera.cutoff_lpmm() / 2.0);
    if !(max.is_finite() && max > 0.0) {
        return Err(CliError::input(format!(
            "--max-freq-lpmm: must be > 0, got {max}"
        )));
    }
    let phase = args.kind == PlotKind::Ptf;
    Ok(through_focus_chart(&camera, &distances, max, phase, args.pixel)?.render(&args.out)?)
}
