//! The synthetic eyes: segmentation of blurred and decoded captures against their true circles (the segmenter
//! searches at the scale of the measured blur, so defocused eyes are localised instead of refused or mislocated),
//! and their calibration against CASIA-IrisV1 (score distributions and texture spectrum).

use wfiris_capture::Scene;
use wfiris_experiment::localisation::{localise_through_focus, KnownEye, LocalisationRow};
use wfiris_experiment::{synthetic_scene, Settings};
use wfiris_iris::{IrisConfig, Pipeline};
use wfiris_optics::{units::MM_PER_IN, Camera};
use wfiris_synth::{render, EyeIdentity, Side};

/// The left and right eyes of six people, one image each.
fn eyes(seed: u64) -> Vec<KnownEye> {
    let cfg = synthetic_scene(seed);
    (0..12u32)
        .map(|i| {
            let side = if i % 2 == 0 { Side::Left } else { Side::Right };
            let (image, truth) = render(&EyeIdentity::new(seed, 1 + i / 2, side), 1 + i % 3, &cfg);
            KnownEye {
                scene: Scene {
                    image,
                    mm_per_px: 1.0 / cfg.px_per_mm,
                    corneal_apex_px: None,
                },
                truth,
            }
        })
        .collect()
}

fn run(camera: &str, distances_in: &[f64]) -> Vec<LocalisationRow> {
    // The bank's filters are designed over the paper's 18–28 in whatever the distances scored.
    let settings = Settings::paper_with(distances_in.iter().map(|v| v * MM_PER_IN).collect(), 1);
    let pipeline = Pipeline::new(IrisConfig::default()).unwrap();
    let camera = Camera::preset(camera).unwrap();
    let e = eyes(settings.seed);
    localise_through_focus(&pipeline, &camera, &settings, &e).unwrap()
}

fn localised(rows: &[LocalisationRow], distance_in: f64) -> usize {
    rows.iter()
        .find(|r| (r.distance_in - distance_in).abs() < 1e-9)
        .map(|r| r.localised)
        .unwrap()
}

#[test]
fn defocused_eyes_through_the_plain_lens_are_localised_not_refused() {
    // Best focus is 21.5 in. At 20 and 23 in the pupil's edge is blurred by σ ≈ 6 px (W020 ≈ 4 waves): the circle
    // search at the sharp scale refused or misplaced the limbus by up to 12 px there; at 19.5 and 24 in (σ ≈ 8–9 px)
    // it refused every capture.
    // Near the ends of the range (σ ≈ 12–13 px) both blurred lids cross the limbus: with rays all round it
    // its centre was pulled 4–9 px vertically (8 of 12 localised at 18.5 and at 25.0 in); the iris' sides alone
    // hold it. With the PSF scaled by the working F-number (10 % larger, docs/optics.md) and the eyes before their
    // calibration against CASIA, 25.0 in localised 9 of 12 (the blurred pupil's radius 5–9 % small); with the
    // calibrated eyes 11.
    let rows = run("traditional", &[18.5, 19.5, 20.0, 23.0, 24.0, 25.0]);
    for (d, at_least) in [
        (20.0, 11),
        (23.0, 11),
        (19.5, 11),
        (24.0, 11),
        (18.5, 11),
        (25.0, 10),
    ] {
        let n = localised(&rows, d);
        assert!(n >= at_least, "{d} in: {n} of 12 localised");
    }
    for r in rows
        .iter()
        .filter(|r| (19.5..=24.0).contains(&r.distance_in))
    {
        assert_eq!(r.refused, 0, "{} in: {} refused", r.distance_in, r.refused);
        assert_eq!(r.edge_blur_px.iter().flatten().count(), 12);
    }
}

#[test]
fn decoded_cubic_frames_are_localised_across_the_paper_range() {
    // The sweep's ends and its middle. Eyes with large irises (≈ 12.4 mm) are estimated nearer or farther than they
    // are (the estimate assumes the human mean 11.71 mm), and near a range's boundary bank3 decodes them with a
    // neighbouring range's filter, which does not take out the cubic's defocus-dependent shift: the whole decoded
    // frame moves by 2–4 px. The truth is carried by that displacement (`decoded_shift_px`, from the optics alone);
    // against the truth not carried, two of the twelve at 28 in were "missed" by ≈ (−3, −3) px.
    let rows = run("wfc-cubic", &[18.0, 23.0, 28.0]);
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert!(
            r.localised >= 11,
            "{} in: {} of 12 localised",
            r.distance_in,
            r.localised
        );
    }
    let far = rows.iter().find(|r| r.distance_in > 27.0).unwrap();
    // The ends filter's own residual shift at 28 in is 1.7 px a side (2.4 px); a neighbouring range's is 2.7 px a
    // side (3.8 px).
    let moved: Vec<_> = far
        .outcomes
        .iter()
        .flatten()
        .filter(|o| o.system_shift_px.0.hypot(o.system_shift_px.1) > 3.0)
        .collect();
    for o in far.outcomes.iter().flatten() {
        let off = (o.found.1.x - o.truth.1.x).hypot(o.found.1.y - o.truth.1.y);
        assert!(off < 3.0, "limbus {off} px off the displaced truth");
    }
    assert!(
        !moved.is_empty(),
        "no frame at 28 in decoded with a neighbouring filter"
    );
    for o in moved {
        // The displacement predicted from the optics is the one the segmenter sees, to within the localisation's
        // own scatter.
        let (dx, dy) = (
            (o.found.1.x - o.truth.1.x) as f64,
            (o.found.1.y - o.truth.1.y) as f64,
        );
        assert!(
            dx.hypot(dy) < 2.0,
            "limbus {dx}, {dy} px off the displaced truth"
        );
        assert!(
            o.centres_unshifted_px.1 > 1.5,
            "{:?}",
            o.centres_unshifted_px
        );
    }
}

