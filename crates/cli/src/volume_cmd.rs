//! `wfiris volume`: where in (x, y, z) a person is recognised by each camera (issue 15), from whole face frames.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use wfiris_decode::DecodeMode;
use wfiris_experiment::population::Criteria;
use wfiris_experiment::volume::{
    real_eyes_for, FieldDecoding, VolumeGrid, VolumeReport, VolumeSpec, DEFAULT_DISTANCES_IN,
    DEFAULT_OPTICS, DEFAULT_SOURCES, DEFAULT_X_MM, DEFAULT_Y_MM,
};
use wfiris_experiment::{run_volume_with, Settings};
use wfiris_optics::range::parse_number_list;
use wfiris_optics::units::MM_PER_IN;

use crate::error::{CliError, CliResult};
use crate::iris_cmd::RecognitionArgs;
use crate::optics_cmd::{camera_on, distances_mm};
use crate::output::{bar, check_writable_dir, print, show, to_json, Format};
use crate::simulate_cmd::{as_option, LightArgs};

#[derive(Args)]
pub struct VolumeArgs {
    /// Cameras: preset names or camera files, comma-separated.
    #[arg(long, default_value = DEFAULT_OPTICS)]
    optics: String,
    /// Put every camera on this sensor preset (icx204: the paper's 1/3-in; icx285: 2/3-in); default the camera's.
    #[arg(long)]
    sensor: Option<String>,
    /// The enrolled eye's horizontal positions in the object plane, mm from the axis (list or START:STOP:STEP). The
    /// default grid reaches past the 1/3-in sensor's field and past every preset's depth of field, and runs in
    /// minutes (docs/benchmarks.md); refine it for a finer volume.
    #[arg(long = "x-mm", default_value = DEFAULT_X_MM, allow_hyphen_values = true)]
    x_mm: String,
    /// Its vertical positions, mm from the axis (down is positive).
    #[arg(long = "y-mm", default_value = DEFAULT_Y_MM, allow_hyphen_values = true)]
    y_mm: String,
    /// Object distances, inches: past every camera's depth of field on both sides by default.
    #[arg(
        long = "distances-in",
        default_value = DEFAULT_DISTANCES_IN,
        allow_hyphen_values = true
    )]
    distances: String,
    /// Distances the decoding filters are designed over, inches (the camera's design range).
    #[arg(
        long = "design-distances-in",
        default_value = "18:28:0.5",
        allow_hyphen_values = true
    )]
    design_distances: String,
    /// Captures of the face per position.
    #[arg(long, default_value_t = 2)]
    trials: usize,
    /// Further people's enrolled eyes every eye found is also scored against (beyond the population's own).
    #[arg(long, default_value_t = 5)]
    impostors: usize,
    /// People put at every position, each enrolled by its left eye and an impostor to the others. One (the
    /// default): person 1's eye, a position recognised when its mean genuine score reaches the threshold and every
    /// impostor stays below it. More: a population, a position recognised where its FNMR at --fmr (the distance's
    /// threshold from every impostor comparison there) is at most --max-fnmr. The run's cost grows with it.
    #[arg(long, default_value_t = 1)]
    people: usize,
    /// A population's false-match rate (with --people 2 or more).
    #[arg(long, default_value_t = 1e-3)]
    fmr: f64,
    /// A population's largest false non-match rate for a position to be recognised.
    #[arg(long = "max-fnmr", default_value_t = 0.01)]
    max_fnmr: f64,
    /// The head's yaw at every position, degrees (positive turns the nose to the frame's right); the eyes keep
    /// looking at the camera. At most 45 either way.
    #[arg(long = "yaw-deg", default_value_t = 0.0, allow_hyphen_values = true)]
    yaw_deg: f64,
    /// The head's pitch at every position, degrees (positive tilts the chin down). At most 45 either way.
    #[arg(long = "pitch-deg", default_value_t = 0.0, allow_hyphen_values = true)]
    pitch_deg: f64,
    /// Real eyes to set into the faces: a folder of eye folders (the evaluation layout, e.g. CASIA-IrisV1). Person
    /// k's left eye, enrolled from its first image, is the k-th eye; its other eye the (people + k)-th; the
    /// impostors the ones after (2 × people + impostors eyes are needed). Default: the faces' synthetic eyes.
    #[arg(long)]
    eyes: Option<PathBuf>,
    /// none, single, bank3 or oracle (masked cameras; plain lenses are not decoded).
    #[arg(long, default_value = "bank3")]
    decode: String,
    /// For cameras whose file models field aberrations: axis (every frame through the axis' filters), located
    /// (each eye found decoded again through filters designed at its field point, read from the frame) or oracle
    /// (at the enrolled eye's true field point: a comparison, not a device).
    #[arg(long = "field-decoding", default_value = "axis")]
    field_decoding: String,
    /// Best-focus captures each person is enrolled with (1–16); every eye found scores the best over them.
    /// Synthetic faces' eyes draw them from images of their own, real eyes (--eyes) from their first image and then
    /// their other sessions' images (never the probes), each capture with its own noise.
    #[arg(long, default_value_t = 1)]
    enrol_captures: usize,
    #[arg(long, default_value_t = 2005)]
    seed: u64,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
    /// Also write the figures (each camera's slices of the grid, the recognised cross-section against distance)
    /// and `volume.html` into this folder.
    #[arg(long)]
    report: Option<PathBuf>,
    #[command(flatten)]
    light: LightArgs,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

