//! `wfiris optics ...`: camera presets and files, PSF, MTF and PTF through focus, and their figures.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use wfiris_capture::{compare_with_model, Detector, NYQUIST_CYCLES_PER_PX};
use wfiris_image::edge::{slanted_edge_mtf, EdgeSfr, Roi};
use wfiris_image::frame::read_frame;
use wfiris_image::GreyImage;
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
    /// MTF measured from frames of a slanted edge (ISO 12233 e-SFR), against the camera's model (optics × pixel).
    EdgeMtf(EdgeMtfArgs),
    /// The field of view through focus: the sensor's extent at the eye, and the pixels an iris spans.
    Fov(FovArgs),
    /// The optics across the field at one distance: field aberrations (a camera file's `[lens.field]`: the thin
    /// lens's Seidel terms, and the RMS the field adds), relative illumination and the tangential and sagittal MTF
    /// at the sensor's centre, edges and corner.
    OffAxis(OffAxisArgs),
}

#[derive(Args)]
pub struct OffAxisArgs {
    /// Preset name or camera file.
    #[arg(long, default_value = "traditional")]
    optics: String,
    /// Put the camera on a built-in sensor instead of its own: icx204 (1/3-in, the presets') or icx285 (2/3-in).
    #[arg(long)]
    sensor: Option<String>,
    /// The object distance; inches unless a unit follows.
    #[arg(
        long = "distance-in",
        default_value = "21.5",
        allow_hyphen_values = true
    )]
    distance: String,
    /// The MTF's frequency on the sensor, cycles/mm.
    #[arg(long = "freq-lpmm", default_value_t = 40.0, allow_hyphen_values = true)]
    freq_lpmm: f64,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

#[derive(Args)]
pub struct FovArgs {
    /// Preset name or camera file.
    #[arg(long, default_value = "traditional")]
    optics: String,
    /// Put the camera on a built-in sensor instead of its own: icx204 (1/3-in, the presets') or icx285 (2/3-in).
    #[arg(long)]
    sensor: Option<String>,
    /// Object distances: a list or a range start:stop:step; inches unless a unit follows.
    #[arg(
        long = "distances-in",
        default_value = "18,21.5,28",
        value_name = "LIST|RANGE",
        allow_hyphen_values = true
    )]
    distances: String,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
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

#[derive(Args)]
pub struct EdgeMtfArgs {
    /// Frames of the same slanted edge (PNG or another image format); several are averaged first.
    #[arg(required = true)]
    frames: Vec<PathBuf>,
    /// The camera the frames are from (preset or camera file): its model is compared.
    #[arg(long)]
    optics: String,
    /// Object distance of the edge; inches unless a unit follows.
    #[arg(
        long = "distance-in",
        alias = "distance",
        value_name = "D",
        allow_hyphen_values = true
    )]
    distance: String,
    /// The edge's region, pixels: X,Y,WIDTH,HEIGHT (default: the whole frame).
    #[arg(long, value_name = "X,Y,W,H")]
    roi: Option<String>,
    /// The ADC's bits, if not the camera file's `[sensor] adc_bits` (a 16-bit frame that declares another depth, or
    /// whose values do not fit, is refused).
    #[arg(long)]
    adc_bits: Option<u32>,
    /// Frequencies printed, cycles/pixel along the edge's normal: a list or a range (the maximum difference is
    /// over every frequency the measurement resolves up to Nyquist).
    #[arg(
        long = "freqs-cycles-per-px",
        default_value = "0:0.5:0.025",
        value_name = "LIST|RANGE"
    )]
    freqs: String,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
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
        OpticsCommand::EdgeMtf(args) => edge_mtf(args),
        OpticsCommand::Fov(args) => fov(args),
        OpticsCommand::OffAxis(args) => off_axis(args),
    }
}

/// The camera of `optics`, on the built-in `sensor` if one is named.
pub(crate) fn camera_on(optics: &str, sensor: Option<&str>) -> CliResult<Camera> {
    let camera = Camera::resolve(optics)?;
    Ok(match sensor {
        Some(name) => camera.on_sensor_preset(name)?,
        None => camera,
    })
}