// ---- The synthetic eyes against CASIA-IrisV1 (issue 11: "synthetic data is calibrated against real data by
// measurement, and the calibration is a test") ----

/// CASIA-IrisV1 (`../shared/data/casia-iris-v1`, 60 eyes × 7 images), `wfiris evaluate` with the defaults,
/// measured 2026-12-17: genuine mean and d′. The test compares with these where the data is absent and with a
/// fresh evaluation of the data where it is present (CI).
const CASIA_GENUINE_MEAN: f64 = 0.671;
const CASIA_D_PRIME: f64 = 5.40;
/// CASIA-IrisV1's texture-spectrum exponent, the same measurement (`texture_spectrum` example), 2026-12-17.
const CASIA_TEXTURE_EXPONENT: f64 = 1.50;

fn casia_dir() -> Option<std::path::PathBuf> {
    let data =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/casia-iris-v1");
    if data.is_dir() {
        return Some(data);
    }
    assert!(
        !std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0"),
        "CI must have ../shared/data/casia-iris-v1 ({})",
        data.display()
    );
    println!(
        "{} not found (CASIA-IrisV1 is not shipped with wfiris): comparing with the figures measured on it",
        data.display()
    );
    None
}

#[test]
fn synthetic_eyes_score_like_casia_iris_v1() {
    use wfiris_iris::evaluate::{enroll_all, evaluate};
    // 60 synthetic eyes (30 people) × 7 images, as `wfiris synth --identities 30` writes them.
    let pipeline = Pipeline::new(IrisConfig::default()).unwrap();
    let syn = wfiris_experiment::eyes::evaluate_synthetic(
        &pipeline,
        &wfiris_synth::SceneConfig::default(),
        30,
        7,
    )
    .unwrap();
    let (genuine, d_prime) = match casia_dir() {
        Some(dir) => {
            let files = wfiris_iris::evaluate::list_dataset(&dir).unwrap();
            let r = evaluate(&pipeline, &enroll_all(&pipeline, &files, &|| {})).unwrap();
            (r.genuine_mean, r.d_prime)
        }
        None => (CASIA_GENUINE_MEAN, CASIA_D_PRIME),
    };
    println!(
        "synthetic: genuine {:.3} ± {:.3}, impostor {:.3} ± {:.3}, d′ {:.2}, EER {:.2} %, FTE {}; CASIA genuine {genuine:.3}, d′ {d_prime:.2}",
        syn.genuine_mean, syn.genuine_std, syn.impostor_mean, syn.impostor_std, syn.d_prime, 100.0 * syn.eer,
        syn.failed_to_enroll
    );
    // The bounds: genuine mean within ±0.08, d′ within ±1.0.
    assert!(
        (syn.genuine_mean - genuine).abs() <= 0.08,
        "genuine {} against {genuine}",
        syn.genuine_mean
    );
    assert!(
        (syn.d_prime - d_prime).abs() <= 1.0,
        "d′ {} against {d_prime}",
        syn.d_prime
    );
    // Easy eyes would not fail: the synthetic genuine scores spread as real ones do, and some images are hard.
    assert!(syn.genuine_std > 0.10, "genuine spread {}", syn.genuine_std);
    assert!(
        syn.failed_to_enroll <= 4,
        "{} of 420 failed to enrol",
        syn.failed_to_enroll
    );
}

#[test]
fn synthetic_iris_texture_has_casia_iris_v1s_spectrum() {
    use wfiris_experiment::texture::{image_scenes, measure_texture_spectrum, synthetic_scenes};
    let syn = measure_texture_spectrum(synthetic_scenes(2005, 1..=20)).unwrap();
    let casia = match casia_dir() {
        Some(dir) => {
            let paths: Vec<_> = (1..=20)
                .map(|k| dir.join(format!("{k:03}/{k:03}_1_1.jpg")))
                .collect();
            measure_texture_spectrum(image_scenes(&paths, 11.0).unwrap())
                .unwrap()
                .fit
                .exponent
        }
        None => CASIA_TEXTURE_EXPONENT,
    };
    println!(
        "texture spectrum exponent: synthetic {:?}, CASIA {casia}",
        syn.fit
    );
    assert_eq!(syn.eyes, 20);
    assert!(
        (syn.fit.exponent - casia).abs() <= 0.3,
        "synthetic p {} against {casia}",
        syn.fit.exponent
    );
}
