//! `wfiris optics ...`: camera presets and files, PSF, MTF and PTF through focus, and their figures.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use wfiris_figures::{colormap_rgb, HeatMap, LineChart, Series};
use wfiris_optics::range::{parse_distances_mm, parse_number_list};
use wfiris_optics::spec::PRESETS;
use wfiris_optics::units::{LengthUnit, MM_PER_IN};
use wfiris_optics::{through_focus, Camera, CameraSpec, Psf};

use crate::error::{CliError, CliResult};
use crate::output::{ensure_parent, print, to_json, Format};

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
    /// Phase of the OTF along fx through focus (Fig. 19).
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
        let spec = CameraSpec::preset(name)?;
        writeln!(out, "{name:<15} {}", spec.description).unwrap();
    }
    print(&out)
}

fn show(optics: &str) -> CliResult {
    let camera = Camera::resolve(optics)?;
    let mut out = String::new();
    writeln!(out, "# wfiris camera file: {}", camera.name()).unwrap();
    writeln!(
        out,
        "# derived: EPD {:.4} mm, diffraction cutoff {:.1} lp/mm, pixel Nyquist {:.1} lp/mm, \
         magnification {:.4} at focus",
        camera.epd_mm(),
        camera.cutoff_lpmm(),
        camera.sensor().nyquist_lpmm(),
        camera.magnification(camera.focus_distance_mm())?
    )
    .unwrap();
    if let Some(s) = camera.mask_stats() {
        let material = camera.mask().map_or("", |m| m.material.name());
        writeln!(
            out,
            "# mask: {:.2} waves peak-to-valley at {} nm = {:.2} um of {material}; max slope {:.2} mrad",
            s.pv_waves,
            camera.wavelength_nm(),
            s.pv_sag_um,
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

fn frequencies(option: &str, text: &str) -> CliResult<Vec<f64>> {
    let freqs = parse_number_list(option, text)?;
    if let Some(f) = freqs.iter().find(|f| **f < 0.0) {
        return Err(CliError::input(format!(
            "{option}: frequencies must be ≥ 0, got {f}"
        )));
    }
    Ok(freqs)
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

fn round_to(v: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (v * k).round() / k
}

fn mtf(args: MtfArgs) -> CliResult {
    let camera = Camera::resolve(&args.optics)?;
    let distances = distances_mm("--distances-in", &args.distances)?;
    let freqs = frequencies("--freqs-lpmm", &args.freqs)?;
    for &d in &distances {
        camera.check_distance(d)?;
    }
    let planes = through_focus(&camera, &distances, false)?;
    let rows: Vec<MtfRow> = planes
        .iter()
        .map(|p| -> CliResult<MtfRow> {
            let mut mtf = p.psf.mtf_x(&freqs);
            if args.pixel {
                for (m, &f) in mtf.iter_mut().zip(&freqs) {
                    *m *= camera.pixel_mtf(f);
                }
            }
            Ok(MtfRow {
                distance_in: round_to(p.distance_mm / MM_PER_IN, 9),
                distance_mm: round_to(p.distance_mm, 9),
                w020_waves: p.w020_waves,
                w040_waves: camera.w040_waves(p.distance_mm)?,
                mtf,
            })
        })
        .collect::<CliResult<_>>()?;
    let text = match args.format {
        Format::Json => to_json(&MtfReport {
            optics: camera.name(),
            pixel: args.pixel,
            freqs_lpmm: &freqs,
            rows,
        }),
        Format::Csv => {
            let mut s = String::from("distance_in,distance_mm,w020_waves,w040_waves");
            for f in &freqs {
                write!(s, ",mtf_{f}lpmm").unwrap();
            }
            s.push('\n');
            for r in &rows {
                write!(
                    s,
                    "{},{},{:.6},{:.6}",
                    r.distance_in, r.distance_mm, r.w020_waves, r.w040_waves
                )
                .unwrap();
                for m in &r.mtf {
                    write!(s, ",{m:.6}").unwrap();
                }
                s.push('\n');
            }
            s
        }
        Format::Table => {
            let mut s = format!(
                "# {}: MTF along fx{}, cycles/mm at the sensor\n{:>8} {:>9} {:>8}",
                camera.name(),
                if args.pixel { " × pixel MTF" } else { "" },
                "dist_in",
                "W020_wv",
                "W040_wv"
            );
            for f in &freqs {
                write!(s, " {:>8}", format!("{f}")).unwrap();
            }
            s.push('\n');
            for r in &rows {
                write!(
                    s,
                    "{:>8.2} {:>9.3} {:>8.3}",
                    r.distance_in, r.w020_waves, r.w040_waves
                )
                .unwrap();
                for m in &r.mtf {
                    write!(s, " {m:>8.4}").unwrap();
                }
                s.push('\n');
            }
            s
        }
    };
    print(&text)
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
    let d = single_distance("--distance-in", &args.distance)?;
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
    let full = camera.psf(d)?;
    let side = match args.window_um {
        Some(w) => ((w / full.dx_um()).round() as usize).max(1),
        None => full.energy_window(0.995),
    };
    let psf = full.crop(side);
    if let Some(path) = &args.out {
        write_psf_png(&psf, path, args.log)?;
    }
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
            psf: psf.data().chunks(psf.size()).map(|r| r.to_vec()).collect(),
        })),
        Some(Format::Csv) => {
            let mut s = String::from("x_um,y_um,intensity\n");
            for (iy, row) in psf.data().chunks(psf.size()).enumerate() {
                for (ix, v) in row.iter().enumerate() {
                    writeln!(s, "{:.4},{:.4},{v:e}", psf.coord_um(ix), psf.coord_um(iy)).unwrap();
                }
            }
            print(&s)
        }
    }
}

