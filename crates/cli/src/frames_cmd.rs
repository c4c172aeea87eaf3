//! The camera as a device: `capture` writes the simulation's raw frames to files, `decode` decodes a frame file,
//! and [`FrameArgs`] lets the recognition commands take raw frames of a camera (docs/formats.md, Camera frames).

use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use serde::Serialize;
use wfiris_capture::EdgeTarget;
use wfiris_decode::{DecodeMode, FilterChoice, FilterDesign, FrameDecoder, FrameSettings};
use wfiris_experiment::captures::{
    edge_series, enrolment_meta, frame_meta, series_path, Manifest, ENROLMENT_FILE, MANIFEST_FILE,
};
use wfiris_experiment::{
    capture_series, check_iris_diameter_mm, enrolment_capture, image_eye, CaptureRecord,
    ExperimentError, Role, Settings,
};
use wfiris_image::frame::{encode_png16, encode_png8};
use wfiris_image::{write_atomic, FrameMeta, GreyImage};
use wfiris_iris::Pipeline;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

use crate::error::{CliError, CliResult};
use crate::iris_cmd::RecognitionArgs;
use crate::optics_cmd::{distances_mm, one_distance_mm};
use crate::output::{bar, check_writable, check_writable_dir, print, show, to_json};
use crate::simulate_cmd::{as_option, cameras, LightArgs, PairArgs};

/// The raw frames of a camera: which camera, how its frames are read and decoded. Shared by `decode` and the
/// recognition commands.
#[derive(Args, Clone)]
pub struct FrameArgs {
    /// The images are raw frames of this camera (preset or camera file): checked against its sensor and ADC and
    /// decoded before recognition.
    #[arg(long)]
    pub optics: Option<String>,
    /// With --optics: none, single, bank3 (the filter chosen from the iris diameter, or from --distance-in) or
    /// oracle (the filter designed for --distance-in). A plain lens is never decoded.
    #[arg(long, default_value = "bank3")]
    pub decode: String,
    /// With --optics: the distances the filters are designed over (the simulation's; the same filters).
    #[arg(
        long = "design-distances-in",
        default_value = "18:28:0.5",
        allow_hyphen_values = true
    )]
    pub design_distances: String,
    /// With --optics: the object distance, if known (a rangefinder's reading); picks the filter.
    #[arg(long = "distance-in", allow_hyphen_values = true)]
    pub distance: Option<String>,
    /// With --optics: the iris diameter the distance estimate assumes, mm.
    #[arg(long, default_value_t = 11.0)]
    pub iris_diameter_mm: f64,
    /// With --optics: the ADC's bits, if not the camera file's `[sensor] adc_bits` (a 16-bit frame that declares
    /// another depth, or whose values do not fit, is refused).
    #[arg(long)]
    pub adc_bits: Option<u32>,
    /// With --optics: the DN of black subtracted before decoding, if not the camera file's `[sensor]
    /// black_level_dn`.
    #[arg(long)]
    pub black_level_dn: Option<u32>,
}

impl FrameArgs {
    /// The frame decoder the options describe, or `None` without --optics (images are read as they are).
    pub fn decoder(&self, pipeline: &Pipeline) -> CliResult<Option<FrameDecoder>> {
        let Some(optics) = &self.optics else {
            return Ok(None);
        };
        let camera = Camera::resolve(optics.trim())?;
        let mode = DecodeMode::parse(&self.decode).ok_or_else(|| {
            CliError::input(format!(
                "--decode: unknown mode '{}' (none, single, bank3, oracle)",
                self.decode
            ))
        })?;
        check_iris_diameter_mm(self.iris_diameter_mm)
            .map_err(|e| CliError::input(format!("--{e}").replace('_', "-")))?;
        let known_distance_mm = self
            .distance
            .as_deref()
            .map(|text| one_distance_mm("--distance-in", text))
            .transpose()?;
        let detector = FrameSettings::detector_of(&camera, self.adc_bits, self.black_level_dn)
            .map_err(|e| CliError::input(format!("--adc-bits/--black-level-dn: {e}")))?;
        let settings = FrameSettings {
            mode,
            design_distances_mm: distances_mm("--design-distances-in", &self.design_distances)?,
            known_distance_mm,
            assumed_iris_diameter_mm: self.iris_diameter_mm,
            detector,
            filter: FilterDesign::default(),
        };
        Ok(Some(FrameDecoder::new(
            &camera,
            &settings,
            &pipeline.config().segment,
        )?))
    }
}

