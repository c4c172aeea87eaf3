//! Whole frames blurred over the field (`capture::FieldBlur`): against the axis' blur and cos⁴ for a lens with no
//! field model, and against the lens's own off-axis PSF for one with a thin lens's field aberrations.

use wfiris_capture::{blur, capture_engine, Detector, FieldBlur, Scene};
use wfiris_image::GreyImage;
use wfiris_optics::spec::{CameraSpec, FieldModel, FieldSpec};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

/// The CLI's allocator, as `wfiris` runs (crates/cli/src/main.rs): the system's gives each frame-sized buffer back
/// to the kernel and faults it in again.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A whole-frame scene for `camera` at `d`: mid-grey, `points` bright single pixels at the given sensor pixels,
/// sampled at 1.25 × the sensor's sampling, a pixel's margin round the sensor.
fn frame_scene(camera: &Camera, d: f64, points: &[(usize, usize)]) -> Scene {
    let m = camera.magnification(d).unwrap();
    let s = camera.sensor();
    let pitch_mm = s.pitch_um * 1e-3;
    let px_per_mm = 1.25 * m / pitch_mm;
    let size = |px: u32| ((px as f64 + 1.0) * pitch_mm / m * px_per_mm).ceil() as usize;
    let (w, h) = (size(s.width_px), size(s.height_px));
    let mut data = vec![0.2f32; w * h];
    for &(x, y) in points {
        // Sensor pixel (x, y) centre → scene px (1.25 scene px per sensor px).
        let (sx, sy) = (
            ((x as f64 + 0.5) * 1.25) as usize,
            ((y as f64 + 0.5) * 1.25) as usize,
        );
        data[sy * w + sx] = 1.0;
    }
    Scene {
        image: GreyImage::new(w, h, data).unwrap(),
        mm_per_px: 1.0 / px_per_mm,
        corneal_apex_px: None,
    }
}

#[test]
fn without_a_field_model_the_frame_is_the_axis_blur_times_cos4() {
    let camera = Camera::preset("traditional").unwrap();
    let detector = Detector::default();
    let engine = capture_engine(&camera, &detector).unwrap();
    let d = 21.5 * MM_PER_IN;
    let field = FieldBlur::plan(&camera, &engine, d, &detector).unwrap();
    assert_eq!(field.grid(), (1, 1));
    assert_eq!(field.interpolation_error(), 0.0);
    let scene = frame_scene(&camera, d, &[]);
    let axis = blur(
        &camera,
        &engine.psf(&camera.pupil_phase(d).unwrap()),
        &scene,
        d,
        &detector,
    )
    .unwrap();
    let out = field.blur(&camera, &scene, &detector).unwrap();
    assert_eq!((out.width(), out.height()), (1024, 768));
    // cos⁴ of the chief ray's angle behind the lens, tan θ = r / v (v the sensor's distance), by hand: the corner's
    // r = ½·√(1024² + 768²)·4.65 µm = 2.976 mm, v = 55.04 mm: cos⁴ = 1 / (1 + 0.05407²)² = 0.99418.
    let v_mm = camera.magnification(d).unwrap() * d;
    let cos4 = |x: usize, y: usize| {
        let r = (x as f64 + 0.5 - 512.0).hypot(y as f64 + 0.5 - 384.0) * 4.65e-3;
        1.0 / (1.0 + (r / v_mm).powi(2)).powi(2)
    };
    assert!((cos4(0, 0) - 0.99418).abs() < 2e-4, "{}", cos4(0, 0));
    for (x, y) in [(512, 384), (0, 0), (1023, 767), (1023, 384), (200, 600)] {
        let ratio = out.data()[y * 1024 + x] as f64 / axis.data()[y * 1024 + x] as f64;
        assert!(
            (ratio - cos4(x, y)).abs() < 2e-4,
            "({x}, {y}): {ratio} against {}",
            cos4(x, y)
        );
    }
    // A scene that does not cover the sensor is refused.
    let small = Scene {
        image: GreyImage::filled(100, 100, 0.5),
        ..scene
    };
    assert!(field
        .blur(&camera, &small, &detector)
        .unwrap_err()
        .to_string()
        .contains("whole frame"));
}

/// The spot of one bright pixel (`img` less the same frame without it, `background`): its centroid and RMS widths
/// along x and y, sensor px, over a 25-px box.
fn spot(img: &GreyImage, at: (usize, usize), background: &GreyImage) -> ((f64, f64), (f64, f64)) {
    let (mut sum, mut sx, mut sy) = (0.0, 0.0, 0.0);
    let mut pts = Vec::new();
    for y in at.1.saturating_sub(12)..(at.1 + 13).min(img.height()) {
        for x in at.0.saturating_sub(12)..(at.0 + 13).min(img.width()) {
            let p = y * img.width() + x;
            let v = (img.data()[p] - background.data()[p]) as f64;
            sum += v;
            sx += v * x as f64;
            sy += v * y as f64;
            pts.push((x as f64, y as f64, v));
        }
    }
    let (cx, cy) = (sx / sum, sy / sum);
    let var = |f: &dyn Fn(&(f64, f64, f64)) -> f64| {
        (pts.iter().map(|p| p.2 * f(p).powi(2)).sum::<f64>() / sum).sqrt()
    };
    ((cx, cy), (var(&|p| p.0 - cx), var(&|p| p.1 - cy)))
}