fn axis_mm(option: &str, text: &str) -> CliResult<Vec<f64>> {
    parse_number_list(option, text).map_err(|e| CliError::input(e.to_string()))
}

pub fn run(args: VolumeArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    let decode = DecodeMode::parse(&args.decode).ok_or_else(|| {
        CliError::input(format!(
            "--decode: unknown mode '{}' (none, single, bank3, oracle)",
            args.decode
        ))
    })?;
    let field_decoding = FieldDecoding::parse(&args.field_decoding).map_err(as_option)?;
    let grid = VolumeGrid {
        xs_mm: axis_mm("--x-mm", &args.x_mm)?,
        ys_mm: axis_mm("--y-mm", &args.y_mm)?,
        distances_mm: distances_mm("--distances-in", &args.distances)?,
    };
    let cameras = args
        .optics
        .split(',')
        .map(|name| {
            camera_on(name.trim(), args.sensor.as_deref()).and_then(|c| args.light.apply(c))
        })
        .collect::<CliResult<Vec<_>>>()?;
    for c in &cameras {
        for &d in &grid.distances_mm {
            c.check_distance(d)?;
        }
    }
    let mut settings = Settings {
        decode,
        seed: args.seed,
        ..Settings::paper_with(grid.distances_mm.clone(), args.trials)
    };
    settings.design_distances_mm = distances_mm("--design-distances-in", &args.design_distances)?;
    let spec = VolumeSpec {
        grid,
        trials: args.trials,
        impostors: args.impostors,
        sources: DEFAULT_SOURCES,
        people: args.people,
        criteria: Criteria {
            fmr: args.fmr,
            max_fnmr: args.max_fnmr,
        },
        yaw_deg: args.yaw_deg,
        pitch_deg: args.pitch_deg,
        field_decoding,
        enrol_captures: args.enrol_captures,
    };
    spec.validate(cameras.len()).map_err(as_option)?;
    if let Some(dir) = &args.report {
        check_writable_dir(dir)?;
    }
    let real = args
        .eyes
        .as_deref()
        .map(|dir| real_eyes_for(&spec, &pipeline.config().segment, dir))
        .transpose()
        .map_err(as_option)?;
    let bar = bar();
    let progress = |p: wfiris_experiment::Progress| show(&bar, p.stage, p.done, p.total);
    let report = run_volume_with(
        &pipeline,
        &cameras,
        &settings,
        &spec,
        real.as_deref(),
        &progress,
    )
    .map_err(as_option)?;
    bar.finish_and_clear();
    if let Some(dir) = &args.report {
        let page = wfiris_report::volume::write_volume_report(dir, &report)?;
        eprintln!("wrote {}", page.display());
    }
    match args.format {
        Format::Json => print(&to_json(&report)),
        Format::Csv => print(&csv(&report)),
        Format::Table => print(&table(&report)),
    }
}