/// An image as recognition sees it: decoded through `decoder` when the images are a camera's raw frames.
pub fn load_image(
    path: &Path,
    decoder: Option<&FrameDecoder>,
) -> Result<GreyImage, wfiris_iris::IrisError> {
    match decoder {
        None => Ok(GreyImage::open(path)?),
        Some(d) => d
            .decode_file(path)
            .map(|decoded| decoded.image)
            .map_err(|e| match e {
                wfiris_decode::DecodeError::Io { path, reason } => {
                    wfiris_iris::IrisError::File { path, reason }
                }
                other => wfiris_iris::IrisError::File {
                    path: path.display().to_string(),
                    reason: other.to_string(),
                },
            }),
    }
}

/// The bit depth of a PNG written.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Depth {
    /// 16-bit: the ADC's DNs scaled to full range, with sBIT and metadata.
    #[value(name = "16")]
    Sixteen,
    /// 8-bit.
    #[value(name = "8")]
    Eight,
}

/// Which eyes of the pair `capture` writes.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Which {
    Enrolled,
    Impostor,
    Both,
}

/// What `capture` images.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Target {
    /// The sweep's eyes.
    Eye,
    /// A slanted edge (ISO 12233: 5°, 20 %/80 %), for `wfiris optics edge-mtf`.
    Edge,
}

#[derive(Args)]
pub struct CaptureArgs {
    /// The target: the eyes, or a slanted edge (frames OPTICS/edge/<D>in_<T>.png, no manifest).
    #[arg(long, value_enum, default_value_t = Target::Eye)]
    target: Target,
    /// Cameras: preset names or camera files, comma-separated.
    #[arg(long, default_value = "wfc-cubic")]
    optics: String,
    #[arg(
        long = "distances-in",
        default_value = "18:28:0.5",
        allow_hyphen_values = true
    )]
    distances: String,
    /// Frames per eye and distance.
    #[arg(long, default_value_t = 1)]
    trials: usize,
    #[command(flatten)]
    pair: PairArgs,
    /// An eye image to capture (a best-focus NIR image, its scale from the segmented iris and --iris-diameter-mm)
    /// instead of the synthetic pair: its frames, and its enrolment frame; a series of it has no impostor.
    #[arg(conflicts_with_all = ["eyes", "enrolled", "impostor", "sources"])]
    image: Option<PathBuf>,
    /// The eyes to capture.
    #[arg(long, value_enum, default_value_t = Which::Both)]
    eye: Which,
    /// Write only the enrolment frame (the simulation's: `traditional` at best focus, the enrolled eye's reference).
    #[arg(long, conflicts_with_all = ["trials", "eye"])]
    enrolment: bool,
    /// 16: the ADC's DNs in a 16-bit PNG (full range, sBIT and metadata); 8: an 8-bit PNG.
    #[arg(long, value_enum, default_value = "16")]
    depth: Depth,
    /// A .png file for one frame; otherwise a folder: manifest.json, enrolment.png and OPTICS/EYE/<D>in_<T>.png.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    light: LightArgs,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

fn frame_bytes(
    img: &GreyImage,
    depth: Depth,
    adc_bits: u32,
    meta: &FrameMeta,
) -> CliResult<Vec<u8>> {
    match depth {
        Depth::Sixteen => encode_png16(img, adc_bits, meta),
        Depth::Eight => encode_png8(img, meta),
    }
    .map_err(|e| CliError::failure(e.to_string()))
}

fn write(path: &Path, bytes: &[u8]) -> CliResult {
    write_atomic(path, bytes).map_err(|e| CliError::storage(format!("{}: {e}", path.display())))
}

