//! The demo report (`wfiris demo`, the README's first command): the paper's cameras and the designed element
//! through focus, the imaging-volume experiment on the built-in synthetic eyes, and its figures, as one HTML page.

use std::path::{Path, PathBuf};

use serde::Serialize;
use wfiris_decode::DecodeMode;
use wfiris_experiment::volume::{VolumeGrid, VolumeSpec, DEFAULT_SOURCES};
use wfiris_experiment::{
    run_synthetic, run_volume, synthetic_eye, synthetic_scene, CameraResult, Progress, Rig,
    Settings,
};
use wfiris_iris::{IrisConfig, Pipeline};
use wfiris_optics::spec::PRESETS;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{through_focus, Camera};
use wfiris_synth::{EyeIdentity, Side};

use crate::charts::{
    decoded_chart, mask_map, score_chart, through_focus_chart, write_psf_png, PHASE_MTF_FLOOR,
};
use crate::error::{ReportError, Result};
use crate::templates::{render, STYLE};
use crate::volume::volume_slice;

/// Frequency the optics table quotes, cycles/mm at the sensor.
pub const TABLE_FREQ_LPMM: f64 = 20.0;
/// Distances of the PSF pictures and of the captured eyes, inches: the range's ends and the focus.
const PICTURE_DISTANCES_IN: [f64; 3] = [18.0, 21.5, 28.0];
/// Highest frequency of the through-focus figures, cycles/mm.
const FIGURE_MAX_LPMM: f64 = 120.0;
/// The demo's slice of the imaging volume: the enrolled eye at y = 0, on the axis and 20 mm to either side (the
/// whole iris leaves the 1/3-in frame past ±17.7 mm at 21.5 in), at 15 to 30 in by 5 (past the plain lens's depth
/// of field on both sides), one capture each and 3 impostor enrolments: 12 positions, ≈ 1 s each on 2 cores, which
/// is what the demo's minute leaves. `wfiris volume` runs the whole grid.
pub const DEMO_VOLUME_X_MM: [f64; 3] = [-20.0, 0.0, 20.0];
pub const DEMO_VOLUME_DISTANCES_IN: [f64; 4] = [15.0, 20.0, 25.0, 30.0];

#[derive(Serialize)]
struct OpticsRow {
    name: String,
    description: String,
    f_number: f64,
    epd_mm: f64,
    mask: String,
    has_mask: bool,
    mtf_min: f64,
    mtf_max: f64,
}

#[derive(Serialize)]
struct Captures {
    camera: String,
    distances_in: Vec<f64>,
    decoded: bool,
}

#[derive(Serialize)]
struct VolumeRow {
    optics: String,
    slice: String,
    recognised: usize,
    captured: usize,
    area_in2: f64,
}

#[derive(Serialize)]
struct Page<'a> {
    style: &'a str,
    volume: Vec<VolumeRow>,
    volume_x_mm: [f64; 3],
    volume_distances_in: [f64; 4],
    trials: usize,
    results: &'a [CameraResult],
    captures: Vec<Captures>,
    decoded: Vec<String>,
    optics: Vec<OpticsRow>,
    table_freq: f64,
    phase_floor: f64,
}

fn inches(d: &[f64]) -> Vec<f64> {
    d.iter().map(|d| d * MM_PER_IN).collect()
}

/// One camera's optics figures — MTF and PTF through focus, PSFs at three distances, the mask — and its row of the
/// optics table.
fn optics_section(camera: &Camera, distances_mm: &[f64], out: &Path) -> Result<OpticsRow> {
    let name = camera.name();
    for phase in [false, true] {
        let file = format!("{name}-{}.png", if phase { "ptf" } else { "mtf" });
        through_focus_chart(camera, distances_mm, FIGURE_MAX_LPMM, phase, false)?
            .render(&out.join(file))?;
    }
    let planes = through_focus(camera, &inches(&PICTURE_DISTANCES_IN), false)?;
    let side = planes[0]
        .psf
        .energy_window(0.995)
        .max(planes[2].psf.energy_window(0.995));
    for p in &planes {
        let file = format!("{name}-psf-{:.1}in.png", p.distance_mm / MM_PER_IN);
        write_psf_png(&p.psf.crop(side), &out.join(file), true)?;
    }
    let mtf: Vec<f64> = through_focus(camera, distances_mm, false)?
        .iter()
        .map(|p| p.psf.mtf_x(&[TABLE_FREQ_LPMM])[0])
        .collect();
    let (mtf_min, mtf_max) = mtf
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), &m| (lo.min(m), hi.max(m)));
    if camera.mask().is_some() {
        mask_map(camera)?.render(&out.join(format!("{name}-mask.png")))?;
    }
    Ok(OpticsRow {
        name: name.to_string(),
        description: camera.spec().description.clone(),
        f_number: camera.f_number(),
        epd_mm: camera.epd_mm(),
        mask: match camera.mask_stats() {
            Some(s) => format!("{:.1} µm PV ({:.1} waves)", s.pv_sag_um, s.pv_waves),
            None => "none".into(),
        },
        has_mask: camera.mask().is_some(),
        mtf_min,
        mtf_max,
    })
}

