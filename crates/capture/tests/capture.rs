//! Simulated capture against independent facts: a slanted edge's measured MTF is the model's (optics × pixel), and
//! shot noise has variance equal to its mean in electrons.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use wfiris_capture::{blur, capture_engine, capture_engine_over, shot_noise, Detector, Scene};
use wfiris_image::GreyImage;
use wfiris_optics::otf::pixel_mtf;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

/// A sharp, anti-aliased edge at `angle_deg` from vertical through the image centre: 0.2 left, 0.8 right.
fn edge(n: usize, angle_deg: f64) -> GreyImage {
    let (s, c) = angle_deg.to_radians().sin_cos();
    let mid = n as f64 / 2.0;
    let data = (0..n * n)
        .map(|i| {
            let (x, y) = ((i % n) as f64 - mid, (i / n) as f64 - mid);
            // Signed distance to the edge, px; coverage over the pixel ≈ clamp(d + ½).
            let d = x * c - y * s;
            (0.2 + 0.6 * (d + 0.5).clamp(0.0, 1.0)) as f32
        })
        .collect();
    GreyImage::new(n, n, data).unwrap()
}

/// MTF of a slanted-edge capture (ISO 12233 style): per-row edge positions fitted by a line, pixels binned by their
/// distance to it at ¼ px, ESF → LSF (Hann window) → |DFT| at `freqs` (cycles/px along the edge normal).
fn slanted_edge_mtf(img: &GreyImage, freqs: &[f64]) -> Vec<f64> {
    let (w, h) = (img.width(), img.height());
    let rows: Vec<(f64, f64)> = (h / 8..h - h / 8)
        .map(|y| {
            let (mut s, mut sw) = (0.0, 0.0);
            for x in 1..w - 1 {
                let d = (img.at(x + 1, y) - img.at(x - 1, y)).abs() as f64;
                s += d * x as f64;
                sw += d;
            }
            (y as f64, s / sw)
        })
        .collect();
    let n = rows.len() as f64;
    let (my, mx) = (
        rows.iter().map(|r| r.0).sum::<f64>() / n,
        rows.iter().map(|r| r.1).sum::<f64>() / n,
    );
    let b = rows.iter().map(|r| (r.0 - my) * (r.1 - mx)).sum::<f64>()
        / rows.iter().map(|r| (r.0 - my).powi(2)).sum::<f64>();
    let cos = 1.0 / (1.0 + b * b).sqrt();
    let bins_per_px = 4.0;
    let half = 24.0;
    let nb = (2.0 * half * bins_per_px) as usize;
    let (mut sum, mut count) = (vec![0.0; nb], vec![0usize; nb]);
    for y in h / 8..h - h / 8 {
        for x in 0..w {
            let d = (x as f64 - (mx + b * (y as f64 - my))) * cos;
            let k = ((d + half) * bins_per_px).floor();
            if k >= 0.0 && (k as usize) < nb {
                sum[k as usize] += img.at(x, y) as f64;
                count[k as usize] += 1;
            }
        }
    }
    let esf: Vec<f64> = sum
        .iter()
        .zip(&count)
        .map(|(s, &c)| s / c.max(1) as f64)
        .collect();
    let lsf: Vec<f64> = (0..nb)
        .map(|i| {
            let d = if i == 0 || i + 1 == nb {
                0.0
            } else {
                (esf[i + 1] - esf[i - 1]) / 2.0
            };
            d * 0.5 * (1.0 - (std::f64::consts::TAU * i as f64 / (nb - 1) as f64).cos())
        })
        .collect();
    let dc: f64 = lsf.iter().sum();
    freqs
        .iter()
        .map(|f| {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in lsf.iter().enumerate() {
                let x = i as f64 / bins_per_px;
                re += v * (std::f64::consts::TAU * f * x).cos();
                im -= v * (std::f64::consts::TAU * f * x).sin();
            }
            // The ¼-px bins and the central difference blur the ESF a little: divide out their sinc.
            let bin = std::f64::consts::PI * f / bins_per_px;
            let diff = (2.0 * bin).sin() / (2.0 * bin);
            let binning = bin.sin() / bin;
            (re * re + im * im).sqrt() / dc / (diff * binning)
        })
        .collect()
}