pub fn capture(args: CaptureArgs) -> CliResult {
    if args.target == Target::Edge {
        return capture_edge(&args);
    }
    let pipeline = args.recognition.pipeline()?;
    args.pair.check()?;
    let (settings, cameras, single_file) = capture_plan(&args)?;
    if args.image.is_some() && args.eye == Which::Impostor {
        return Err(CliError::input(
            "--eye impostor: an eye image is captured as the enrolled eye (it has no impostor)",
        ));
    }
    let eye_count = if args.eye == Which::Both && args.image.is_none() {
        2
    } else {
        1
    };
    let frames = cameras.len() * settings.distances_mm.len() * settings.trials * eye_count;
    if single_file && !args.enrolment && frames != 1 {
        return Err(CliError::input(format!(
            "--out {}: one frame goes in a .png file, these options make {frames} (give a folder)",
            args.out.display()
        )));
    }
    if single_file {
        check_writable(&args.out)?;
    } else {
        check_writable_dir(&args.out)?;
    }
    let (enrolled, impostor, reference) = match &args.image {
        Some(path) => {
            let (eye, reference) =
                image_eye(&pipeline.config().segment, path, args.pair.iris_diameter_mm)?;
            (eye, None, reference)
        }
        None => {
            let (e, i, r) = args.pair.pair(&pipeline)?;
            (e, Some(i), r)
        }
    };
    let enrolment = enrolment_capture(&reference, &settings).map_err(as_option)?;
    let enrol_meta = enrolment_meta(&enrolled, &settings)?;
    let traditional_bits = Camera::preset("traditional")?.sensor().adc_bits;
    let enrol_bytes = frame_bytes(&enrolment, args.depth, traditional_bits, &enrol_meta)?;
    if args.enrolment {
        let path = if single_file {
            args.out.clone()
        } else {
            args.out.join(ENROLMENT_FILE)
        };
        return write(&path, &enrol_bytes);
    }
    let eyes: Vec<(Role, &wfiris_experiment::EyeSource)> = match (args.eye, &impostor) {
        (Which::Impostor, Some(i)) => vec![(Role::Impostor, i)],
        (Which::Both, Some(i)) => vec![(Role::Enrolled, &enrolled), (Role::Impostor, i)],
        _ => vec![(Role::Enrolled, &enrolled)],
    };
    let out = &args.out;
    let each = |r: &CaptureRecord, img: GreyImage| -> Result<(), ExperimentError> {
        let adc_bits = cameras
            .iter()
            .find(|c| c.name() == r.optics)
            .map_or(traditional_bits, |c| c.sensor().adc_bits);
        let bytes =
            frame_bytes(&img, args.depth, adc_bits, &frame_meta(r)).map_err(as_storage(out))?;
        write_frame(out, single_file, r, &bytes)
    };
    let bar = bar();
    let progress = |p: wfiris_experiment::Progress| show(&bar, p.stage, p.done, p.total);
    let records = capture_series(&pipeline, &cameras, &settings, &eyes, &each, &progress)
        .map_err(from_series)?;
    bar.finish_and_clear();
    if single_file {
        return Ok(());
    }
    write(&out.join(ENROLMENT_FILE), &enrol_bytes)?;
    let manifest = Manifest::of_capture(
        &settings,
        (&enrolled, impostor.as_ref()),
        args.pair.eyes.is_none() && args.image.is_none(),
        records,
    );
    write(&out.join(MANIFEST_FILE), to_json(&manifest).as_bytes())
}

/// A frame file that cannot be written, as the capture's error (reported as storage by [`from_series`]).
fn as_storage(out: &Path) -> impl Fn(CliError) -> ExperimentError + '_ {
    move |e| ExperimentError::Eyes {
        path: out.to_path_buf(),
        reason: e.message(),
    }
}

/// Writes a captured frame: to `out` itself when it is one `.png`, else to its place in the series.
fn write_frame(
    out: &Path,
    single_file: bool,
    r: &CaptureRecord,
    bytes: &[u8],
) -> Result<(), ExperimentError> {
    let path = if single_file {
        out.to_path_buf()
    } else {
        let p = out.join(series_path(r));
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).map_err(|e| ExperimentError::Eyes {
                path: parent.to_path_buf(),
                reason: e.to_string(),
            })?;
        }
        p
    };
    write(&path, bytes).map_err(as_storage(out))
}

