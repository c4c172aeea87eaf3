//! Eyes found in whole camera frames (issue 15, item 5): a periocular scene at a grid of head positions, imaged
//! through `traditional` on the paper's 1/3-in sensor and on the 2/3-in one, then searched by `locate_eyes`. The
//! criterion is the issue's: every eye whose whole iris lies inside the frame is found at ≥ 98 % of positions, with
//! its limbus where the scene put it; a frame with no eye (the face turned away: skin, brows and nostrils only, or a
//! blank wall) gives no eye.

use rayon::prelude::*;

/// The CLI's allocator, as `wfiris volume` runs (crates/cli/src/main.rs): the system's gives each frame-sized buffer
/// back to the kernel and faults it in again.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;
use wfiris_capture::{blur, capture_engine, Detector, Exposure, Scene};
use wfiris_image::{Circle, GreyImage};
use wfiris_iris::locate::{locate_eyes, LocateConfig};
use wfiris_optics::{units::MM_PER_IN, Camera};
use wfiris_synth::periocular::{render_face, Face, FaceFrame, HeadPose};
use wfiris_synth::SceneConfig;

/// The scene's sampling at the eye, px/mm: finer than either sensor's at 18–28 in (≤ 22 px/mm at 21.5 in).
const SCENE_PX_PER_MM: f64 = 26.0;

struct Shot {
    frame: GreyImage,
    /// Each eye's limbus in the frame's px, and whether the whole iris is inside the frame.
    eyes: Vec<(Circle, bool)>,
}

fn camera_on(optics: &str, sensor: &str) -> Camera {
    Camera::preset(optics)
        .unwrap()
        .on_sensor_preset(sensor)
        .unwrap()
}

/// The human irises' limbus radii in a frame of `camera` at `distance_mm`, px, with a 10 % margin for the blur.
fn iris_radius_px(camera: &Camera, distance_mm: f64) -> (f32, f32) {
    let m = camera.magnification(distance_mm).unwrap();
    let px = |d_mm: f64| (0.5 * d_mm * m / (camera.sensor().pitch_um * 1e-3)) as f32;
    (0.9 * px(10.6), 1.1 * px(12.8))
}

/// One frame of `face` at `pose` through `camera` at `distance_mm` (`face` None: the scene with the eyes left out).
fn shoot(
    camera: &Camera,
    distance_mm: f64,
    face: &Face,
    pose: &HeadPose,
    no_eyes: bool,
    seed: u64,
) -> Shot {
    let detector = Detector::default().for_camera(camera);
    let m = camera.magnification(distance_mm).unwrap();
    let sensor = camera.sensor();
    let pitch_mm = sensor.pitch_um * 1e-3;
    // The scene covers the sensor's field and a little more.
    let scene_px = |sensor_px: u32| {
        ((sensor_px as f64 + 1.0) * pitch_mm / m * SCENE_PX_PER_MM).ceil() as usize
    };
    let spec = FaceFrame {
        width: scene_px(sensor.width_px),
        height: scene_px(sensor.height_px),
        px_per_mm: SCENE_PX_PER_MM,
    };
    let scene_cfg = SceneConfig {
        seed,
        // The corneal reflections as the clipped spots an 8-bit camera records (a Scene holds one reflection at its
        // true radiance; a face has two).
        specular_spot: true,
        ..SceneConfig::default()
    };
    let (image, truth) = if no_eyes {
        // The same face with its eyes shut behind skin: brows, nostrils and lids' shading stay.
        let (img, t) = render_face(face, 1, pose, &spec, &scene_cfg);
        let mut data = img.data().to_vec();
        for eye in &t.eyes {
            let l = eye.truth.limbus;
            let reach = 2.0 * l.r;
            for (i, v) in data.iter_mut().enumerate() {
                let (x, y) = ((i % spec.width) as f32, (i / spec.width) as f32);
                let d = (x - l.x).hypot(y - l.y);
                if d < reach {
                    *v = 0.66 + 0.02 * (d / reach);
                }
            }
        }
        (GreyImage::new(spec.width, spec.height, data).unwrap(), t)
    } else {
        render_face(face, 1, pose, &spec, &scene_cfg)
    };
    let scene = Scene {
        image,
        mm_per_px: 1.0 / SCENE_PX_PER_MM,
        corneal_apex_px: None,
    };
    let engine = capture_engine(camera, &detector).unwrap();
    let psf = engine.psf(&camera.pupil_phase(distance_mm).unwrap());
    let clean = blur(camera, &psf, &scene, distance_mm, &detector).unwrap();
    let frame = detector.expose(&clean, &Exposure::of(camera, distance_mm), seed);
    // Scene px → sensor px (the capture's sub-pixel grid: sensor px centre x + 0.5 sits at scene px (x + 0.5)·p/r − 0.5).
    let ratio = (m / SCENE_PX_PER_MM) / pitch_mm;
    let to_frame = |v: f32| ((v as f64 + 0.5) * ratio - 0.5) as f32;
    let eyes = truth
        .eyes
        .iter()
        .map(|e| {
            let l = e.truth.limbus;
            let c = Circle {
                x: to_frame(l.x),
                y: to_frame(l.y),
                r: (l.r as f64 * ratio) as f32,
            };
            let inside = c.x - c.r >= 0.0
                && c.y - c.r >= 0.0
                && c.x + c.r <= (frame.width() - 1) as f32
                && c.y + c.r <= (frame.height() - 1) as f32;
            (c, inside)
        })
        .collect();
    Shot { frame, eyes }
}