#[test]
fn slanted_edge_mtf_matches_optics_times_pixel() {
    let camera = Camera::preset("traditional").unwrap();
    let detector = Detector::default();
    let engine = capture_engine(&camera, &detector).unwrap();
    assert!(
        (engine.dx_um() * detector.subpixels as f64 / camera.sensor().pitch_um - 1.0).abs() < 5e-3
    );
    for d_in in [21.5, 21.0, 22.5] {
        let d = d_in * MM_PER_IN;
        let m = camera.magnification(d).unwrap();
        // Reference pixels of 0.6 µm at the sensor: far finer than the 2.3 µm sub-pixels.
        let scene = Scene {
            image: edge(900, 5.0),
            mm_per_px: 0.6e-3 / m,
            corneal_apex_px: None,
        };
        let psf = engine.psf(&camera.pupil_phase(d).unwrap());
        let img = blur(&camera, &psf, &scene, d, &detector).unwrap();
        let pitch_mm = camera.sensor().pitch_um * 1e-3;
        let freqs_lpmm = [10.0, 20.0, 40.0, 60.0, 80.0];
        let per_px: Vec<f64> = freqs_lpmm.iter().map(|f| f * pitch_mm).collect();
        let measured = slanted_edge_mtf(&img, &per_px);
        let model: Vec<f64> = psf
            .mtf_x(&freqs_lpmm)
            .iter()
            .zip(&freqs_lpmm)
            .map(|(m, &f)| m * pixel_mtf(f, camera.sensor().aperture_um()))
            .collect();
        for ((f, a), b) in freqs_lpmm.iter().zip(&measured).zip(&model) {
            assert!(
                (a - b).abs() < 0.05,
                "{d_in} in, {f} lp/mm: measured {a:.3}, model {b:.3}"
            );
        }
    }
}

#[test]
fn shot_noise_variance_equals_its_mean_in_electrons() {
    let mut rng = Pcg64::seed_from_u64(7);
    for mean in [5.0, 100.0, 2_000.0, 15_000.0] {
        let draws: Vec<f64> = (0..40_000).map(|_| shot_noise(mean, &mut rng)).collect();
        let m = draws.iter().sum::<f64>() / draws.len() as f64;
        let var = draws.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (draws.len() - 1) as f64;
        assert!(
            (m - mean).abs() < 4.0 * (mean / draws.len() as f64).sqrt() + 1e-9,
            "mean {m} vs {mean}"
        );
        assert!(
            (var / mean - 1.0).abs() < 0.04,
            "variance {var} vs mean {mean}"
        );
    }
}

