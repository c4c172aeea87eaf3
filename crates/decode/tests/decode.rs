//! Decoding against independent facts: the filter brings a Wavefront Coded capture closer to the sharp image than
//! no filter does, and the distance estimated from the iris diameter is within 0.25 in over 18–28 in.

use wfiris_capture::{blur, capture_engine, Detector, Scene};
use wfiris_decode::{
    decoded_otf_x, design, design_at, distance_from_iris_mm, DecodingFilter, FilterBank,
    FilterDesign, BANK3_RANGES_IN,
};
use wfiris_iris::{segment, GreyImage, SegmentConfig};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{Camera, Psf};
use wfiris_synth::{render, EyeIdentity, SceneConfig, Side};

fn scene() -> (Scene, f64) {
    let cfg = SceneConfig {
        width: 700,
        height: 620,
        px_per_mm: 40.0,
        ..SceneConfig::default()
    };
    let (img, truth) = render(&EyeIdentity::new(cfg.seed, 2, Side::Left), 1, &cfg);
    (
        Scene {
            image: img,
            mm_per_px: 1.0 / cfg.px_per_mm,
            corneal_apex_px: None,
        },
        truth.iris_diameter_mm,
    )
}

fn rms_central(a: &GreyImage, b: &GreyImage, margin: usize) -> f64 {
    let (w, h) = (a.width().min(b.width()), a.height().min(b.height()));
    let (mut s, mut n) = (0.0, 0usize);
    for y in margin..h - margin {
        for x in margin..w - margin {
            s += ((a.at(x, y) - b.at(x, y)) as f64).powi(2);
            n += 1;
        }
    }
    (s / n as f64).sqrt()
}

/// The scene sampled by the sensor without blur, and a noisy capture of it through `psf` (noise seed `seed`).
fn sharp_and_raw(
    camera: &Camera,
    engine: &wfiris_optics::PsfEngine,
    psf: &Psf,
    scene: &Scene,
    d: f64,
    det: &Detector,
    seed: u64,
) -> (GreyImage, GreyImage) {
    let delta = Psf::from_samples(1, engine.dx_um(), vec![1.0]).unwrap();
    let sharp = blur(camera, &delta, scene, d, det).unwrap();
    let raw = det.expose(
        &blur(camera, psf, scene, d, det).unwrap(),
        &wfiris_capture::Exposure::of(camera, d),
        seed,
    );
    (sharp, raw)
}

#[test]
fn decoding_brings_a_wavefront_coded_capture_closer_to_the_sharp_image() {
    let camera = Camera::preset("wfc-cubic").unwrap();
    let det = Detector::default();
    let engine = capture_engine(&camera, &det).unwrap();
    let (scene, _) = scene();
    let cfg = FilterDesign::default();
    for d_in in [19.0, 24.0, 27.0] {
        let d = d_in * MM_PER_IN;
        let psf = engine.psf(&camera.pupil_phase(d).unwrap());
        let (sharp, raw) = sharp_and_raw(&camera, &engine, &psf, &scene, d, &det, 3);
        let range: Vec<f64> = (0..=20)
            .map(|i| (18.0 + 0.5 * i as f64) * MM_PER_IN)
            .collect();
        let single = design(&camera, &engine, &range, &det, &cfg).unwrap();
        let oracle = design(&camera, &engine, &[d], &det, &cfg).unwrap();
        let margin = cfg.kernel_px / 2;
        let (e_raw, e_single, e_oracle) = (
            rms_central(&raw, &sharp, margin),
            rms_central(&single.apply(&raw), &sharp, margin),
            rms_central(&oracle.apply(&raw), &sharp, margin),
        );
        println!("{d_in} in: rms none {e_raw:.4}, single {e_single:.4}, oracle {e_oracle:.4}");
        assert!(
            e_single < 0.8 * e_raw,
            "{d_in} in: single {e_single} vs none {e_raw}"
        );
        assert!(
            e_oracle < 0.8 * e_raw,
            "{d_in} in: oracle {e_oracle} vs none {e_raw}"
        );
    }
}