/// Runs the demo into `out` (created if needed) and returns the path of its `index.html`; `progress` hears of each
/// stage.
pub fn run(out: &Path, progress: &(dyn Fn(Progress) + Sync)) -> Result<PathBuf> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::io(out, e))?;
    let cameras = PRESETS
        .iter()
        .map(|name| Camera::preset(name))
        .collect::<Result<Vec<_>, _>>()?;
    let settings = Settings::paper();
    let distances = &settings.distances_mm;

    let mut optics = Vec::new();
    for (i, camera) in cameras.iter().enumerate() {
        progress(Progress::new(camera.name(), i, cameras.len()));
        optics.push(optics_section(camera, distances, out)?);
    }

    // The experiment on the built-in default: synthetic eyes, every camera, bank3 decoding for the masks.
    let pipeline = Pipeline::new(IrisConfig::default())?;
    let results = run_synthetic(&pipeline, &cameras, &settings, 3, progress)?;
    score_chart(&results, pipeline.config().matching.threshold)
        .render(&out.join("score-vs-distance.png"))?;

    // The masked cameras' transfer functions after decoding with the three filters (Figs. 18 and 20), and a
    // captured eye at three distances — decoded with the wide filter the bank's distance estimate looks through.
    let whole_inches: Vec<f64> = (18..=28).map(|d| d as f64 * MM_PER_IN).collect();
    let (mut decoded, mut captures) = (Vec::new(), Vec::new());
    // The enrolled eye's first probe image (person 1, left).
    let eye = EyeIdentity::new(settings.seed, 1, Side::Left);
    let (left, _) = synthetic_eye(&eye, 1, &synthetic_scene(settings.seed));
    for camera in &cameras {
        let name = camera.name();
        let rig = Rig::new(&pipeline, camera, &settings)?;
        if let Some(bank) = rig.decoder().bank() {
            for phase in [false, true] {
                let file = format!("{name}-{}-decoded.png", if phase { "ptf" } else { "mtf" });
                decoded_chart(camera, rig.engine(), &whole_inches, &bank, phase)?
                    .render(&out.join(file))?;
            }
            decoded.push(name.to_string());
        }
        let decodes = rig.decoder().mode() != DecodeMode::None;
        for d_in in PICTURE_DISTANCES_IN {
            let d = d_in * MM_PER_IN;
            let raw = rig.at(d)?.capture(&left.scenes[0], 1)?;
            raw.save_png(&out.join(format!("{name}-capture-{d_in}in.png")))?;
            if decodes {
                // As recognition sees it: the reflection taken out, the bank's filter for the estimated distance.
                let decoded = rig
                    .decoder_at(d, left.iris_diameter_mm)
                    .decode(rig.as_read(raw))?;
                decoded
                    .image
                    .save_png(&out.join(format!("{name}-decoded-{d_in}in.png")))?;
            }
        }
        captures.push(Captures {
            camera: name.to_string(),
            distances_in: PICTURE_DISTANCES_IN.to_vec(),
            decoded: decodes,
        });
    }
    // One slice of the imaging volume (issue 15): whole face frames through every camera.
    let spec = VolumeSpec {
        grid: VolumeGrid {
            xs_mm: DEMO_VOLUME_X_MM.to_vec(),
            ys_mm: vec![0.0],
            distances_mm: inches(&DEMO_VOLUME_DISTANCES_IN),
        },
        trials: 1,
        impostors: 3,
        sources: DEFAULT_SOURCES,
        people: 1,
        criteria: Default::default(),
        yaw_deg: 0.0,
        pitch_deg: 0.0,
        field_decoding: Default::default(),
        enrol_captures: 1,
    };
    let report = run_volume(&pipeline, &cameras, &settings, &spec, progress)?;
    let mut volume = Vec::new();
    for (i, r) in report.cameras.iter().enumerate() {
        let slice = format!("{}-volume-slice.png", r.optics);
        volume_slice(&report, i, 0.0)?.render(&out.join(&slice))?;
        let recognised = r.cells.iter().filter(|c| c.recognised).count();
        volume.push(VolumeRow {
            optics: r.optics.clone(),
            slice,
            recognised,
            captured: r.cells.iter().filter(|c| c.captured).count(),
            // The recognised area of the x–z slice: positions × the x step × the distance step.
            area_in2: recognised as f64 * (DEMO_VOLUME_X_MM[1] - DEMO_VOLUME_X_MM[0]) / MM_PER_IN
                * (DEMO_VOLUME_DISTANCES_IN[1] - DEMO_VOLUME_DISTANCES_IN[0]),
        });
    }
    let html = render(
        "demo.html",
        Page {
            style: STYLE,
            volume,
            volume_x_mm: DEMO_VOLUME_X_MM,
            volume_distances_in: DEMO_VOLUME_DISTANCES_IN,
            trials: settings.trials,
            results: &results,
            captures,
            decoded,
            optics,
            table_freq: TABLE_FREQ_LPMM,
            phase_floor: PHASE_MTF_FLOOR,
        },
    )?;
    let index = out.join("index.html");
    wfiris_image::write_atomic(&index, html.as_bytes()).map_err(|e| ReportError::io(&index, e))?;
    Ok(index)
}
