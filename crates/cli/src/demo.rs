//! `wfiris demo`: the README's first command. It runs on built-in defaults only (the paper's cameras and our
//! designed element) and writes a self-contained HTML report with its figures.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use wfiris_optics::spec::PRESETS;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{through_focus, Camera};

use wfiris_capture::{blur, capture_engine, Detector};
use wfiris_decode::{design, DecodeMode, FilterBank, FilterDesign, BANK3_RANGES_IN};
use wfiris_experiment::Settings;
use wfiris_iris::{IrisConfig, Pipeline};

use crate::error::{write_error, CliError, CliResult};
use crate::optics_cmd::{decoded_figure, mask_figure, through_focus_figure, write_psf_png};
use crate::output::ensure_parent;
use crate::simulate_cmd::{run_cameras, score_figure, synthetic_eyes};

#[derive(Args)]
pub struct DemoArgs {
    /// Folder the report is written to.
    #[arg(long, default_value = "report")]
    out: PathBuf,
}

/// Distances of the through-focus figures and the MTF table: the paper's 18–28 in range.
const RANGE_IN: (f64, f64, f64) = (18.0, 28.0, 0.5);
/// Captures per distance and eye in the demo's experiment: the paper's ten.
const DEMO_TRIALS: usize = 10;
/// Frequency the depth-of-field table quotes, cycles/mm at the sensor.
const TABLE_FREQ_LPMM: f64 = 20.0;