/// A capture's error: a frame that could not be written is storage (exit 3), the rest as the options' errors.
fn from_series(e: ExperimentError) -> CliError {
    match e {
        ExperimentError::Eyes { path, reason } => {
            CliError::storage(format!("{}: {reason}", path.display()))
        }
        other => as_option(other),
    }
}

/// The settings, cameras and whether `--out` is one `.png` file, of a `capture`.
fn capture_plan(args: &CaptureArgs) -> CliResult<(Settings, Vec<Camera>, bool)> {
    let settings = Settings {
        seed: args.pair.seed,
        ..Settings::paper_with(
            distances_mm("--distances-in", &args.distances)?,
            args.trials,
        )
    };
    let cameras = cameras(&args.optics, &settings.distances_mm)?
        .into_iter()
        .map(|c| args.light.apply(c))
        .collect::<CliResult<Vec<_>>>()?;
    // Trials and the number of frames are bounded before any work (each eye's series is checked again).
    settings.validate(cameras.len(), 1, 0).map_err(as_option)?;
    let single_file = args
        .out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    Ok((settings, cameras, single_file))
}

/// `capture --target edge`: frames of the slanted-edge target through each camera at each distance, with the
/// noise of the sweep's seeds.
fn capture_edge(args: &CaptureArgs) -> CliResult {
    let (settings, cameras, single_file) = capture_plan(args)?;
    let frames = cameras.len() * settings.distances_mm.len() * settings.trials;
    if single_file && frames != 1 {
        return Err(CliError::input(format!(
            "--out {}: one frame goes in a .png file, these options make {frames} (give a folder)",
            args.out.display()
        )));
    }
    if single_file {
        check_writable(&args.out)?;
    } else {
        check_writable_dir(&args.out)?;
    }
    let mut each = |r: &CaptureRecord,
                    img: GreyImage,
                    meta: &FrameMeta,
                    adc_bits: u32|
     -> Result<(), ExperimentError> {
        let bytes = frame_bytes(&img, args.depth, adc_bits, meta).map_err(as_storage(&args.out))?;
        write_frame(&args.out, single_file, r, &bytes)
    };
    edge_series(&cameras, &settings, &EdgeTarget::default(), &mut each).map_err(from_series)?;
    Ok(())
}

#[derive(Args)]
pub struct DecodeArgs {
    /// A raw frame of the camera (PNG or another image format; 8 or 16 bit).
    frame: PathBuf,
    /// Where the decoded frame goes (PNG).
    #[arg(long)]
    out: PathBuf,
    /// 16: a 16-bit PNG (full range); 8: an 8-bit PNG.
    #[arg(long, value_enum, default_value = "16")]
    depth: Depth,
    #[command(flatten)]
    camera: FrameArgs,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

pub fn decode(args: DecodeArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    if args.camera.optics.is_none() {
        return Err(CliError::input("decode needs --optics CAMERA"));
    }
    check_writable(&args.out)?;
    let decoder = args.camera.decoder(&pipeline)?.expect("--optics given");
    let decoded = decoder.decode_file(&args.frame)?;
    let filter = match decoded.filter {
        FilterChoice::Raw => None,
        FilterChoice::Filter(i) => Some(i),
    };
    let mut meta = FrameMeta::new();
    meta.insert("decoded_from".into(), args.frame.display().to_string());
    meta.insert("decode".into(), decoder.decoder().mode().as_str().into());
    if let Some(i) = filter {
        meta.insert("filter".into(), i.to_string());
    }
    if let Some(d) = decoded.distance_mm {
        meta.insert("distance_estimate_mm".into(), d.to_string());
    }
    let bytes = frame_bytes(&decoded.image, args.depth, 16, &meta)?;
    write(&args.out, &bytes)?;
    #[derive(Serialize)]
    struct Out {
        frame: String,
        out: String,
        decode: DecodeMode,
        filter: Option<usize>,
        distance_estimate_in: Option<f64>,
    }
    print(&to_json(&Out {
        frame: args.frame.display().to_string(),
        out: args.out.display().to_string(),
        decode: decoder.decoder().mode(),
        filter,
        distance_estimate_in: decoded.distance_mm.map(|d| d / MM_PER_IN),
    }))
}