#[test]
fn distance_from_the_iris_diameter_is_within_a_quarter_inch() {
    let camera = Camera::preset("wfc-cubic").unwrap();
    let det = Detector::default();
    let engine = capture_engine(&camera, &det).unwrap();
    let (scene, iris_mm) = scene();
    let range: Vec<f64> = (0..=20)
        .map(|i| (18.0 + 0.5 * i as f64) * MM_PER_IN)
        .collect();
    let single = design(&camera, &engine, &range, &det, &FilterDesign::default()).unwrap();
    for d_in in [18.0, 20.0, 22.0, 24.0, 26.0, 28.0] {
        let d = d_in * MM_PER_IN;
        let psf = engine.psf(&camera.pupil_phase(d).unwrap());
        let raw = det.expose(
            &blur(&camera, &psf, &scene, d, &det).unwrap(),
            &wfiris_capture::Exposure::of(&camera, d),
            5,
        );
        let seg = segment(&single.apply(&raw), &SegmentConfig::default()).unwrap();
        let est = distance_from_iris_mm(&camera, 2.0 * seg.limbus.r as f64, iris_mm) / MM_PER_IN;
        println!("{d_in} in → {est:.2} in");
        assert!(
            (est - d_in).abs() <= 0.25,
            "{d_in} in estimated as {est:.2} in"
        );
    }
}

#[test]
fn a_kernel_response_is_its_fourier_series() {
    // Rows [¼, ½, ¼] (any number of identical rows, scaled to unit sum): H(f) = ½ + ½·cos 2πf, real.
    let rows = 3;
    let mut kernel = vec![0.0f32; 9];
    for y in 0..rows {
        kernel[y * 3..y * 3 + 3].copy_from_slice(&[0.25 / 3.0, 0.5 / 3.0, 0.25 / 3.0]);
    }
    let f = DecodingFilter {
        size: 3,
        kernel,
        distances_mm: vec![],
    };
    for (h, nu) in f
        .response_x(&[0.0, 0.1, 0.25, 0.5])
        .iter()
        .zip([0.0, 0.1, 0.25, 0.5])
    {
        let want = 0.5 + 0.5 * (std::f64::consts::TAU * nu).cos();
        assert!((h.re - want).abs() < 1e-6 && h.im.abs() < 1e-6, "{nu}: {h}");
    }
}

#[test]
fn decoding_restores_the_cubic_cameras_mid_frequency_modulation() {
    let camera = Camera::preset("wfc-cubic").unwrap();
    let det = Detector::default();
    let engine = capture_engine(&camera, &det).unwrap();
    let d = camera.focus_distance_mm();
    let cfg = FilterDesign::default();
    let filter = design(&camera, &engine, &[d], &det, &cfg).unwrap();
    let psf = engine.psf(&camera.pupil_phase(d).unwrap());
    let freqs = [0.0, 5.0, 10.0, 20.0, 30.0, 40.0, 60.0];
    let before = decoded_otf_x(&camera, &psf, None, &freqs);
    let after = decoded_otf_x(&camera, &psf, Some(&filter), &freqs);
    assert!((after[0].norm() - 1.0).abs() < 1e-3, "unit DC gain");
    // The MMSE filter's own promise, from the optics alone: the decoded system's response |H|²S / (|H|²S + N)
    // (H the optics × pixel, S the texture spectrum, N the noise at this light), scaled to unit DC gain as the
    // kernel is. A kernel cut too short to hold the filter (the 127-px kernel at this camera's focus) misses it.
    let pitch_mm = camera.sensor().pitch_um * 1e-3;
    let noise = cfg
        .noise_sigma(&det, &wfiris_capture::Exposure::of(&camera, d))
        .powi(2);
    let response = |h: f64, f: f64| {
        let s = cfg.texture_power((f * pitch_mm).powi(2));
        h * h * s / (h * h * s + noise)
    };
    for i in 1..freqs.len() {
        let ideal = response(before[i].norm(), freqs[i]) / response(1.0, 0.0);
        assert!(
            (after[i].norm() - ideal).abs() < 0.02 + 0.05 * ideal,
            "{} lp/mm: decoded {:.4}, the MMSE response {ideal:.4}",
            freqs[i],
            after[i].norm()
        );
        // Up to 20 lp/mm the texture stands well above the noise: decoding at least doubles the modulation.
        if freqs[i] <= 20.0 {
            assert!(
                after[i].norm() > 2.0 * before[i].norm(),
                "{} lp/mm",
                freqs[i]
            );
        }
        // Before decoding: optics × pixel, as the optics model gives them.
        let optics = psf.mtf_x(&[freqs[i]])[0] * camera.pixel_mtf(freqs[i]);
        assert!((before[i].norm() - optics).abs() < 1e-9);
    }
}