fn off_axis(args: OffAxisArgs) -> CliResult {
    let camera = camera_on(&args.optics, args.sensor.as_deref())?;
    let d = match distances_mm("--distance-in", &args.distance)?.as_slice() {
        [d] => *d,
        _ => return Err(CliError::input("--distance-in: one distance")),
    };
    if !(args.freq_lpmm.is_finite()
        && args.freq_lpmm >= 0.0
        && args.freq_lpmm <= camera.cutoff_lpmm())
    {
        return Err(CliError::input(format!(
            "--freq-lpmm: must be in [0, {:.0}] (the optics' cut-off), got {}",
            camera.cutoff_lpmm(),
            args.freq_lpmm
        )));
    }
    let rows = wfiris_optics::off_axis_table(&camera, d, args.freq_lpmm)?;
    #[derive(Serialize)]
    struct Report<'a> {
        optics: &'a str,
        distance_in: f64,
        freq_lpmm: f64,
        field_model: bool,
        rows: &'a [wfiris_optics::OffAxisRow],
    }
    let field_model = camera.spec().lens.field.is_some();
    print(&match args.format {
        Format::Json => to_json(&Report {
            optics: camera.name(),
            distance_in: d / MM_PER_IN,
            freq_lpmm: args.freq_lpmm,
            field_model,
            rows: &rows,
        }),
        Format::Csv => {
            let mut out = "point,image_x_mm,image_y_mm,object_x_mm,object_y_mm,w131_waves,w222_waves,w220_waves,\
                           w311_waves,field_rms_waves,relative_illumination,mtf_tangential,mtf_sagittal\n"
                .to_string();
            for r in &rows {
                writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                    r.point,
                    r.image_mm.0,
                    r.image_mm.1,
                    r.object_mm.0,
                    r.object_mm.1,
                    r.w131_waves,
                    r.w222_waves,
                    r.w220_waves,
                    r.w311_waves,
                    r.field_rms_waves,
                    r.relative_illumination,
                    r.mtf_tangential,
                    r.mtf_sagittal
                )
                .unwrap();
            }
            out
        }
        Format::Table => {
            let mut out = format!(
                "{} at {:.1} in{}; MTF at {} lp/mm (optics, not decoded)\n{:>7} {:>15} {:>15} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n",
                camera.name(),
                d / MM_PER_IN,
                if field_model { "" } else { " (no [lens.field]: a lens corrected over the field)" },
                args.freq_lpmm,
                "point",
                "image, mm",
                "object, mm",
                "W131",
                "W222",
                "W220",
                "W311",
                "rms",
                "RI",
                "MTF t",
                "MTF s"
            );
            for r in &rows {
                writeln!(
                    out,
                    "{:>7} {:>7.2},{:>7.2} {:>7.1},{:>7.1} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.3} {:>6.3} {:>6.3}",
                    r.point,
                    r.image_mm.0,
                    r.image_mm.1,
                    r.object_mm.0,
                    r.object_mm.1,
                    r.w131_waves,
                    r.w222_waves,
                    r.w220_waves,
                    r.w311_waves,
                    r.field_rms_waves,
                    r.relative_illumination,
                    r.mtf_tangential,
                    r.mtf_sagittal
                )
                .unwrap();
            }
            out
        }
    })
}

