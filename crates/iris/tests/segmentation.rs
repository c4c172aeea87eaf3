//! Segmentation against the synthetic eyes' ground truth: pupil and limbus centre and radius within 2 px in at least
//! 95 % of images (issue 3), and matching that tells eyes apart.

use wfiris_iris::{segment, Circle, IrisConfig, Pipeline, SegmentConfig};
use wfiris_synth::{render, EyeIdentity, SceneConfig, Side};

fn within(found: Circle, truth: Circle, tol: f32) -> bool {
    let centre = ((found.x - truth.x).powi(2) + (found.y - truth.y).powi(2)).sqrt();
    centre <= tol && (found.r - truth.r).abs() <= tol
}

#[test]
fn circles_within_2_px_in_95_percent_of_images() {
    let scene = SceneConfig::default();
    let cfg = SegmentConfig::default();
    let (mut ok, mut total, mut worst) = (0, 0, Vec::new());
    for person in 1..=30 {
        for side in [Side::Left, Side::Right] {
            let eye = EyeIdentity::new(scene.seed, person, side);
            for k in 1..=2 {
                let (img, truth) = render(&eye, k, &scene);
                total += 1;
                match segment(&img, &cfg) {
                    Ok(seg)
                        if within(seg.pupil, truth.pupil, 2.0)
                            && within(seg.limbus, truth.limbus, 2.0) =>
                    {
                        ok += 1
                    }
                    Ok(seg) => worst.push(format!(
                        "{person}{side:?}{k}: {:?} vs {:?}; {:?} vs {:?}",
                        seg.pupil, truth.pupil, seg.limbus, truth.limbus
                    )),
                    Err(e) => worst.push(format!("{person}{side:?}{k}: {e}")),
                }
            }
        }
    }
    let rate = ok as f64 / total as f64;
    println!("{ok}/{total} within 2 px");
    assert!(
        rate >= 0.95,
        "{ok}/{total} within 2 px; misses:\n{}",
        worst.join("\n")
    );
}

#[test]
fn same_eye_matches_and_other_eyes_do_not() {
    let scene = SceneConfig::default();
    let pipeline = Pipeline::new(IrisConfig::default()).unwrap();
    let code = |person, side, k| {
        let (img, _) = render(&EyeIdentity::new(scene.seed, person, side), k, &scene);
        pipeline.encode(&img).unwrap().code
    };
    let cfg = &pipeline.config().matching;
    let a1 = code(4, Side::Left, 1);
    let a2 = code(4, Side::Left, 2);
    let right = code(4, Side::Right, 1);
    let other = code(5, Side::Left, 1);
    let genuine = wfiris_iris::compare(&a2, &a1, cfg).unwrap();
    assert!(genuine.accepted(cfg), "{genuine:?}");
    for impostor in [&right, &other] {
        let s = wfiris_iris::compare(impostor, &a1, cfg).unwrap();
        assert!(!s.accepted(cfg), "{s:?}");
    }
}