#[test]
fn a_bank_over_a_wider_range_extends_its_outer_filters() {
    let camera = Camera::preset("wfc-cubic").unwrap();
    let det = Detector::default();
    let engine = capture_engine(&camera, &det).unwrap();
    let distances: Vec<f64> = [16.0, 18.0, 21.0, 25.0, 27.0, 32.0]
        .iter()
        .map(|d| d * MM_PER_IN)
        .collect();
    let bank = FilterBank::from_ranges(
        &camera,
        &engine,
        &distances,
        &BANK3_RANGES_IN,
        &det,
        &FilterDesign::default(),
    )
    .unwrap();
    let served = |i: usize| -> Vec<f64> {
        bank.filters[i]
            .distances_mm
            .iter()
            .map(|d| (d / MM_PER_IN * 10.0).round() / 10.0)
            .collect()
    };
    assert_eq!(served(0), vec![21.0]);
    assert_eq!(served(1), vec![25.0]);
    assert_eq!(served(2), vec![16.0, 18.0, 27.0, 32.0]);
    assert_eq!(
        bank.select(32.0 * MM_PER_IN).distances_mm,
        bank.filters[2].distances_mm
    );
    assert_eq!(
        bank.select(22.0 * MM_PER_IN).distances_mm,
        bank.filters[0].distances_mm
    );
}

#[test]
fn a_frame_in_memory_decodes_as_its_file_does() {
    use wfiris_capture::Exposure;
    use wfiris_decode::{DecodeMode, FrameDecoder, FrameSettings};
    use wfiris_image::frame::encode_png16;
    let camera = Camera::preset("wfc-cubic").unwrap();
    let det = FrameSettings::detector_of(&camera, None, None).unwrap();
    let d = 21.5 * MM_PER_IN;
    let engine = capture_engine(&camera, &det).unwrap();
    let psf = engine.psf_checked(&camera.pupil_phase(d).unwrap()).unwrap();
    let (scene, _) = scene();
    let clean = blur(&camera, &psf, &scene, d, &det).unwrap();
    let frame = det.expose(&clean, &Exposure::of(&camera, d), 5);
    let settings = FrameSettings {
        mode: DecodeMode::Single,
        design_distances_mm: vec![d],
        known_distance_mm: None,
        assumed_iris_diameter_mm: 11.0,
        detector: det.clone(),
        filter: FilterDesign::default(),
    };
    let decoder = FrameDecoder::new(&camera, &settings, &SegmentConfig::default()).unwrap();
    let bytes = encode_png16(&frame, det.adc_bits, &Default::default()).unwrap();
    let from_file = decoder
        .decoder()
        .decode(decoder.read(&bytes).unwrap().image)
        .unwrap();
    let in_memory = decoder.decode_image(frame.clone()).unwrap();
    assert!(rms_central(&from_file.image, &in_memory.image, 0) < 1e-6);

    // The pedestal comes off: with black at 64 DN of 4095, a frame at 64 DN reads as black and white as white.
    let reader = wfiris_decode::FrameReader::new(&camera, 12, 64).unwrap();
    let black = 64.0 / 4095.0;
    let read = reader.read_image(GreyImage::filled(64, 48, black)).unwrap();
    assert!(read.data().iter().all(|&v| v.abs() < 1e-6));
    let read = reader.read_image(GreyImage::filled(64, 48, 1.0)).unwrap();
    assert!(read.data().iter().all(|&v| (v - 1.0).abs() < 1e-6));
    // A frame larger than the sensor is refused, in words.
    let s = camera.sensor();
    let big = GreyImage::filled(s.width_px as usize + 1, 8, black);
    let e = decoder.decode_image(big).unwrap_err().to_string();
    assert!(e.contains("larger than the"), "{e}");
    // An ADC that cannot make a frame is refused.
    assert!(FrameSettings::detector_of(&camera, Some(17), None).is_err());
}

