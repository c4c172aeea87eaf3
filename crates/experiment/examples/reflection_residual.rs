//! What the corneal reflection leaves in a frame once the decoder has taken it out: the same scene and noise seed
//! captured with the reflection and without it, and the frame with it, reflection removed, set against the frame
//! without it — raw, decoded, segmented and encoded. A diagnostic for the masked cameras' loss to the reflection
//! (docs/simulation.md, "The corneal reflection").
//!
//! `cargo run --release -p wfiris-experiment --example reflection_residual -- [CAMERA] [SENSOR|-] [DISTANCES_IN,…]
//! [PERSONS]` (defaults: wfc-designed, the camera's own sensor, 17,18.5,21.5,25,28,30 in, persons 1–3, both eyes).
//!
//! Printed per distance, means over the eyes: the clipped pixels; the raw frame's RMS difference (white = 1) over
//! the clipped pixels and over the unclipped ones within 12 px of them; the decoded frames' RMS difference within
//! the limbus; the pupil and limbus centre errors of the frame with the reflection against the frame without it;
//! and the score of the code with the reflection against the code without it (1 = the same bits; a capture either
//! frame fails to encode counts 0).

use wfiris_capture::{capture_engine_over, Scene};
use wfiris_decode::ReflectionModel;
use wfiris_experiment::rig::Rig;
use wfiris_experiment::{synthetic_scene, Settings};
use wfiris_image::GreyImage;
use wfiris_iris::{IrisConfig, Pipeline};
use wfiris_optics::spec::{CameraSpec, PhotometryOverrides, SensorSpec};
use wfiris_optics::{units::MM_PER_IN, Camera};
use wfiris_synth::{render, EyeIdentity, Side};

fn rms(a: &GreyImage, b: &GreyImage, keep: impl Fn(usize, usize) -> bool) -> f64 {
    let (w, mut n, mut s) = (a.width(), 0usize, 0.0f64);
    for (i, (x, y)) in a.data().iter().zip(b.data()).enumerate() {
        if keep(i % w, i / w) {
            n += 1;
            s += ((x - y) as f64).powi(2);
        }
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut spec = CameraSpec::resolve(args.first().map_or("wfc-designed", |s| s.as_str()))?;
    if let Some(s) = args.get(1).filter(|s| *s != "-") {
        spec = spec.with_sensor(&SensorSpec::preset(s)?);
    }
    let camera = Camera::from_spec(&spec)?;
    let dark = camera.clone().with_photometry(&PhotometryOverrides {
        cornea_reflectance: Some(0.0),
        ..Default::default()
    })?;
    let distances_in: Vec<f64> = args
        .get(2)
        .map_or("17,18.5,21.5,25,28,30", |s| s.as_str())
        .split(',')
        .map(|v| v.parse())
        .collect::<Result<_, _>>()?;
    let persons: u32 = args.get(3).map_or(Ok(3), |s| s.parse())?;
    let settings = Settings::paper_with(distances_in.iter().map(|d| d * MM_PER_IN).collect(), 1);
    let pipeline = Pipeline::new(IrisConfig::default())?;
    let lit = Rig::new(&pipeline, &camera, &settings)?;
    let unlit = Rig::new(&pipeline, &dark, &settings)?;
    let det = &lit.detector;
    let model = ReflectionModel::new(
        &camera,
        &capture_engine_over(&camera, det, settings.filter_distances_mm())?,
        settings.filter_distances_mm(),
        det.subpixels,
    )?;
    let cfg = synthetic_scene(settings.seed);
    let eyes: Vec<(Scene, f64)> = (0..2 * persons)
        .map(|i| {
            let id = EyeIdentity::new(
                settings.seed,
                1 + i / 2,
                if i % 2 == 0 { Side::Left } else { Side::Right },
            );
            let (image, truth) = render(&id, 1, &cfg);
            let scene = Scene {
                image,
                mm_per_px: 1.0 / cfg.px_per_mm,
                corneal_apex_px: None,
            }
            .with_corneal_apex(truth.pupil.x as f64, truth.pupil.y as f64);
            (scene, truth.limbus.r as f64 * 2.0 / cfg.px_per_mm)
        })
        .collect();
    println!(
        "{} on {}: {} eyes\ndistance_in clipped_px raw_rms_clipped raw_rms_near decoded_rms_iris pupil_err_px limbus_err_px score_vs_unlit fitted",
        camera.name(),
        args.get(1).map_or("its sensor", |s| s.as_str()),
        eyes.len()
    );
    for &d_in in &distances_in {
        let d = d_in * MM_PER_IN;
        let (at_lit, at_unlit) = (lit.at(d)?, unlit.at(d)?);
        let mut sums = [0.0f64; 7];
        let mut fitted = 0;
        for (k, (scene, iris_mm)) in eyes.iter().enumerate() {
            let seed = 1000 + k as u64;
            let a = lit.as_read(at_unlit.capture(scene, seed)?);
            let b = lit.as_read(at_lit.capture(scene, seed)?);
            let w = b.width();
            let clipped: Vec<bool> = b
                .data()
                .iter()
                .map(|&v| v >= wfiris_decode::reflection::SATURATED)
                .collect();
            let near = |x: usize, y: usize| {
                let r = 12usize;
                let (x0, y0) = (x.saturating_sub(r), y.saturating_sub(r));
                (y0..(y + r + 1).min(b.height()))
                    .any(|yy| (x0..(x + r + 1).min(w)).any(|xx| clipped[yy * w + xx]))
            };
            if std::env::var_os("VERBOSE").is_some() {
                let px_mm = camera.sensor().pitch_um * 1e-3 / camera.magnification(d)?;
                let truth = camera.photometry().glint_white_mm2() / (px_mm * px_mm);
                println!(
                    "   {d_in} eye {k}: true flux {truth:.0}, fit {:?}",
                    model.fit(&b)
                );
            }
            let removed = model.remove(&b);
            fitted += removed.is_some() as usize;
            let removed = removed.unwrap_or_else(|| b.clone());
            let decoder = lit.decoder_at(d, *iris_mm);
            let (da, db) = (
                decoder.decode(a.clone())?.image,
                decoder.decode(b.clone())?.image,
            );
            let (ea, eb) = (pipeline.encode(&da), pipeline.encode(&db));
            sums[0] += clipped.iter().filter(|&&c| c).count() as f64;
            sums[1] += rms(&removed, &a, |x, y| clipped[y * w + x]);
            sums[2] += rms(&removed, &a, |x, y| !clipped[y * w + x] && near(x, y));
            if let (Ok(ea), Ok(eb)) = (&ea, &eb) {
                let (p, l) = (ea.segmentation.pupil, ea.segmentation.limbus);
                sums[3] += rms(&da, &db, |x, y| {
                    (x as f32 - l.x).hypot(y as f32 - l.y) < l.r
                });
                let (pb, lb) = (eb.segmentation.pupil, eb.segmentation.limbus);
                sums[4] += (p.x - pb.x).hypot(p.y - pb.y) as f64;
                sums[5] += (l.x - lb.x).hypot(l.y - lb.y) as f64;
                sums[6] += lit.score(&Some(eb.code.clone()), &ea.code);
            }
        }
        let n = eyes.len() as f64;
        println!(
            "{d_in:>10.1} {:>9.0} {:>15.4} {:>12.4} {:>16.4} {:>12.2} {:>13.2} {:>14.3} {fitted}/{}",
            sums[0] / n,
            sums[1] / n,
            sums[2] / n,
            sums[3] / n,
            sums[4] / n,
            sums[5] / n,
            sums[6] / n,
            eyes.len()
        );
    }
    Ok(())
}