#[test]
fn exposure_noise_follows_the_light_the_f_number_and_the_distance() {
    use wfiris_capture::Exposure;
    let flat = GreyImage::filled(200, 200, 0.5);
    let det = Detector {
        read_noise_electrons: 0.0,
        adc_bits: 16,
        ..Detector::default()
    };
    // Mean and variance of the electrons read back.
    let stats = |light: &Exposure| {
        let img = det.expose(&flat, light, 11);
        let e: Vec<f64> = img
            .data()
            .iter()
            .map(|&v| v as f64 * light.full_scale_electrons)
            .collect();
        let m = e.iter().sum::<f64>() / e.len() as f64;
        let var = e.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (e.len() - 1) as f64;
        (m, var)
    };
    let d = 21.5 * MM_PER_IN;
    let plain = Camera::preset("traditional").unwrap();
    let f8 = Camera::preset("commercial-f8").unwrap();
    let (lp, l8) = (Exposure::of(&plain, d), Exposure::of(&f8, d));
    let (mp, vp) = stats(&lp);
    let expected = 0.5 * lp.white_electrons + lp.dark_electrons;
    assert!(
        (mp / expected - 1.0).abs() < 0.003 && (vp / mp - 1.0).abs() < 0.05,
        "{mp} {vp}"
    );
    // F/8 collects (N_w(3.5)/N_w(8))² of the light: the same illumination for both.
    let (m8, v8) = stats(&l8);
    let ratio = (plain.working_f_number() / f8.working_f_number()).powi(2);
    assert!((m8 / mp / ratio - 1.0).abs() < 0.01, "{m8} {mp}");
    assert!((v8 / m8 - 1.0).abs() < 0.05);
    // A source beside the lens: 28 in gets (21.5/28)² of 21.5 in's light.
    let far = Exposure::of(&plain, 28.0 * MM_PER_IN);
    assert!((far.white_electrons / lp.white_electrons - (21.5f64 / 28.0).powi(2)).abs() < 1e-12);
    assert_eq!(
        det.expose(&flat, &lp, 11),
        det.expose(&flat, &lp, 11),
        "deterministic per seed"
    );
    // More light than the full well holds saturates at it, whatever the gain.
    let blinding = Exposure {
        white_electrons: 10.0 * det.full_well_electrons,
        dark_electrons: 0.0,
        full_scale_electrons: 2.0 * det.full_well_electrons,
    };
    let (ms, _) = stats(&blinding);
    assert!((ms / det.full_well_electrons - 1.0).abs() < 1e-3, "{ms}");
}

#[test]
fn the_adcs_pedestal_holds_black_and_white_spans_the_dns_above_it() {
    // A 12-bit ADC with black at 64 DN: black reads 64 DN, white (at full well, no noise) 4095 DN, and taking the
    // pedestal off gives back 0 and 1.
    let det = Detector {
        read_noise_electrons: 0.0,
        adc_bits: 12,
        black_level_dn: 64,
        ..Detector::default()
    };
    det.validate().unwrap();
    let light = wfiris_capture::Exposure {
        white_electrons: det.full_well_electrons,
        dark_electrons: 0.0,
        full_scale_electrons: det.full_well_electrons,
    };
    let black = det.expose(&GreyImage::filled(8, 8, 0.0), &light, 1);
    let white = det.expose(&GreyImage::filled(8, 8, 1.0), &light, 1);
    let dn = |img: &GreyImage| (img.data()[0] as f64 * 4095.0).round();
    assert_eq!(dn(&black), 64.0);
    assert!(white.data().iter().all(|&v| v as f64 * 4095.0 > 4000.0));
    let off = wfiris_image::frame::subtract_black_level(black, 12, 64);
    assert!(off.data().iter().all(|&v| v == 0.0));
    // A pedestal at or above white is refused.
    let bad = Detector {
        black_level_dn: 4095,
        ..det
    };
    assert!(bad.validate().is_err());
}

#[test]
fn the_capture_engine_samples_every_distance_without_aliasing() {
    // wfc-designed at 12 in needs 510 pupil samples; its own 512 used to land at 502 in the capture engine, and the
    // sweep failed there. Every preset over a range well past the paper's, on both sides.
    let distances: Vec<f64> = (0..=28).map(|i| (12.0 + i as f64) * MM_PER_IN).collect();
    for name in wfiris_optics::spec::PRESETS {
        let camera = Camera::preset(name).unwrap();
        let detector = Detector::default().for_camera(&camera);
        let engine = capture_engine_over(&camera, &detector, &distances).unwrap();
        for &d in &distances {
            let phase = camera.pupil_phase(d).unwrap();
            assert!(
                engine.psf_checked(&phase).is_ok(),
                "{name} at {:.0} in: {} samples",
                d / MM_PER_IN,
                engine.pupil_samples()
            );
        }
    }
}

