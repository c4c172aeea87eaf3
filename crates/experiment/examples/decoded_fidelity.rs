//! How faithfully a camera's decoded frame reproduces the in-focus plain-lens frame of the same scene, through focus,
//! with no noise: a diagnostic for the masked cameras' dip at focus (docs/simulation.md).
//!
//! `cargo run --release -p wfiris-experiment --example decoded_fidelity -- [CAMERA] [DISTANCES_IN,…] [SUBPIXELS]`
//! (defaults: wfc-cubic; 17,19.5,20.5,21,21.5,22,22.5,23.5,26; the detector's 3 sub-pixels).
//!
//! For each distance: a synthetic eye's scene (the calibrated generator, seed 2005, person 1) captured noise-free
//! through CAMERA and decoded with the filter designed for that distance (the oracle), against the same scene through
//! `traditional` at its focus — both at CAMERA's magnification at that distance, so only the optics and the decoding
//! differ. Printed: the relative RMS difference over the central half of the frame, in two bands of the
//! difference's spectrum (below and above 0.25 cycles/px), the kernel's noise gain Σk², and the decoded system's
//! modulation and phase along x at 0.1, 0.2 and 0.3 cycles/px; the design's |H| (the pixel-level PSF's DFT) beside
//! the optics × pixel; and the measured transfer of the decoded frame against the reference by direction.
//!
//! Environment: `KERNEL_PX` and `DESIGN_PX` override the filter's kernel and design grid (defaults 255 and 512),
//! `TEXTURE_SIGMA` the texture power it assumes (a larger σ: less noise, nearer an inverse filter), and `SAVE=DIR`
//! writes each distance's raw, decoded and reference frames and their difference as PNGs.

use num_complex::Complex64;
use wfiris_capture::{blur, capture_engine_over, Detector, Scene};
use wfiris_decode::{decoded_otf_x, design, FilterDesign};
use wfiris_experiment::synthetic_scene;
use wfiris_experiment::texture::patch_dft;
use wfiris_image::GreyImage;
use wfiris_optics::{units::MM_PER_IN, Camera};
use wfiris_synth::{render, EyeIdentity, Side};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let camera = Camera::preset(args.first().map_or("wfc-cubic", |s| s.as_str())).expect("preset");
    let distances_in: Vec<f64> = args
        .get(1)
        .map_or("17,19.5,20.5,21,21.5,22,22.5,23.5,26", |s| s.as_str())
        .split(',')
        .map(|v| v.parse().expect("distance"))
        .collect();
    let subpixels: usize = args.get(2).map_or(3, |s| s.parse().expect("subpixels"));
    let plain = Camera::preset("traditional").expect("preset");
    let detector = Detector {
        subpixels,
        ..Detector::default()
    }
    .for_camera(&camera);
    let distances_mm: Vec<f64> = distances_in.iter().map(|d| d * MM_PER_IN).collect();
    let engine = capture_engine_over(&camera, &detector, &distances_mm).expect("engine");
    let plain_engine = capture_engine_over(&plain, &detector, &distances_mm).expect("engine");
    let cfg = synthetic_scene(2005);
    let (image, _) = render(&EyeIdentity::new(2005, 1, Side::Left), 1, &cfg);
    let scene = Scene {
        image,
        mm_per_px: 1.0 / cfg.px_per_mm,
        corneal_apex_px: None,
    };
    println!(
        "{} against traditional in focus, noise-free, {} sub-pixels",
        camera.name(),
        subpixels
    );
    println!("distance_in  W020_waves  rel_rms_all  rel_rms_below_0.25cpp  rel_rms_above  noise_gain  |HG|@0.1,0.2,0.3  arg(HG)_rad@0.1,0.2,0.3");
    // `TEXTURE_SIGMA=…` raises the texture's power in the filter's design, i.e. lowers the noise it assumes.
    let design_cfg = FilterDesign {
        texture_sigma: std::env::var("TEXTURE_SIGMA")
            .map_or(FilterDesign::default().texture_sigma, |v| {
                v.parse().expect("sigma")
            }),
        kernel_px: std::env::var("KERNEL_PX").map_or(FilterDesign::default().kernel_px, |v| {
            v.parse().expect("kernel")
        }),
        design_px: std::env::var("DESIGN_PX").map_or(FilterDesign::default().design_px, |v| {
            v.parse().expect("design")
        }),
        ..FilterDesign::default()
    };
    let plain_focus_psf =
        plain_engine.psf(&plain.pupil_phase(plain.focus_distance_mm()).expect("focus"));
    for (&d_in, &d) in distances_in.iter().zip(&distances_mm) {
        let psf = engine.psf(&camera.pupil_phase(d).expect("distance"));
        let filter = design(&camera, &engine, &[d], &detector, &design_cfg).expect("filter");
        let raw = blur(&camera, &psf, &scene, d, &detector).expect("capture");
        let decoded = filter.apply(&raw);
        // The reference: the same scene at the same magnification through a sharp plain lens (its PSF at focus).
        let reference = blur(&camera, &plain_focus_psf, &scene, d, &detector).expect("reference");
        let (all, low, high) = relative_rms(&decoded, &reference);
        let sectors = transfer_by_angle(&decoded, &reference);
        if let Ok(dir) = std::env::var("SAVE") {
            let p = |what: &str| std::path::PathBuf::from(&dir).join(format!("{what}_{d_in}.png"));
            decoded.save_png(&p("decoded")).expect("png");
            reference.save_png(&p("reference")).expect("png");
            raw.save_png(&p("raw")).expect("png");
            let diff: Vec<f32> = decoded
                .data()
                .iter()
                .zip(reference.data())
                .map(|(a, b)| 0.5 + 2.0 * (a - b))
                .collect();
            GreyImage::new(decoded.width(), decoded.height(), diff)
                .expect("size")
                .save_png(&p("diff"))
                .expect("png");
        }
        let gain: f64 = filter.kernel.iter().map(|&k| (k as f64).powi(2)).sum();
        let pitch_mm = camera.sensor().pitch_um * 1e-3;
        let freqs: Vec<f64> = [0.1, 0.2, 0.3].iter().map(|c| c / pitch_mm).collect();
        let hg = decoded_otf_x(&camera, &psf, Some(&filter), &freqs);
        println!(
            "{d_in:>10.2}  {:>9.2}  {all:>11.3}  {low:>21.3}  {high:>13.3}  {gain:>10.2}  {}  {}",
            camera.w020_waves(d).expect("distance"),
            hg.iter()
                .map(|z| format!("{:.2}", z.norm()))
                .collect::<Vec<_>>()
                .join(","),
            hg.iter()
                .map(|z| format!("{:+.2}", z.arg()))
                .collect::<Vec<_>>()
                .join(","),
        );
        // The design's view of the system: the DFT of the pixel-level PSF along fx (fy = 0), against the optics' OTF ×
        // the pixel's MTF that the decoded response above multiplies.
        let side = design_cfg.design_px;
        let ppsf = wfiris_decode::pixel_psf(&camera, &engine, d, detector.subpixels, side)
            .expect("pixel psf");
        let c = (side / 2) as f64;
        let design_h: Vec<String> = [0.1f64, 0.2, 0.3]
            .iter()
            .map(|&f| {
                let z: Complex64 = ppsf
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| {
                        let x = (i % side) as f64 - c;
                        Complex64::from_polar(v as f64, -std::f64::consts::TAU * f * x)
                    })
                    .sum();
                format!("{:.3}", z.norm())
            })
            .collect();
        let optics_h: Vec<String> = decoded_otf_x(&camera, &psf, None, &freqs)
            .iter()
            .map(|z| format!("{:.3}", z.norm()))
            .collect();
        println!(
            "            |H| at 0.1,0.2,0.3 cpp: design (pixel PSF DFT) {}  optics × pixel {}",
            design_h.join(","),
            optics_h.join(",")
        );
        println!("            measured D/R at 0.08–0.16 cpp by direction (0°, 45°, 90°, 135°): {sectors}");
    }
}

