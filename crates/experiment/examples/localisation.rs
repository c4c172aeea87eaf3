//! Segmentation against ground truth through focus: synthetic eyes captured through a camera at each distance,
//! decoded as the sweep decodes them, the share localised (centres within 3 px, radii within 5 %).
//!
//! `cargo run --release -p wfiris-experiment --example localisation -- [CAMERA] [EYES] [FROM:TO:STEP in] [FIRST_PERSON]`
//! (defaults: traditional, 12 eyes — the left and right eyes of 6 people from person 1, one image each — and
//! 17:27:0.5 in; persons 1–6 are the eyes the blur-matched segmentation was developed on).
//! `VERBOSE=1` prints every capture's circles beside the true ones.

use wfiris_capture::Scene;
use wfiris_experiment::localisation::{localise_through_focus, KnownEye};
use wfiris_experiment::{synthetic_scene, Settings};
use wfiris_iris::{IrisConfig, Pipeline};
use wfiris_optics::{units::MM_PER_IN, Camera};
use wfiris_synth::{render, EyeIdentity, Side};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let camera =
        Camera::preset(args.first().map_or("traditional", |s| s.as_str())).expect("preset");
    let n: u32 = args.get(1).map_or(12, |s| s.parse().expect("eyes"));
    let range: Vec<f64> = args
        .get(2)
        .map_or("17:27:0.5", |s| s.as_str())
        .split(':')
        .map(|v| v.parse().expect("range"))
        .collect();
    let first: u32 = args.get(3).map_or(1, |s| s.parse().expect("first person"));
    let steps = ((range[1] - range[0]) / range[2]).round() as usize;
    let distances_mm = (0..=steps)
        .map(|i| (range[0] + range[2] * i as f64) * MM_PER_IN)
        .collect();
    let settings = Settings::paper_with(distances_mm, 1);
    let cfg = synthetic_scene(settings.seed);
    let eyes: Vec<KnownEye> = (0..n)
        .map(|i| {
            let id = EyeIdentity::new(
                settings.seed,
                first + i / 2,
                if i % 2 == 0 { Side::Left } else { Side::Right },
            );
            let (image, truth) = render(&id, 1 + i % 3, &cfg);
            KnownEye {
                scene: Scene {
                    image,
                    mm_per_px: 1.0 / cfg.px_per_mm,
                    corneal_apex_px: None,
                },
                truth,
            }
        })
        .collect();
    let pipeline = Pipeline::new(IrisConfig::default()).expect("defaults");
    let rows = localise_through_focus(&pipeline, &camera, &settings, &eyes).expect("run");
    println!(
        "{}: {} eyes, decode {:?}",
        camera.name(),
        n,
        settings.decode
    );
    println!(
        "distance_in localised refused  worst: pupil_c limbus_c pupil_r limbus_r  blur_px(median)  localised_if_unshifted  max_shift_px"
    );
    let verbose = std::env::var_os("VERBOSE").is_some();
    for r in rows {
        if verbose {
            for (o, b) in r.outcomes.iter().zip(&r.edge_blur_px) {
                if let Some(o) = o {
                    let c = |c: &wfiris_iris::Circle| format!("({:.1},{:.1},{:.1})", c.x, c.y, c.r);
                    println!(
                        "   {:.1} in blur {:?}: pupil {} truth {}  limbus {} truth {}  system shift ({:.2}, {:.2})",
                        r.distance_in,
                        b,
                        c(&o.found.0),
                        c(&o.truth.0),
                        c(&o.found.1),
                        c(&o.truth.1),
                        o.system_shift_px.0,
                        o.system_shift_px.1
                    );
                }
            }
        }
        let worst = |f: fn(&wfiris_experiment::localisation::Localisation) -> f64| {
            r.outcomes.iter().flatten().map(f).fold(0.0, f64::max)
        };
        println!(
            "{:>10.2} {:>5}/{:<3} {:>6}   {:>7.2} {:>8.2} {:>7.3} {:>8.3}  {:>6.2}  {:>5}  {:>5.2}",
            r.distance_in,
            r.localised,
            r.captures,
            r.refused,
            worst(|o| o.pupil_centre_px),
            worst(|o| o.limbus_centre_px),
            worst(|o| o.pupil_radius_rel),
            worst(|o| o.limbus_radius_rel),
            {
                let mut b: Vec<f32> = r.edge_blur_px.iter().flatten().copied().collect();
                b.sort_by(f32::total_cmp);
                b.get(b.len() / 2).copied().unwrap_or(f32::NAN)
            },
            r.localised_unshifted,
            worst(|o| o.system_shift_px.0.hypot(o.system_shift_px.1)),
        );
    }
}