fn fov(args: FovArgs) -> CliResult {
    let camera = camera_on(&args.optics, args.sensor.as_deref())?;
    let distances = distances_mm("--distances-in", &args.distances)?;
    let iris_mm = wfiris_experiment::NOMINAL_IRIS_DIAMETER_MM;
    let rows = wfiris_optics::field_table(&camera, &distances, iris_mm)?;
    let s = camera.sensor();
    #[derive(Serialize)]
    struct Report<'a> {
        optics: &'a str,
        sensor_px: (u32, u32),
        pitch_um: f64,
        iris_diameter_mm: f64,
        rows: &'a [wfiris_optics::FieldRow],
    }
    let report = Report {
        optics: camera.name(),
        sensor_px: (s.width_px, s.height_px),
        pitch_um: s.pitch_um,
        iris_diameter_mm: iris_mm,
        rows: &rows,
    };
    print(&match args.format {
        Format::Json => to_json(&report),
        Format::Csv => {
            let mut out = wfiris_optics::FieldRow::COLUMNS.join(",") + "\n";
            for r in &rows {
                let v: Vec<String> = r.values().iter().map(|v| v.to_string()).collect();
                writeln!(out, "{}", v.join(",")).unwrap();
            }
            out
        }
        Format::Table => {
            let mut out = format!(
                "{}: {} × {} px of {} µm; an iris of {iris_mm} mm\n{:>8} {:>7} {:>17} {:>15} {:>9} {:>8}\n",
                camera.name(),
                s.width_px,
                s.height_px,
                s.pitch_um,
                "distance",
                "m",
                "field, mm",
                "field, in",
                "diag, in",
                "iris, px"
            );
            for r in &rows {
                let [d, m, w_mm, h_mm, w_in, h_in, diag, iris] = r.values();
                writeln!(
                    out,
                    "{d:>5.1} in {m:>7.4} {w_mm:>7.1} × {h_mm:>7.1} {w_in:>6.2} × {h_in:>6.2} {diag:>9.2} {iris:>8.1}"
                )
                .unwrap();
            }
            out
        }
    })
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

/// One object distance of `option`, mm (inches unless a unit follows).
pub fn one_distance_mm(option: &str, text: &str) -> CliResult<f64> {
    match distances_mm(option, text)?.as_slice() {
        [one] => Ok(*one),
        many => Err(CliError::input(format!(
            "{option}: give one distance, got {}",
            many.len()
        ))),
    }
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
    let d = one_distance_mm("--distance-in", &args.distance)?;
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

#[derive(Serialize)]
struct EdgeMtfReport<'a> {
    optics: &'a str,
    frames: usize,
    distance_in: f64,
    distance_mm: f64,
    angle_deg: f64,
    normal: [f64; 2],
    edge_centre_px: [f64; 2],
    rows_used: usize,
    nyquist_cycles_per_px: f64,
    /// Over every frequency the measurement resolves up to Nyquist.
    max_abs_difference_to_nyquist: f64,
    max_at_cycles_per_px: f64,
    rows: Vec<EdgeMtfRow>,
}

#[derive(Serialize)]
struct EdgeMtfRow {
    cycles_per_px: f64,
    lpmm: f64,
    measured: f64,
    model: f64,
    difference: f64,
}

fn parse_roi(text: &str) -> CliResult<Roi> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let values: Vec<usize> = parts
        .iter()
        .map(|p| p.parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            CliError::input(format!(
                "--roi: X,Y,WIDTH,HEIGHT in whole pixels, got '{text}'"
            ))
        })?;
    match values.as_slice() {
        &[x, y, width, height] => Ok(Roi {
            x,
            y,
            width,
            height,
        }),
        _ => Err(CliError::input(format!(
            "--roi: X,Y,WIDTH,HEIGHT in whole pixels, got '{text}'"
        ))),
    }
}

/// The frames read at the camera's bit depth and averaged (they must be of one size).
fn mean_frame(paths: &[PathBuf], adc_bits: u32) -> CliResult<GreyImage> {
    let mut mean: Option<(usize, usize, Vec<f64>)> = None;
    for path in paths {
        let bytes = wfiris_image::io::read_image_file(path)
            .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
        let frame = read_frame(&bytes, Some(adc_bits))
            .map_err(|e| CliError::input(e.in_file(path).to_string()))?;
        let img = frame.image;
        let acc =
            mean.get_or_insert_with(|| (img.width(), img.height(), vec![0.0; img.data().len()]));
        if (acc.0, acc.1) != (img.width(), img.height()) {
            return Err(CliError::input(format!(
                "{}: {}×{}, but the first frame is {}×{}",
                path.display(),
                img.width(),
                img.height(),
                acc.0,
                acc.1
            )));
        }
        for (a, v) in acc.2.iter_mut().zip(img.data()) {
            *a += *v as f64;
        }
    }
    let (w, h, sum) = mean.expect("clap requires one frame");
    let n = paths.len() as f64;
    GreyImage::new(w, h, sum.iter().map(|s| (s / n) as f32).collect())
        .map_err(|e| CliError::input(e.to_string()))
}