pub fn run(args: DemoArgs) -> CliResult {
    let out = args.out;
    ensure_parent(&out.join("index.html"))?;
    let cameras = PRESETS
        .iter()
        .map(|name| Camera::preset(name))
        .collect::<Result<Vec<_>, _>>()?;
    let steps = ((RANGE_IN.1 - RANGE_IN.0) / RANGE_IN.2).round() as usize;
    let distances: Vec<f64> = (0..=steps)
        .map(|i| (RANGE_IN.0 + RANGE_IN.2 * i as f64) * MM_PER_IN)
        .collect();

    let bar = ProgressBar::new(cameras.len() as u64 * 4).with_style(
        ProgressStyle::with_template("{msg:>28} [{bar:30}] {pos}/{len} {elapsed}")
            .expect("static template")
            .progress_chars("=> "),
    );
    let mut rows = String::new();
    let mut figures = String::new();
    for camera in &cameras {
        let name = camera.name();
        bar.set_message(format!("{name}: MTF through focus"));
        through_focus_figure(camera, &distances, 120.0, false, false)?
            .render(&out.join(format!("{name}-mtf.png")))?;
        bar.inc(1);
        bar.set_message(format!("{name}: PTF through focus"));
        through_focus_figure(camera, &distances, 120.0, true, false)?
            .render(&out.join(format!("{name}-ptf.png")))?;
        bar.inc(1);
        bar.set_message(format!("{name}: PSFs"));
        let planes = through_focus(
            camera,
            &[18.0 * MM_PER_IN, 21.5 * MM_PER_IN, 28.0 * MM_PER_IN],
            false,
        )?;
        for p in &planes {
            let side = planes[0]
                .psf
                .energy_window(0.995)
                .max(planes[2].psf.energy_window(0.995));
            write_psf_png(
                &p.psf.crop(side),
                &out.join(format!("{name}-psf-{:.1}in.png", p.distance_mm / MM_PER_IN)),
                true,
            )?;
        }
        bar.inc(1);
        bar.set_message(format!("{name}: table"));
        let mtf20: Vec<f64> = through_focus(camera, &distances, false)?
            .iter()
            .map(|p| p.psf.mtf_x(&[TABLE_FREQ_LPMM])[0])
            .collect();
        let (lo, hi) = mtf20
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &m| (lo.min(m), hi.max(m)));
        let mask = match camera.mask_stats() {
            Some(s) => format!("{:.1} µm PV ({:.1} waves)", s.pv_sag_um, s.pv_waves),
            None => "none".into(),
        };
        writeln!(
            rows,
            "<tr><td>{name}</td><td>F/{}</td><td>{:.2} mm</td><td>{mask}</td><td>{lo:.3}</td><td>{hi:.3}</td></tr>",
            camera.f_number(),
            camera.epd_mm()
        )
        .unwrap();
        if camera.mask().is_some() {
            mask_figure(camera)?.render(&out.join(format!("{name}-mask.png")))?;
        }
        bar.inc(1);
        write!(
            figures,
            "<h2>{name}</h2><p>{}</p><div class=row><img src='{name}-mtf.png'><img src='{name}-ptf.png'></div>\
             <p>PSF (log scale, 4 decades) at 18, 21.5 and 28 in:</p><div class=row>\
             <img class=psf src='{name}-psf-18.0in.png'><img class=psf src='{name}-psf-21.5in.png'>\
             <img class=psf src='{name}-psf-28.0in.png'></div>{}",
            camera.spec().description,
            if camera.mask().is_some() {
                format!("<div class=row><img src='{name}-mask.png'></div>")
            } else {
                String::new()
            }
        )
        .unwrap();
    }
    bar.finish_and_clear();

    // The experiment on the built-in default: synthetic eyes, the three cameras, bank3 decoding for the mask.
    let pipeline =
        Pipeline::new(IrisConfig::default()).map_err(|e| CliError::failure(e.to_string()))?;
    let settings = Settings {
        distances_mm: distances.clone(),
        trials: DEMO_TRIALS,
        decode: DecodeMode::Bank3,
        detector: Detector::default(),
        filter: FilterDesign::default(),
        seed: 2005,
    };
    let (eyes, enrol_scene) = synthetic_eyes(3, settings.seed)?;
    let results = run_cameras(&pipeline, &cameras, &settings, &eyes, enrol_scene)?;
    score_figure(&results, pipeline.config().matching.threshold)
        .render(&out.join("score-vs-distance.png"))?;
    let mut dof_rows = String::new();
    for r in &results {
        writeln!(
            dof_rows,
            "<tr><td>{}</td><td>{}</td><td>{:.1} in</td><td>{}</td><td>{:.1}</td></tr>",
            r.optics,
            format!("{:?}", r.decode).to_lowercase(),
            r.dof_in,
            r.dof_range_in
                .map_or("—".into(), |(a, b)| format!("{a}–{b} in")),
            r.best_focus_ratio
        )
        .unwrap();
    }
    // The masked cameras' transfer functions after decoding with the paper's three filters (Figs. 18 and 20).
    let mut decoded_html = String::new();
    for camera in cameras.iter().filter(|c| c.mask().is_some()) {
        let name = camera.name();
        let det = &settings.detector;
        let engine = capture_engine(camera, det).map_err(|e| CliError::failure(e.to_string()))?;
        let bank = FilterBank::from_ranges(
            camera,
            &engine,
            &settings.distances_mm,
            &BANK3_RANGES_IN,
            det,
            &settings.filter,
        );
        for phase in [false, true] {
            let whole_inches: Vec<f64> = (18..=28).map(|d| d as f64 * MM_PER_IN).collect();
            decoded_figure(camera, &engine, &whole_inches, &bank, phase)?.render(&out.join(
                format!("{name}-{}-decoded.png", if phase { "ptf" } else { "mtf" }),
            ))?;
        }
        write!(
            decoded_html,
            "<p>{name}: optics × pixel × the paper's three decoding filters (each distance decoded by the filter of \
             its range), up to the pixel Nyquist frequency. The dashed lines on the phase are the paper's ±π/3 bound.\
             </p><div class=row><img src='{name}-mtf-decoded.png'><img src='{name}-ptf-decoded.png'></div>"
        )
        .unwrap();
    }
    // A captured and a decoded eye at three distances.
    let mut eyes_html = String::new();
    let det = &settings.detector;
    for camera in &cameras {
        let engine = capture_engine(camera, det).map_err(|e| CliError::failure(e.to_string()))?;
        let filter = camera.mask().map(|_| {
            design(
                camera,
                &engine,
                &settings.distances_mm,
                det,
                &settings.filter,
            )
        });
        write!(
            eyes_html,
            "<p>{}: captured{}</p><div class=row>",
            camera.name(),
            if filter.is_some() {
                " (top) and decoded with the wide filter (bottom)"
            } else {
                ""
            }
        )
        .unwrap();
        let mut decoded_row = String::new();
        for d_in in [18.0, 21.5, 28.0] {
            let d = d_in * MM_PER_IN;
            let psf = engine.psf(&camera.pupil_phase(d)?);
            let clean = blur(camera, &psf, &eyes.0.scenes[0], d, det)
                .map_err(|e| CliError::failure(e.to_string()))?;
            let raw = det.expose(&clean, camera.f_number(), 1);
            let name = format!("{}-capture-{d_in}in.png", camera.name());
            raw.save_png(&out.join(&name))
                .map_err(|e| CliError::failure(e.to_string()))?;
            write!(
                eyes_html,
                "<figure><img class=eye src='{name}'><figcaption>{d_in} in</figcaption></figure>"
            )
            .unwrap();
            if let Some(f) = &filter {
                let name = format!("{}-decoded-{d_in}in.png", camera.name());
                f.apply(&raw)
                    .save_png(&out.join(&name))
                    .map_err(|e| CliError::failure(e.to_string()))?;
                write!(decoded_row, "<figure><img class=eye src='{name}'><figcaption>{d_in} in</figcaption></figure>").unwrap();
            }
        }
        eyes_html.push_str("</div>");
        if !decoded_row.is_empty() {
            write!(eyes_html, "<div class=row>{decoded_row}</div>").unwrap();
        }
    }
    let html = format!(
        "<!doctype html><meta charset=utf-8><title>wfiris demo</title>\
         <style>body{{font-family:sans-serif;max-width:1900px;margin:2em}}img{{max-width:900px;margin:4px}}\
         img.psf{{width:300px}}img.eye{{width:260px}}figure{{margin:4px}}.row{{display:flex;flex-wrap:wrap}}td,th{{padding:4px 10px;border-bottom:1px solid #ddd}}</style>\
         <h1>wfiris demo: the paper's cameras and the designed element through focus</h1>\
         <h2>Iris score against object distance</h2>\
         <p>Synthetic eyes (a person's left eye enrolled at best focus through <i>traditional</i>, the right eye as \
         the other eye), {DEMO_TRIALS} noisy captures per distance and eye every 0.5 in, every capture segmented \
         afresh; the masked cameras decoded with the paper's three filters, chosen by the distance estimated from \
         the iris diameter. The model, its assumptions and the results on real eyes: docs/simulation.md.</p>\
         <table><tr><th>camera</th><th>decoding</th><th>depth of field</th><th>range</th>\
         <th>best-focus ratio</th></tr>{dof_rows}</table>\
         <div class=row><img src='score-vs-distance.png'></div>{eyes_html}\
         <h2>After decoding</h2>{decoded_html}\
         <h2>Optics</h2>\
         <p>Object distances 18–28 in, focus at 21.5 in, 780 nm. MTF along fx at the sensor, optics only \
         (no pixel, no decoding).</p>\
         <table><tr><th>camera</th><th>F#</th><th>EPD</th><th>mask</th>\
         <th>min MTF at {TABLE_FREQ_LPMM} lp/mm, 18–28 in</th><th>max</th></tr>{rows}</table>{figures}"
    );
    let index = out.join("index.html");
    std::fs::write(&index, html).map_err(|e| write_error(&index, e))?;
    eprintln!("wrote {}", index.display());
    Ok(())
}