fn csv(r: &VolumeReport) -> String {
    let mut out = String::from(
        "optics,x_mm,y_mm,distance_in,iris_inside,captures,genuine_mean,impostor_max,no_eye,located,\
         located_unshifted,wrong_filter,fnmr_at_fmr,recognised\n",
    );
    for c in &r.cameras {
        for cell in &c.cells {
            let imp = cell.impostor_max.iter().copied().fold(0.0, f64::max);
            // Empty for one person (the FNMR is a population's).
            let fnmr = cell
                .fnmr_at_fmr
                .map_or(String::new(), |f| format!("{f:.4}"));
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{:.4},{:.4},{},{},{},{},{},{}",
                c.optics,
                cell.x_mm,
                cell.y_mm,
                cell.distance_in,
                cell.iris_inside,
                cell.genuine.len(),
                cell.genuine_mean,
                imp,
                cell.no_eye,
                cell.located,
                cell.located_unshifted,
                cell.wrong_filter,
                fnmr,
                cell.recognised
            );
        }
    }
    out
}

fn table(r: &VolumeReport) -> String {
    let g = &r.grid;
    let round = |v: f64| (v * 1e3).round() / 1e3;
    let span = |v: &[f64]| format!("{}–{}", round(v[0]), round(v[v.len() - 1]));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Recognised volume: the enrolled eye at x {} mm × y {} mm × {} in ({} × {} × {} positions, {} captures \
         each, {} impostor enrolments; a cell is {:.3} in³). Recognised: mean genuine ≥ {} and every impostor < {}.",
        span(&g.xs_mm),
        span(&g.ys_mm),
        span(&g.distances_mm.iter().map(|d| d / MM_PER_IN).collect::<Vec<_>>()),
        g.xs_mm.len(),
        g.ys_mm.len(),
        g.distances_mm.len(),
        r.trials,
        r.impostors,
        r.cell_in3,
        r.threshold,
        r.threshold
    );
    let _ = writeln!(out, "Eyes: {}.", r.eyes);
    if let Some(c) = &r.criteria {
        let _ = writeln!(
            out,
            "A population: {} people at every position, each enrolled and an impostor to the others; recognised \
             instead where FNMR at FMR {} is at most {} (the distance's threshold from all of its impostor \
             comparisons; the interval resamples the people).",
            r.people, c.fmr, c.max_fnmr
        );
    }
    let _ = writeln!(
        out,
        "\n{:<16} {:>10} {:>18} {:>10} {:>14} {:>8} {:>8} {:>8} {:>7}",
        "camera",
        "volume in³",
        "95 % interval",
        "cm³",
        "iris in field",
        "no eye",
        "located",
        "unmoved",
        "wrong"
    );
    for c in &r.cameras {
        let iv = c
            .volume_interval_in3
            .map_or("—".to_string(), |i| format!("[{:.1}–{:.1}]", i.lo, i.hi));
        let _ = writeln!(
            out,
            "{:<16} {:>10.2} {:>18} {:>10.1} {:>10.2} in³ {:>8} {:>8} {:>8} {:>7}{}",
            c.optics,
            c.volume_in3,
            iv,
            c.volume_cm3,
            c.field_volume_in3,
            format!("{}/{}", c.no_eye_iris_inside, c.frames_iris_inside),
            format!("{}/{}", c.located_iris_inside, c.frames_iris_inside),
            format!(
                "{}/{}",
                c.located_unshifted_iris_inside, c.frames_iris_inside
            ),
            c.wrong_filter,
            if c.touches_grid_edge {
                "  (reaches the grid's edge: a lower bound)"
            } else {
                ""
            }
        );
    }
    let _ = writeln!(
        out,
        "\nRecognised positions per distance (of {} each):",
        g.xs_mm.len() * g.ys_mm.len()
    );
    let _ = write!(out, "{:<16}", "distance, in");
    for d in &g.distances_mm {
        let _ = write!(out, " {:>5}", (d / MM_PER_IN * 10.0).round() / 10.0);
    }
    out.push('\n');
    for c in &r.cameras {
        let _ = write!(out, "{:<16}", c.optics);
        for n in &c.recognised_per_distance {
            let _ = write!(out, " {n:>5}");
        }
        out.push('\n');
    }
    for c in &r.cameras {
        let most = c
            .patch_grid_per_distance
            .iter()
            .max_by_key(|g| g[0] * g[1])
            .copied()
            .unwrap_or([1, 1]);
        if most != [1, 1] {
            let _ = writeln!(
                out,
                "{}: its PSF changes over the field, up to {} × {} patches (worst interpolation L1 {:.2}).",
                c.optics, most[0], most[1], c.patch_interpolation_error
            );
        }
    }
    let _ = writeln!(
        out,
        "\nEvery frame has the lens's relative illumination; its PSF changes over the field where the camera file \
         models field aberrations ([lens.field]; the presets have none: docs/volume.md)."
    );
    out
}