/// A flat scene of `level`, 20 mm square at 0.05 mm per px, with its corneal apex (if any) at its centre.
fn flat_scene(level: f32, apex: bool) -> Scene {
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

#[test]
fn the_corneal_reflection_has_the_mirrors_flux_position_and_size() {
    let camera = Camera::preset("traditional").unwrap();
    let p = camera.photometry();
    // By hand: R_c·π·(r/2)²/R_white = 0.025 × π × 3.9² / 0.33 = 3.6200 mm².
    assert!(
        (p.glint_white_mm2() - 3.6200).abs() < 1e-3,
        "{}",
        p.glint_white_mm2()
    );
    let d = 21.5 * MM_PER_IN;
    // 7.8 mm × sin(atan(50 / 546.1) / 2) = 0.3565 mm towards the source; 5 mm × 3.9 / 546.1 = 35.7 µm across.
    assert!(
        (p.glint_offset_mm(d) - 0.3565).abs() < 1e-3,
        "{}",
        p.glint_offset_mm(d)
    );
    assert!((p.glint_diameter_mm(d) - 0.03571).abs() < 1e-4);

    // The capture conserves the reflection's light: the noise-free frame gains F / (pixel at the object)² in
    // scene-white units, wherever the PSF spreads it (the kernel has unit sum; the frame holds it all).
    let det = Detector::default().for_camera(&camera);
    for name in ["traditional", "wfc-cubic"] {
        let camera = Camera::preset(name).unwrap();
        let engine = capture_engine(&camera, &det).unwrap();
        for d_in in [18.0, 21.5, 26.0] {
            let d = d_in * MM_PER_IN;
            let psf = engine.psf(&camera.pupil_phase(d).unwrap());
            let with = blur(&camera, &psf, &flat_scene(0.1, true), d, &det).unwrap();
            let without = blur(&camera, &psf, &flat_scene(0.1, false), d, &det).unwrap();
            let added: f64 = with
                .data()
                .iter()
                .zip(without.data())
                .map(|(a, b)| (a - b) as f64)
                .sum();
            let pixel_mm = camera.sensor().pitch_um * 1e-3 / camera.magnification(d).unwrap();
            let expected = p.glint_white_mm2() / (pixel_mm * pixel_mm);
            assert!(
                (added / expected - 1.0).abs() < 0.01,
                "{name} at {d_in} in: {added:.1} of {expected:.1} pixel-whites"
            );
        }
    }
}

#[test]
fn the_corneal_reflection_is_blurred_as_a_bright_spot_of_the_scene_is() {
    // The reflection is added by a direct sum of the kernel, the scene by FFT: a bright disc drawn into the scene
    // at the same place must come out in the same shape (a flipped kernel would mirror the cubic's L-shaped PSF).
    // A source 28 mm across makes a reflection 0.2 mm across at 21.5 in (28 × 3.9 / 546.1 mm): 4 reference px.
    let mut spec = Camera::preset("wfc-cubic").unwrap().spec().clone();
    spec.illumination.source_diameter = "28 mm".into();
    let camera = Camera::from_spec(&spec).unwrap();
    let det = Detector::default().for_camera(&camera);
    let engine = capture_engine(&camera, &det).unwrap();
    let d = 21.5 * MM_PER_IN;
    let psf = engine.psf(&camera.pupil_phase(d).unwrap());
    let base = blur(&camera, &psf, &flat_scene(0.1, false), d, &det).unwrap();
    let glint = blur(&camera, &psf, &flat_scene(0.1, true), d, &det).unwrap();
    // The same flux as a disc of radius 2 reference px (0.1 mm) at the reflection's place.
    let p = camera.photometry();
    assert!((p.glint_diameter_mm(d) - 0.2).abs() < 1e-3);
    let (cx, cy) = (199.5 + p.glint_offset_mm(d) / 0.05, 199.5);
    let mut img = GreyImage::filled(400, 400, 0.1);
    let inside: Vec<(usize, usize)> = (0..400 * 400)
        .map(|i| (i % 400, i / 400))
        .filter(|&(x, y)| (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2) <= 4.0)
        .collect();
    let per_px = (p.glint_white_mm2() / (0.05 * 0.05) / inside.len() as f64) as f32;
    for &(x, y) in &inside {
        img.data_mut()[y * 400 + x] = 0.1 + per_px;
    }
    let disc = Scene {
        image: img,
        mm_per_px: 0.05,
        corneal_apex_px: None,
    };
    let drawn = blur(&camera, &psf, &disc, d, &det).unwrap();
    // Compared within ±100 px of the reflection (the FFT leaves a faint haze of its 10⁴ : 1 contrast elsewhere).
    let (w, h) = (glint.width(), glint.height());
    let (px, py) = (
        (cx * 0.05 * camera.magnification(d).unwrap() / 4.65e-3) as usize,
        (cy * 0.05 * camera.magnification(d).unwrap() / 4.65e-3) as usize,
    );
    let window = |img: &GreyImage, dx: isize, dy: isize| -> Vec<f64> {
        let mut v = Vec::new();
        for y in py - 100..=py + 100 {
            for x in px - 100..=px + 100 {
                let (sx, sy) = (x as isize + dx, y as isize + dy);
                let inside = sx >= 0 && sy >= 0 && (sx as usize) < w && (sy as usize) < h;
                v.push(if inside {
                    (img.at(sx as usize, sy as usize) - base.at(sx as usize, sy as usize)) as f64
                } else {
                    0.0
                });
            }
        }
        v
    };
    let (a, b) = (window(&glint, 0, 0), window(&drawn, 0, 0));
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
    let correlation = |u: &[f64], v: &[f64]| dot(u, v) / (dot(u, u) * dot(v, v)).sqrt();
    let c = correlation(&a, &b);
    assert!(c > 0.98, "correlation {c:.4}");
    let centroid = |v: &[f64]| {
        let total: f64 = v.iter().sum();
        let x: f64 = v
            .iter()
            .enumerate()
            .map(|(i, f)| (i % 201) as f64 * f)
            .sum::<f64>()
            / total;
        let y: f64 = v
            .iter()
            .enumerate()
            .map(|(i, f)| (i / 201) as f64 * f)
            .sum::<f64>()
            / total;
        (x, y)
    };
    let (ga, gb) = (centroid(&a), centroid(&b));
    assert!(
        (ga.0 - gb.0).abs() < 0.5 && (ga.1 - gb.1).abs() < 0.5,
        "{ga:?} {gb:?}"
    );
    // The reflection turned through 180° about its centroid (a kernel applied flipped) would not match.
    let (ox, oy) = (
        (px as f64 - 100.0 + ga.0).round() as usize,
        (py as f64 - 100.0 + ga.1).round() as usize,
    );
    let turned: Vec<f64> = (0..201 * 201)
        .map(|i| {
            let (x, y) = (px - 100 + i % 201, py - 100 + i / 201);
            let (tx, ty) = (2 * ox as isize - x as isize, 2 * oy as isize - y as isize);
            if tx >= 0 && ty >= 0 && (tx as usize) < w && (ty as usize) < h {
                (glint.at(tx as usize, ty as usize) - base.at(tx as usize, ty as usize)) as f64
            } else {
                0.0
            }
        })
        .collect();
    let t = correlation(&turned, &b);
    assert!(t < c - 0.2, "turned {t:.3} against {c:.3}");
}

#[test]
fn the_corneal_reflection_saturates_more_of_a_wavefront_coded_frame() {
    use wfiris_capture::Exposure;
    let d = 21.5 * MM_PER_IN;
    let saturated = |name: &str| {
        let camera = Camera::preset(name).unwrap();
        let det = Detector::default().for_camera(&camera);
        let engine = capture_engine(&camera, &det).unwrap();
        let psf = engine.psf(&camera.pupil_phase(d).unwrap());
        let clean = blur(&camera, &psf, &flat_scene(0.1, true), d, &det).unwrap();
        let raw = det.expose(&clean, &Exposure::of(&camera, d), 1);
        raw.data().iter().filter(|&&v| v >= 1.0).count()
    };
    let (plain, cubic) = (saturated("traditional"), saturated("wfc-cubic"));
    // In focus the plain lens concentrates the reflection in a few pixels; the cubic spreads it along its PSF's arms.
    assert!((1..100).contains(&plain), "traditional: {plain}");
    assert!(
        cubic > 5 * plain,
        "wfc-cubic {cubic} against traditional {plain}"
    );
}