fn single_distance(option: &str, text: &str) -> CliResult<f64> {
    let d = distances_mm(option, text)?;
    match d.as_slice() {
        [one] => Ok(*one),
        _ => Err(CliError::input(format!(
            "{option}: give one distance, got {}",
            d.len()
        ))),
    }
}

/// Writes a PSF as a grey PNG, peak white, y up, enlarged to at least 400 px.
pub fn write_psf_png(psf: &Psf, path: &Path, log: bool) -> CliResult {
    ensure_parent(path)?;
    let n = psf.size();
    let peak = psf
        .data()
        .iter()
        .cloned()
        .fold(0.0f32, f32::max)
        .max(f32::MIN_POSITIVE);
    let scale = 400usize.div_ceil(n).max(1);
    let side = n * scale;
    let mut values = vec![0.0f32; side * side];
    for (y, row) in values.chunks_mut(side).enumerate() {
        let iy = n - 1 - y / scale;
        for (x, v) in row.iter_mut().enumerate() {
            let s = psf.data()[iy * n + x / scale] / peak;
            *v = if log {
                (1.0 + s.max(1e-4).log10() / 4.0).max(0.0)
            } else {
                s
            };
        }
    }
    wfiris_figures::write_grey_png(path, side as u32, side as u32, &values, 0.0, 1.0)?;
    Ok(())
}

fn plot(args: PlotArgs) -> CliResult {
    let camera = Camera::resolve(&args.optics)?;
    ensure_parent(&args.out)?;
    match args.kind {
        PlotKind::Mask => mask_figure(&camera)?.render(&args.out)?,
        PlotKind::Mtf | PlotKind::Ptf => {
            let distances = distances_mm("--distances-in", &args.distances)?;
            let max = args.max_freq_lpmm.unwrap_or(camera.cutoff_lpmm() / 2.0);
            if !(max.is_finite() && max > 0.0) {
                return Err(CliError::input(format!(
                    "--max-freq-lpmm: must be > 0, got {max}"
                )));
            }
            let phase = args.kind == PlotKind::Ptf;
            through_focus_figure(&camera, &distances, max, phase, args.pixel)?.render(&args.out)?
        }
    }
    Ok(())
}

/// MTF (or PTF) along fx through focus: one curve per distance, coloured from near (dark) to far (bright).
pub fn through_focus_figure(
    camera: &Camera,
    distances_mm: &[f64],
    max_freq_lpmm: f64,
    phase: bool,
    pixel: bool,
) -> CliResult<LineChart> {
    let planes = through_focus(camera, distances_mm, false)?;
    let freqs: Vec<f64> = (0..=240)
        .map(|i| max_freq_lpmm * i as f64 / 240.0)
        .collect();
    let curves = planes
        .iter()
        .map(|p| {
            let mut otf = p.psf.otf_x(&freqs);
            if pixel && !phase {
                for (c, &f) in otf.iter_mut().zip(&freqs) {
                    *c *= camera.pixel_mtf(f);
                }
            }
            (p.distance_mm, otf)
        })
        .collect();
    let title = format!(
        "{}: {} through focus (focus {:.1} in)",
        camera.name(),
        if phase { "OTF phase" } else { "MTF" },
        camera.focus_distance_mm() / MM_PER_IN
    );
    let mut chart = transfer_chart(title, &freqs, curves, phase, 1.0, Vec::new());
    chart.x_range = Some((0.0, max_freq_lpmm));
    Ok(chart)
}