fn edge_mtf(args: EdgeMtfArgs) -> CliResult {
    let camera = Camera::resolve(&args.optics)?;
    let d = one_distance_mm("--distance-in", &args.distance)?;
    camera.check_distance(d)?;
    let detector = Detector {
        adc_bits: args.adc_bits.unwrap_or(camera.sensor().adc_bits),
        ..Detector::default().for_camera(&camera)
    };
    detector
        .validate()
        .map_err(|e| CliError::input(format!("--adc-bits: {e}")))?;
    let freqs = parse_number_list("--freqs-cycles-per-px", &args.freqs)?;
    if let Some(f) = freqs.iter().find(|f| !(0.0..=2.0).contains(*f)) {
        return Err(CliError::input(format!(
            "--freqs-cycles-per-px: frequencies must be in [0, 2], got {f}"
        )));
    }
    let roi = args.roi.as_deref().map(parse_roi).transpose()?;
    let image = mean_frame(&args.frames, detector.adc_bits)?;
    let sfr: EdgeSfr = slanted_edge_mtf(&image, roi)?;
    let cmp = compare_with_model(&camera, &detector, d, &sfr, &freqs)?;
    let pitch_mm = camera.sensor().pitch_um * 1e-3;
    let rows = cmp
        .rows
        .iter()
        .map(|&(f, m, o)| EdgeMtfRow {
            cycles_per_px: f,
            lpmm: round_to(f / pitch_mm, 6),
            measured: round_to(m, 6),
            model: round_to(o, 6),
            difference: round_to(m - o, 6),
        })
        .collect();
    let report = EdgeMtfReport {
        optics: camera.name(),
        frames: args.frames.len(),
        distance_in: round_to(d / MM_PER_IN, 9),
        distance_mm: round_to(d, 9),
        angle_deg: round_to(sfr.angle_deg, 4),
        normal: [round_to(sfr.normal[0], 6), round_to(sfr.normal[1], 6)],
        edge_centre_px: [round_to(sfr.centre_px[0], 3), round_to(sfr.centre_px[1], 3)],
        rows_used: sfr.rows_used,
        nyquist_cycles_per_px: NYQUIST_CYCLES_PER_PX,
        max_abs_difference_to_nyquist: round_to(cmp.max_abs_difference_to_nyquist, 6),
        max_at_cycles_per_px: round_to(cmp.max_at_cycles_per_px, 6),
        rows,
    };
    print(&match args.format {
        Format::Json => to_json(&report),
        Format::Csv => {
            let mut s = String::from("cycles_per_px,lpmm,measured,model,difference\n");
            for r in &report.rows {
                writeln!(
                    s,
                    "{},{},{},{},{}",
                    r.cycles_per_px, r.lpmm, r.measured, r.model, r.difference
                )
                .unwrap();
            }
            s
        }
        Format::Table => {
            let mut s = format!(
                "# {}: slanted edge at {:.2} in, {:.2}° from the pixel axis, {} rows of {} frame(s)\n\
                 # max |measured − model| up to Nyquist: {:.4} at {:.3} cycles/px\n\
                 {:>13} {:>9} {:>9} {:>9} {:>11}\n",
                report.optics,
                report.distance_in,
                report.angle_deg,
                report.rows_used,
                report.frames,
                report.max_abs_difference_to_nyquist,
                report.max_at_cycles_per_px,
                "cycles/px",
                "lp/mm",
                "measured",
                "model",
                "difference"
            );
            for r in &report.rows {
                writeln!(
                    s,
                    "{:>13.4} {:>9.2} {:>9.4} {:>9.4} {:>+11.4}",
                    r.cycles_per_px, r.lpmm, r.measured, r.model, r.difference
                )
                .unwrap();
            }
            s
        }
    })
}