/// A flat scene of `level`, 20 mm square, with the corneal apex at its centre or without it.
fn flat_eye(level: f32, apex: bool) -> Scene {
    let s = Scene {
        image: GreyImage::filled(400, 400, level),
        mm_per_px: 0.05,
        corneal_apex_px: None,
    };
    if apex {
        s.with_corneal_apex(199.5, 199.5)
    } else {
        s
    }
}

fn rms(a: &GreyImage, b: &GreyImage) -> f64 {
    rms_central(a, b, 0)
}

#[test]
fn the_corneal_reflection_is_fitted_and_taken_out_of_a_masked_cameras_frame() {
    use wfiris_capture::Exposure;
    use wfiris_decode::ReflectionModel;
    for name in ["wfc-cubic", "wfc-designed"] {
        let camera = Camera::preset(name).unwrap();
        let det = Detector::default().for_camera(&camera);
        let engine = capture_engine(&camera, &det).unwrap();
        // The bank's design distances, 18–28 in by 0.5 in.
        let design_mm: Vec<f64> = (0..21)
            .map(|i| (18.0 + 0.5 * i as f64) * MM_PER_IN)
            .collect();
        let model = ReflectionModel::new(&camera, &engine, &design_mm, det.subpixels).unwrap();
        for d_in in [18.0, 21.5, 26.0] {
            let d = d_in * MM_PER_IN;
            let psf = engine.psf_checked(&camera.pupil_phase(d).unwrap()).unwrap();
            let light = Exposure::of(&camera, d);
            // The same noise with and without the reflection (drawn by the capture, not by the model).
            let frame = |apex| {
                det.expose(
                    &blur(&camera, &psf, &flat_eye(0.2, apex), d, &det).unwrap(),
                    &light,
                    9,
                )
            };
            let (with, without) = (frame(true), frame(false));
            let clipped = with.data().iter().filter(|&&v| v >= 0.9995).count();
            assert!(clipped > 50, "{name} at {d_in} in: {clipped} clipped");
            let fit = model.fit(&with).unwrap();
            assert!(fit.overlap > 0.7, "{name} at {d_in} in: {fit:?}");
            let removed = model.remove(&with).unwrap();
            // The reflection's light is gone to within a small fraction of what it added to the frame.
            let (before, after) = (rms(&with, &without), rms(&removed, &without));
            assert!(
                after < 0.2 * before,
                "{name} at {d_in} in: RMS {before:.4} → {after:.4}"
            );
            // Its flux is the mirror's (Photometry::glint_white_mm2), to within a quarter: the fit reads it from the
            // clipped area alone.
            let pixel_mm = camera.sensor().pitch_um * 1e-3 / camera.magnification(d).unwrap();
            let flux = camera.photometry().glint_white_mm2() / (pixel_mm * pixel_mm);
            assert!(
                (fit.flux / flux - 1.0).abs() < 0.25,
                "{name} at {d_in} in: {} of {flux}",
                fit.flux
            );
        }
        // Bright skin that clips far from the reflection is neither fitted nor painted over.
        let d = 21.5 * MM_PER_IN;
        let psf = engine.psf_checked(&camera.pupil_phase(d).unwrap()).unwrap();
        let mut with = det.expose(
            &blur(&camera, &psf, &flat_eye(0.2, true), d, &det).unwrap(),
            &Exposure::of(&camera, d),
            9,
        );
        let alone = model.fit(&with).unwrap();
        let w = with.width();
        for y in 5..15 {
            for x in 5..25 {
                with.data_mut()[y * w + x] = 1.0;
            }
        }
        assert_eq!(model.fit(&with).unwrap(), alone);
        let removed = model.remove(&with).unwrap();
        assert!((0..200).all(|i| removed.data()[(5 + i / 20) * w + 5 + i % 20] == 1.0));
        // Clipped light no point source could make is left alone: an overexposed frame, a large clipped patch.
        assert!(model.remove(&GreyImage::filled(300, 200, 1.0)).is_none());
        let mut patch = GreyImage::filled(300, 200, 0.2);
        for y in 20..180 {
            for x in 20..280 {
                patch.data_mut()[y * 300 + x] = 1.0;
            }
        }
        assert!(model.remove(&patch).is_none());
        // A frame with nothing clipped is left alone.
        assert!(model.remove(&GreyImage::filled(64, 64, 0.5)).is_none());
    }
}