/// Over a grid of positions of the right eye (`one_eye`) or of the point between the eyes, mm from the axis: (eyes
/// inside the frame, of them found within 3 px and 5 %, eyes reported that are no eye in the scene).
fn sweep(
    optics: &str,
    sensor: &str,
    distance_in: f64,
    xs_mm: &[f64],
    ys_mm: &[f64],
    one_eye: bool,
) -> (usize, usize, usize) {
    let camera = camera_on(optics, sensor);
    let d = distance_in * MM_PER_IN;
    let cfg = {
        let (lo, hi) = iris_radius_px(&camera, d);
        LocateConfig::for_iris_radius_px(lo, hi)
    };
    let poses: Vec<(usize, Face, HeadPose)> = ys_mm
        .iter()
        .flat_map(|&y| xs_mm.iter().map(move |&x| (x, y)))
        .enumerate()
        .map(|(i, (x_mm, y_mm))| {
            let face = Face::new(2005, 1 + i as u32 % 7);
            let roll_deg = [-8.0f64, 0.0, 8.0][i % 3];
            // The right eye sits at the pose turned by the roll, half the IPD to the left.
            let half = if one_eye { 0.5 * face.ipd_mm } else { 0.0 };
            let (c, s) = (roll_deg.to_radians().cos(), roll_deg.to_radians().sin());
            let pose = HeadPose {
                x_mm: x_mm + half * c,
                y_mm: y_mm + half * s,
                roll_deg,
                ..HeadPose::default()
            };
            (i, face, pose)
        })
        .collect();
    let results: Vec<(usize, usize, usize)> = poses
        .par_iter()
        .map(|(i, face, pose)| {
            let shot = shoot(&camera, d, face, pose, false, 100 + *i as u64);
            let found = locate_eyes(&shot.frame, &cfg).unwrap();
            let inside: Vec<Circle> = shot.eyes.iter().filter(|e| e.1).map(|e| e.0).collect();
            let hit = |t: &Circle| {
                found.iter().any(|f| {
                    (f.limbus.x - t.x).hypot(f.limbus.y - t.y) < 3.0 && (f.limbus.r / t.r - 1.0).abs() < 0.05
                })
            };
            let hits = inside.iter().filter(|t| hit(t)).count();
            // A found eye that is no eye of the scene (partly outside ones count as eyes).
            let wrong = found
                .iter()
                .filter(|f| {
                    !shot
                        .eyes
                        .iter()
                        .any(|(t, _)| (f.limbus.x - t.x).hypot(f.limbus.y - t.y) < 0.5 * t.r)
                })
                .count();
            if hits < inside.len() || wrong > 0 {
                eprintln!(
                    "{optics} on {sensor} at {distance_in} in, pose {pose:?}: {hits} of {} found, {wrong} wrong; \
                     found {:?}, truth {:?}",
                    inside.len(),
                    found.iter().map(|f| f.limbus).collect::<Vec<_>>(),
                    shot.eyes
                );
            }
            (inside.len(), hits, wrong)
        })
        .collect();
    results
        .iter()
        .fold((0, 0, 0), |a, r| (a.0 + r.0, a.1 + r.1, a.2 + r.2))
}

#[test]
fn eyes_are_found_wherever_the_whole_iris_is_in_the_frame() {
    // The 1/3-in sensor at focus holds one eye (its field is 47 × 35 mm, the IPD 63 mm): the right eye over the
    // field and past its edges, heads rolled −8°, 0 or 8°; the 2/3-in sensor (89 × 67 mm) holds both eyes.
    let xs: Vec<f64> = (-4..=4).map(|i| 5.0 * i as f64).collect();
    let ys = [-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0];
    let mut report = Vec::new();
    let mut total = (0, 0, 0);
    for (sensor, xs, ys, one_eye) in [
        ("icx204", xs.as_slice(), &ys[..], true),
        (
            "icx285",
            &[-12.0, 0.0, 12.0][..],
            &[-12.0, 0.0, 12.0][..],
            false,
        ),
    ] {
        let (inside, hits, wrong) = sweep("traditional", sensor, 21.5, xs, ys, one_eye);
        report.push(format!(
            "{sensor} at 21.5 in: {hits} of {inside} eyes found, {wrong} wrong"
        ));
        total = (total.0 + inside, total.1 + hits, total.2 + wrong);
    }
    eprintln!("{}", report.join("; "));
    assert!(
        total.0 >= 40,
        "too few eyes inside the frames to judge: {report:?}"
    );
    assert!(
        total.1 as f64 >= 0.98 * total.0 as f64,
        "eyes found at fewer than 98 % of positions: {report:?}"
    );
    assert_eq!(total.2, 0, "eyes reported where there is none: {report:?}");
}