/// The DFT of `img`'s central square of side `n` ([`patch_dft`]: mean removed, Hann-windowed with `hann`; index
/// kx·n + ky).
fn centre_dft(img: &GreyImage, n: usize, hann: bool) -> Vec<Complex64> {
    let (x0, y0) = ((img.width() - n) / 2, (img.height() - n) / 2);
    patch_dft(n, &|x, y| img.at(x0 + x, y0 + y) as f64, hann)
}

/// The signed frequency of DFT index `k` of `n`, cycles/px.
fn freq(k: usize, n: usize) -> f64 {
    (if k > n / 2 {
        k as f64 - n as f64
    } else {
        k as f64
    }) / n as f64
}

/// The RMS of `a − b` over the central square relative to the RMS of `b` there (means removed), in all, below and
/// above 0.25 cycles/px (Parseval over the difference's DFT).
fn relative_rms(a: &GreyImage, b: &GreyImage) -> (f64, f64, f64) {
    let n = (a.width() / 2).min(a.height() / 2);
    let (da, db) = (centre_dft(a, n, false), centre_dft(b, n, false));
    let (mut low, mut high, mut reference) = (0.0, 0.0, 0.0);
    for (i, (za, zb)) in da.iter().zip(&db).enumerate() {
        let p = (za - zb).norm_sqr();
        reference += zb.norm_sqr();
        if freq(i / n, n).hypot(freq(i % n, n)) < 0.25 {
            low += p;
        } else {
            high += p;
        }
    }
    let rel = |p: f64| (p / reference).sqrt();
    (rel(low + high), rel(low), rel(high))
}

/// The measured transfer D/R of the decoded frame against the reference at 0.08–0.16 cycles/px (Hann-windowed
/// central square), as Σ D·R̄ / Σ |R|² in four direction sectors of ±22.5° about 0°, 45°, 90° and 135°: real, since
/// each sector holds both k and −k.
fn transfer_by_angle(a: &GreyImage, b: &GreyImage) -> String {
    let n = (a.width() / 2).min(a.height() / 2);
    let (da, db) = (centre_dft(a, n, true), centre_dft(b, n, true));
    let (mut num, mut den) = ([0.0f64; 4], [0.0f64; 4]);
    for (i, (za, zb)) in da.iter().zip(&db).enumerate() {
        let (fx, fy) = (freq(i / n, n), freq(i % n, n));
        if !(0.08..=0.16).contains(&fx.hypot(fy)) {
            continue;
        }
        // Direction modulo 180°, image y down.
        let sector = (((fy.atan2(fx).to_degrees().rem_euclid(180.0) + 22.5) / 45.0) as usize) % 4;
        num[sector] += (za * zb.conj()).re;
        den[sector] += zb.norm_sqr();
    }
    (0..4)
        .map(|s| format!("{:.2}", num[s] / den[s].max(1e-30)))
        .collect::<Vec<_>>()
        .join("  ")
}