/// MTF (or OTF phase, left out where there is no modulation to carry it) against frequency, one curve per
/// distance coloured along the range.
fn transfer_chart(
    title: String,
    freqs: &[f64],
    curves: Vec<(f64, Vec<num_complex::Complex64>)>,
    phase: bool,
    mtf_max: f64,
    hlines: Vec<(f64, String)>,
) -> LineChart {
    let n = curves.len().max(2) - 1;
    let series = curves
        .iter()
        .enumerate()
        .map(|(i, (d_mm, otf))| {
            let points = freqs
                .iter()
                .zip(otf)
                .map(|(&f, c)| {
                    let y = if !phase {
                        c.norm()
                    } else if c.norm() < 1e-3 {
                        f64::NAN
                    } else if c.arg() < -std::f64::consts::PI + 1e-3 {
                        // A real OTF's sign flips read as ±π by rounding; show them as +π.
                        std::f64::consts::PI
                    } else {
                        c.arg()
                    };
                    (f, y)
                })
                .collect();
            Series::line(format!("{:.1} in", d_mm / MM_PER_IN), points)
                .with_color(colormap_rgb(0.9 * i as f64 / n as f64))
        })
        .collect();
    LineChart {
        title,
        x_label: "spatial frequency at the sensor (cycles/mm)".into(),
        y_label: if phase {
            "phase (rad)".into()
        } else {
            "MTF".into()
        },
        series,
        hlines,
        y_range: Some(if phase {
            (-std::f64::consts::PI, std::f64::consts::PI)
        } else {
            (0.0, mtf_max)
        }),
        ..Default::default()
    }
}

/// The mask surface sag over the pupil, µm (Fig. 15).
pub fn mask_figure(camera: &Camera) -> CliResult<HeatMap> {
    let Some(stats) = camera.mask_stats() else {
        return Err(CliError::input(format!(
            "{}: this camera has no phase mask",
            camera.name()
        )));
    };
    let n = 161;
    let r_mm = camera.epd_mm() / 2.0;
    let mut values = Vec::with_capacity(n * n);
    for j in 0..n {
        let y = -1.0 + 2.0 * (j as f64 + 0.5) / n as f64;
        for i in 0..n {
            let x = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            values.push(if x * x + y * y <= 1.0 {
                camera.mask_sag_um(x, y)
            } else {
                f64::NAN
            });
        }
    }
    Ok(HeatMap {
        title: format!(
            "{}: mask sag, {:.1} um PV, max slope {:.1} mrad",
            camera.name(),
            stats.pv_sag_um,
            stats.max_slope_mrad
        ),
        x_label: "x (mm)".into(),
        y_label: "y (mm)".into(),
        values,
        width: n,
        height: n,
        x_range: (-r_mm, r_mm),
        y_range: (-r_mm, r_mm),
        value_label: "sag (um)".into(),
        size_px: None,
    })
}

/// MTF (or OTF phase) along x after decoding — optics × pixel × the bank's filter for each distance — through
/// focus, up to the pixel Nyquist frequency (paper Figs. 18 and 20).
pub fn decoded_figure(
    camera: &Camera,
    engine: &wfiris_optics::PsfEngine,
    distances_mm: &[f64],
    bank: &wfiris_decode::FilterBank,
    phase: bool,
) -> CliResult<LineChart> {
    let nyquist = 1e3 / (2.0 * camera.sensor().pitch_um);
    let freqs: Vec<f64> = (0..=120).map(|i| nyquist * i as f64 / 120.0).collect();
    let curves = distances_mm
        .iter()
        .map(|&d| {
            let psf = engine.psf(&camera.pupil_phase(d)?);
            let otf = wfiris_decode::decoded_otf_x(camera, &psf, Some(bank.select(d)), &freqs);
            Ok((d, otf))
        })
        .collect::<CliResult<Vec<_>>>()?;
    let title = format!(
        "{}: {} after decoding (three filters)",
        camera.name(),
        if phase { "OTF phase" } else { "MTF" }
    );
    let third = std::f64::consts::FRAC_PI_3;
    let hlines = if phase {
        vec![(third, "+π/3".into()), (-third, "−π/3".into())]
    } else {
        Vec::new()
    };
    Ok(transfer_chart(title, &freqs, curves, phase, 1.1, hlines))
}