#[test]
fn a_thin_lens_blurs_the_corner_as_its_own_off_axis_psf_does() {
    // The paper's 50 mm F/3.5 as one thin lens, its stop at the lens: at the 1/3-in sensor's corner the
    // astigmatism and field curvature are ≈ 2 waves (docs/volume.md), so a point there spreads far more than on
    // the axis. The frame's spot at a node must be the PSF the lens has there (`Camera::psf_at`), integrated over
    // the pixels — measured here by its RMS widths — and the grid must follow the change.
    let mut spec = CameraSpec::traditional();
    spec.lens.field = Some(FieldSpec {
        model: FieldModel::ThinLens,
        ..FieldSpec::thin_lens()
    });
    let camera = Camera::from_spec(&spec).unwrap();
    let detector = Detector::default();
    let engine = capture_engine(&camera, &detector).unwrap();
    let d = 21.5 * MM_PER_IN;
    // At most 5 × 5 nodes, to keep the test short (`wfiris volume` plans up to 9 × 9).
    let field = FieldBlur::plan_with_nodes(&camera, &engine, d, &detector, 5).unwrap();
    assert!(
        field.grid().0 > 1 && field.grid().1 > 1,
        "{:?}",
        field.grid()
    );
    // Two spots: the centre and, 20 px in from the corner, near the corner node.
    let (centre, corner) = ((512, 384), (20, 20));
    let out = field
        .blur(
            &camera,
            &frame_scene(&camera, d, &[centre, corner]),
            &detector,
        )
        .unwrap();
    let bg = field
        .blur(&camera, &frame_scene(&camera, d, &[]), &detector)
        .unwrap();
    let (_, w_centre) = spot(&out, centre, &bg);
    let (_, w_corner) = spot(&out, corner, &bg);
    // The same widths from the lens's PSFs directly, each blurred by a pixel (σ² + 1/12 px², the pixel's box).
    let m = camera.magnification(d).unwrap();
    let width_px = |field_mm: (f64, f64)| {
        let psf = camera.psf_at(d, field_mm).unwrap();
        let n = psf.size();
        let c = (n / 2) as f64;
        let px = psf.dx_um() / 4.65;
        // Within the box the frame's spot is measured in (an Airy pattern's second moment has no limit).
        let in_box = |x: f64, y: f64| x.abs() * px <= 12.5 && y.abs() * px <= 12.5;
        let (mut sum, mut mx, mut my) = (0.0, 0.0, 0.0);
        for (i, &v) in psf.data().iter().enumerate() {
            let (x, y) = ((i % n) as f64 - c, (i / n) as f64 - c);
            if !in_box(x, y) {
                continue;
            }
            sum += v as f64;
            mx += v as f64 * x;
            my += v as f64 * y;
        }
        let (mx, my) = (mx / sum, my / sum);
        let (mut vx, mut vy) = (0.0, 0.0);
        for (i, &v) in psf.data().iter().enumerate() {
            let (x, y) = ((i % n) as f64 - c, (i / n) as f64 - c);
            if !in_box(x, y) {
                continue;
            }
            vx += v as f64 * (x - mx).powi(2);
            vy += v as f64 * (y - my).powi(2);
        }
        (
            (vx / sum * px * px + 1.0 / 12.0).sqrt(),
            (vy / sum * px * px + 1.0 / 12.0).sqrt(),
        )
    };
    let to_field = |(x, y): (usize, usize)| {
        (
            (x as f64 + 0.5 - 512.0) * 4.65e-3 / m,
            (y as f64 + 0.5 - 384.0) * 4.65e-3 / m,
        )
    };
    let (want_centre, want_corner) = (width_px(to_field(centre)), width_px(to_field(corner)));
    println!(
        "patch grid {:?}, interpolation error {:.3}; spot RMS widths, px: centre {w_centre:.2?} (the PSF's: \
         {want_centre:.2?}), corner {w_corner:.2?} (the PSF's: {want_corner:.2?})",
        field.grid(),
        field.interpolation_error()
    );
    // The corner's spot is several times the centre's, as the lens's PSFs say.
    assert!(
        w_corner.0 > 2.0 * w_centre.0 && w_corner.1 > 2.0 * w_centre.1,
        "{w_corner:?} vs {w_centre:?}"
    );
    for (got, want, what) in [
        (w_centre, want_centre, "centre"),
        (w_corner, want_corner, "corner"),
    ] {
        for (g, w) in [(got.0, want.0), (got.1, want.1)] {
            // The 25-px box and the 99 % kernel crop cut the wings: within 15 %.
            assert!(
                (g / w - 1.0).abs() < 0.15,
                "{what}: {got:?} against {want:?}"
            );
        }
    }
}