#[test]
fn a_frame_without_an_eye_has_no_eye() {
    let camera = camera_on("traditional", "icx204");
    let d = 21.5 * MM_PER_IN;
    let (lo, hi) = iris_radius_px(&camera, d);
    let cfg = LocateConfig::for_iris_radius_px(lo, hi);
    // The face's brow and nostrils at the frame's centre, its eyes covered with skin.
    for (i, pose) in [
        HeadPose {
            x_mm: 0.0,
            y_mm: 17.0,
            roll_deg: 0.0,
            ..HeadPose::default()
        },
        HeadPose {
            x_mm: 30.0,
            y_mm: 0.0,
            roll_deg: 0.0,
            ..HeadPose::default()
        },
        HeadPose {
            x_mm: 0.0,
            y_mm: -40.0,
            roll_deg: 5.0,
            ..HeadPose::default()
        },
    ]
    .iter()
    .enumerate()
    {
        let shot = shoot(&camera, d, &Face::new(2005, 3), pose, true, 7 + i as u64);
        let found = locate_eyes(&shot.frame, &cfg).unwrap();
        assert!(
            found.is_empty(),
            "pose {pose:?}: {:?}",
            found.iter().map(|f| f.limbus).collect::<Vec<_>>()
        );
    }
    // A blank wall, and a frame of sensor noise alone.
    let wall = Detector::default().for_camera(&camera).expose(
        &GreyImage::filled(1024, 768, 0.5),
        &Exposure::of(&camera, d),
        3,
    );
    assert!(locate_eyes(&wall, &cfg).unwrap().is_empty());
    let dark = Detector::default().for_camera(&camera).expose(
        &GreyImage::filled(1024, 768, 0.0),
        &Exposure::of(&camera, d),
        4,
    );
    assert!(locate_eyes(&dark, &cfg).unwrap().is_empty());
}

#[test]
fn the_distance_read_off_a_whole_frame_is_the_iris_diameters() {
    // bank3's estimate on a face frame (decode::LocatedIris): the strongest eye's limbus diameter, inverted for an
    // assumed 11.71 mm. For an eye whose iris is D mm the estimate is d · 11.71 / D (the magnification scales both),
    // so the error it makes is the eye's, not the search's.
    use wfiris_decode::{DistanceEstimator, LocatedIris};
    let camera = camera_on("traditional", "icx204");
    let face = Face::new(2005, 4);
    for distance_in in [21.5, 22.5] {
        let d = distance_in * MM_PER_IN;
        // The search of a device working over 18–28 in, not of this frame's distance.
        let cfg = LocateConfig::for_iris_radius_px(
            iris_radius_px(&camera, 28.0 * MM_PER_IN).0,
            iris_radius_px(&camera, 18.0 * MM_PER_IN).1,
        );
        let pose = HeadPose {
            x_mm: 0.5 * face.ipd_mm,
            ..HeadPose::default()
        };
        let shot = shoot(&camera, d, &face, &pose, false, 11);
        let estimate = LocatedIris::new(&camera, cfg.clone(), 11.71)
            .estimate_mm(&shot.frame)
            .expect("an eye in the frame");
        // The eye's true iris diameter, from the limbus the scene drew (frame px → mm at the eye).
        let (limbus, inside) = shot.eyes[0];
        assert!(inside);
        let m = camera.magnification(d).unwrap();
        let true_d_mm = 2.0 * limbus.r as f64 * camera.sensor().pitch_um * 1e-3 / m;
        let expected = d * 11.71 / true_d_mm;
        assert!(
            (estimate / expected - 1.0).abs() < 0.03,
            "{distance_in} in: estimated {:.1} in, expected {:.1} in (iris {true_d_mm:.2} mm)",
            estimate / MM_PER_IN,
            expected / MM_PER_IN
        );
        // A frame with no eye tells no distance.
        let wall = Detector::default().for_camera(&camera).expose(
            &GreyImage::filled(1024, 768, 0.5),
            &Exposure::of(&camera, d),
            5,
        );
        assert!(LocatedIris::new(&camera, cfg, 11.71)
            .estimate_mm(&wall)
            .is_none());
    }
}