#[test]
fn a_filter_designed_at_the_eyes_field_point_restores_it_better_than_the_axis_filter() {
    use wfiris_optics::spec::{CameraSpec, FieldSpec};
    // `wfc-cubic` as a thin singlet (stop at the lens) on the 2/3-in sensor: near the corner of its frame at 22 in
    // the singlet's astigmatism and field curvature change the PSF, which the axis' filter was not designed for.
    let mut spec: CameraSpec = Camera::preset("wfc-cubic").unwrap().spec().clone();
    spec.name = "wfc-cubic-singlet".into();
    spec.lens.field = Some(FieldSpec::thin_lens());
    let camera = Camera::from_spec(&spec)
        .unwrap()
        .on_sensor_preset("icx285")
        .unwrap();
    let det = Detector::default();
    let engine = capture_engine(&camera, &det).unwrap();
    let (scene, _) = scene();
    let cfg = FilterDesign::default();
    let d = 22.0 * MM_PER_IN;
    // Near the corner of the 8.8 × 6.6 mm sensor: the object point imaged there at 22 in.
    let corner = (4.0, 3.0);
    let m = camera.magnification(d).unwrap();
    let psf = engine.psf(
        &camera
            .pupil_phase_at(d, (corner.0 / m, corner.1 / m))
            .unwrap(),
    );
    let (sharp, raw) = sharp_and_raw(&camera, &engine, &psf, &scene, d, &det, 5);
    let range: Vec<f64> = (0..=8)
        .map(|i| (20.0 + 0.5 * i as f64) * MM_PER_IN)
        .collect();
    let axis = design(&camera, &engine, &range, &det, &cfg).unwrap();
    let there = design_at(&camera, &engine, &range, Some(corner), &det, &cfg).unwrap();
    // The frame is 267 × 236 px: its edges (replicated past the frame by the filter) are left out.
    let margin = 30;
    let (e_axis, e_there) = (
        rms_central(&axis.apply(&raw), &sharp, margin),
        rms_central(&there.apply(&raw), &sharp, margin),
    );
    println!("corner: rms axis filter {e_axis:.4}, the corner's {e_there:.4}");
    // The MMSE filter for the corner's PSF is the better estimate of the corner's sharp image.
    assert!(e_there < 0.95 * e_axis, "{e_there} vs {e_axis}");
    // At the axis, and for a camera whose file models no field aberrations anywhere, it is the axis' filter.
    let at_axis = design_at(&camera, &engine, &range, Some((0.0, 0.0)), &det, &cfg).unwrap();
    assert_eq!(at_axis.kernel, axis.kernel);
    let plain = Camera::preset("wfc-cubic").unwrap();
    let plain_engine = capture_engine(&plain, &det).unwrap();
    assert_eq!(
        design_at(&plain, &plain_engine, &range, Some(corner), &det, &cfg)
            .unwrap()
            .kernel,
        design(&plain, &plain_engine, &range, &det, &cfg)
            .unwrap()
            .kernel
    );
}
