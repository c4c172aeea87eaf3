//! The optics model against independent facts: analytic MTFs, 1-D integrals of the pupil autocorrelation,
//! Strehl ratios, the Airy pattern, symmetry, and the stationary-phase view of the cubic mask.

use num_complex::Complex64;
use wfiris_optics::otf::diffraction_limited_mtf;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{
    Camera, CameraSpec, OtfEngine, PhaseTerm, PsfEngine, PupilPhase, SeparablePolynomial,
};

/// Composite Simpson rule on [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> Complex64, a: f64, b: f64, n: usize) -> Complex64 {
    let h = (b - a) / n as f64;
    let mut acc = f(a) + f(b);
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        acc += f(a + h * i as f64) * w;
    }
    acc * (h / 3.0)
}

/// OTF along fx of a circular pupil (radius 1) whose phase is f(x) + f(y) waves, at normalised frequency
/// ν/ν_c = h: the autocorrelation reduced to one integral over x, the overlap chord 2√(1 − (|x| + h)²) doing the
/// integral over y (Hopkins 1955, for f = W020·x²). With U(u) = ∫P(ξ)exp(−i2πuξ/λf)dξ and
/// OTF(ν) = ∫PSF(u)exp(−i2πνu)du, the OTF is ∫P(ξ)P*(ξ + λfν)dξ: the phase is f(x − h) − f(x + h).
fn otf_1d_integral(f: impl Fn(f64) -> f64, h: f64) -> Complex64 {
    if h >= 1.0 {
        return Complex64::default();
    }
    let lim = 1.0 - h;
    let g = |x: f64| {
        let chord = 2.0 * (1.0 - (x.abs() + h).powi(2)).max(0.0).sqrt();
        Complex64::cis(std::f64::consts::TAU * (f(x - h) - f(x + h))) * chord
    };
    simpson(g, -lim, lim, 40_000) / std::f64::consts::PI
}

/// A preset with its spherical aberration removed, for the tests against defocus-only formulas.
fn without_spherical(name: &str) -> Camera {
    let mut spec = CameraSpec::preset(name).unwrap();
    spec.lens.spherical = Default::default();
    Camera::from_spec(&spec).unwrap()
}

fn engine(n: usize) -> PsfEngine {
    PsfEngine::new(n, 2.0, 0.78, 3.5).unwrap()
}

const FREQS: [f64; 8] = [5.0, 10.0, 20.0, 40.0, 60.0, 80.0, 120.0, 200.0];

#[test]
fn in_focus_mtf_is_the_diffraction_limited_formula() {
    let camera = without_spherical("traditional");
    let psf = camera.psf(camera.focus_distance_mm()).unwrap();
    let fc = camera.cutoff_lpmm();
    // Up to the cutoff, which is the PSF grid's Nyquist frequency at Q = 2.
    let freqs: Vec<f64> = (0..=33).map(|i| i as f64 * 10.0).collect();
    for (f, m) in freqs.iter().zip(psf.mtf_x(&freqs)) {
        let want = diffraction_limited_mtf(f / fc);
        assert!((m - want).abs() < 0.004, "{f} lp/mm: {m} vs {want}");
    }
}

#[test]
fn in_focus_psf_scales_with_the_working_f_number() {
    // The sensor sits at the 21.5 in conjugate of the 50 mm lens, v = 50·546.1/(546.1 − 50) mm, so the image-side
    // cone is F/3.5·v/50 ≈ F/3.853 and the cutoff 1/(λ·N_w) ≈ 332.8 lp/mm, not the 366.3 of F/3.5.
    let camera = without_spherical("traditional");
    let v_mm = 50.0 * 546.1 / (546.1 - 50.0);
    let fc = 1.0 / (0.78e-3 * 3.5 * v_mm / 50.0);
    let psf = camera.psf(546.1).unwrap();
    let freqs = [80.0, 166.0, 250.0, 320.0];
    for (f, m) in freqs.iter().zip(psf.mtf_x(&freqs)) {
        let want = diffraction_limited_mtf(f / fc);
        assert!((m - want).abs() < 0.004, "{f} lp/mm: {m} vs {want}");
        let at_infinity = diffraction_limited_mtf(f / 366.3);
        assert!((m - at_infinity).abs() > 0.02, "{f} lp/mm: {m} is F/3.5's");
    }
}

#[test]
fn defocused_mtf_matches_hopkins_integral() {
    let camera = without_spherical("traditional");
    let engine = camera.psf_engine();
    let fc = camera.cutoff_lpmm();
    for d_in in [18.0, 19.0, 20.0, 23.0, 26.0, 28.0] {
        let d = d_in * MM_PER_IN;
        let w = camera.w020_waves(d).unwrap();
        let psf = engine.psf(&camera.pupil_phase(d).unwrap());
        for (f, m) in FREQS.iter().zip(psf.mtf_x(&FREQS)) {
            let want = otf_1d_integral(|x| w * x * x, f / fc).norm();
            assert!(
                (m - want).abs() < 0.005,
                "{d_in} in, {f} lp/mm: {m} vs {want}"
            );
        }
    }
}

#[test]
fn cubic_mask_with_defocus_matches_the_1d_integral_in_modulus_and_phase() {
    let camera = without_spherical("wfc-cubic");
    let engine = camera.psf_engine();
    let fc = camera.cutoff_lpmm();
    let a = camera
        .mask()
        .unwrap()
        .phase
        .separable()
        .unwrap()
        .coefficients_waves()[3];
    for d_in in [18.0, 21.5, 24.0, 28.0] {
        let d = d_in * MM_PER_IN;
        let w = camera.w020_waves(d).unwrap();
        let otf = engine.psf(&camera.pupil_phase(d).unwrap()).otf_x(&FREQS);
        for (f, got) in FREQS.iter().zip(otf) {
            let want = otf_1d_integral(|x| w * x * x + a * x * x * x, f / fc);
            assert!(
                (got - want).norm() < 0.005,
                "{d_in} in, {f} lp/mm: {got} vs {want}"
            );
        }
    }
}

#[test]
fn defocus_strehl_ratio_is_sinc_squared() {
    // Peak of a defocused PSF over the in-focus peak = |⟨exp(i2πW020ρ²)⟩|² = sinc²(W020) (Born & Wolf §9.1).
    // Both PSFs carry the same energy (Parseval), so the ratio of their normalised peaks is the Strehl ratio.
    let engine = engine(256);
    let centre = |w: f64| {
        let psf = engine.psf(&PupilPhase::new(vec![PhaseTerm::Defocus { w020_waves: w }]));
        let c = psf.size() / 2;
        psf.data()[c * psf.size() + c] as f64
    };
    let peak0 = centre(0.0);
    for w in [0.1, 0.25, 0.5, 0.75, 1.5] {
        let want = ((std::f64::consts::PI * w).sin() / (std::f64::consts::PI * w)).powi(2);
        let got = centre(w) / peak0;
        assert!((got - want).abs() < 0.01, "W020 {w}: {got} vs {want}");
    }
}

#[test]
fn spherical_aberration_strehl_ratio_matches_the_radial_integral() {
    // Strehl = |∫₀¹ exp(i2π(W040·t² + W020·t)) dt|², t = ρ² (Born & Wolf §9.1; rotational symmetry): independent
    // of the FFT. Balancing W040 by W020 = −W040 raises it (Mahajan §2.3).
    let engine = engine(256);
    let centre = |w020: f64, w040: f64| {
        let psf = engine.psf(&PupilPhase::new(vec![
            PhaseTerm::Defocus { w020_waves: w020 },
            PhaseTerm::Spherical { w040_waves: w040 },
        ]));
        let c = psf.size() / 2;
        psf.data()[c * psf.size() + c] as f64
    };
    let peak0 = centre(0.0, 0.0);
    let tau = std::f64::consts::TAU;
    for (w020, w040) in [
        (0.0, 0.25),
        (0.0, 0.6),
        (-0.6, 0.6),
        (0.3, -0.5),
        (-1.0, 1.0),
    ] {
        let want = simpson(
            |t| Complex64::from_polar(1.0, tau * (w040 * t * t + w020 * t)),
            0.0,
            1.0,
            2000,
        )
        .norm_sqr();
        let got = centre(w020, w040) / peak0;
        assert!(
            (got - want).abs() < 0.01,
            "W020 {w020}, W040 {w040}: {got} vs {want}"
        );
    }
    assert!(centre(-0.6, 0.6) > centre(0.0, 0.6));
}

#[test]
fn airy_core_holds_84_percent_of_the_energy() {
    // Encircled energy inside the first dark ring, r = 1.22 λF#, is 1 − J0²(3.832) − J1²(3.832) = 0.838.
    let engine = PsfEngine::new(256, 8.0, 0.78, 3.5).unwrap();
    let psf = engine.psf(&PupilPhase::default());
    let r0 = 1.22 * 0.78 * 3.5;
    let mut inside = 0.0;
    for iy in 0..psf.size() {
        for ix in 0..psf.size() {
            let (x, y) = (psf.coord_um(ix), psf.coord_um(iy));
            if x * x + y * y <= r0 * r0 {
                inside += psf.data()[iy * psf.size() + ix] as f64;
            }
        }
    }
    assert!((inside - 0.838).abs() < 0.01, "{inside}");
    assert!((psf.total() - 1.0).abs() < 1e-4);
}

#[test]
fn psfs_have_the_symmetry_of_their_pupils() {
    let engine = engine(256);
    let m = engine.fft_size();
    let c = m / 2;
    // Defocus + spherical: rotationally symmetric, so PSF(x, y) = PSF(−x, y) = PSF(y, x).
    let psf = engine.psf(&PupilPhase::new(vec![
        PhaseTerm::Defocus { w020_waves: 4.0 },
        PhaseTerm::Spherical { w040_waves: 1.0 },
    ]));
    let v = |ix: usize, iy: usize| psf.data()[iy * m + ix];
    let peak = psf.data().iter().cloned().fold(0.0, f32::max);
    for (dx, dy) in [(3usize, 7usize), (20, 1), (40, 33), (0, 50)] {
        let a = v(c + dx, c + dy);
        for b in [v(c - dx, c + dy), v(c + dx, c - dy), v(c + dy, c + dx)] {
            assert!((a - b).abs() < 1e-4 * peak, "({dx},{dy}): {a} vs {b}");
        }
    }
    // A cubic a(x³ + y³) is symmetric under x ↔ y, and flipping its sign mirrors the PSF through the centre.
    let cubic = |a: f64| {
        engine.psf(&PupilPhase::new(vec![PhaseTerm::Separable(
            SeparablePolynomial::cubic(a),
        )]))
    };
    let (p, q) = (cubic(10.0), cubic(-10.0));
    let peak = p.data().iter().cloned().fold(0.0, f32::max);
    for (dx, dy) in [(3usize, 7usize), (20, 1), (40, 33)] {
        let a = p.data()[(c + dy) * m + c + dx];
        assert!((a - p.data()[(c + dx) * m + c + dy]).abs() < 1e-4 * peak);
        assert!((a - q.data()[(c - dy) * m + c - dx]).abs() < 1e-4 * peak);
    }
}

#[test]
fn cubic_mtf_at_20_lpmm_is_steady_through_focus_while_the_plain_lens_collapses() {
    let freqs = [20.0];
    let spread = |name: &str| {
        let camera = Camera::preset(name).unwrap();
        let engine = camera.psf_engine();
        let values: Vec<f64> = (0..=20)
            .map(|i| {
                let d = (18.0 + 0.5 * i as f64) * MM_PER_IN;
                engine.psf(&camera.pupil_phase(d).unwrap()).mtf_x(&freqs)[0]
            })
            .collect();
        let max = values.iter().cloned().fold(f64::MIN, f64::max);
        let min = values.iter().cloned().fold(f64::MAX, f64::min);
        (min, max)
    };
    let (cmin, cmax) = spread("wfc-cubic");
    assert!(
        (cmax - cmin) / cmax < 0.10,
        "cubic 20 lp/mm spans {cmin}..{cmax}"
    );
    let (tmin, tmax) = spread("traditional");
    assert!(
        tmax > 0.85 && tmin < 0.1 * tmax,
        "traditional 20 lp/mm spans {tmin}..{tmax}"
    );
}

#[test]
fn cubic_mtf_follows_stationary_phase_at_mid_frequencies() {
    // Dowski & Cathey (1995): for phase a·x³ the x-integral is dominated by its stationary point x0 = −W020/(3a),
    // giving |OTF| ≈ (2/π)·√(1 − (|x0| + h)²) / √(12·a·h) at h = ν/ν_c, nearly independent of defocus.
    let camera = Camera::preset("wfc-cubic").unwrap();
    let engine = camera.psf_engine();
    let fc = camera.cutoff_lpmm();
    let a = 19.6;
    let freqs: Vec<f64> = (0..=40).map(|i| 30.0 + 2.0 * i as f64).collect();
    for d_in in [20.0, 21.5, 23.0] {
        let d = d_in * MM_PER_IN;
        let w = camera.w020_waves(d).unwrap();
        let x0: f64 = -w / (3.0 * a);
        let mtf = engine.psf(&camera.pupil_phase(d).unwrap()).mtf_x(&freqs);
        // The exact MTF ripples about the asymptote; compare band averages.
        let got: f64 = mtf.iter().sum::<f64>() / mtf.len() as f64;
        let want: f64 = freqs
            .iter()
            .map(|f| {
                let h = f / fc;
                2.0 / std::f64::consts::PI * (1.0 - (x0.abs() + h).powi(2)).sqrt()
                    / (12.0 * a * h).sqrt()
            })
            .sum::<f64>()
            / freqs.len() as f64;
        assert!(
            (got - want).abs() / want < 0.05,
            "{d_in} in: {got} vs {want}"
        );
    }
}

#[test]
fn two_d_otf_agrees_with_the_line_spread_slice() {
    let camera = Camera::from_spec(&{
        let mut s = CameraSpec::wfc_cubic();
        s.sampling.pupil_samples = 288;
        s
    })
    .unwrap();
    let psf = camera.psf(20.0 * MM_PER_IN).unwrap();
    let otf = OtfEngine::new(psf.size()).otf(&psf);
    let slice = otf.slice_fx();
    let freqs: Vec<f64> = (0..slice.len()).map(|k| k as f64 * otf.df_lpmm()).collect();
    let exact = psf.otf_x(&freqs);
    for (k, (a, b)) in slice.iter().zip(&exact).enumerate().step_by(7) {
        let a = Complex64::new(a.re as f64, a.im as f64);
        assert!((a - b).norm() < 1e-4, "k={k}: {a} vs {b}");
    }
    assert!((otf.at(0, 0).re - 1.0).abs() < 1e-6);
}

#[test]
fn otf_along_a_direction_is_the_2d_otf_on_that_line() {
    let camera = Camera::from_spec(&{
        let mut s = CameraSpec::wfc_cubic();
        s.sampling.pupil_samples = 288;
        s
    })
    .unwrap();
    let psf = camera.psf(20.0 * MM_PER_IN).unwrap();
    let otf = OtfEngine::new(psf.size()).otf(&psf);
    let m = otf.size();
    let df = otf.df_lpmm();
    // Along x it is the line-spread transform; along the diagonals it passes through the 2-D grid's (k, ±k).
    let freqs: Vec<f64> = (0..40).map(|k| k as f64 * df).collect();
    for (a, b) in psf
        .otf_along([2.0, 0.0], &freqs)
        .iter()
        .zip(psf.otf_x(&freqs))
    {
        assert!((a - b).norm() < 1e-8, "{a} vs {b}");
    }
    let diag: Vec<f64> = (0..40).map(|k| k as f64 * df * 2f64.sqrt()).collect();
    let up = psf.otf_along([1.0, 1.0], &diag);
    let down = psf.otf_along([1.0, -1.0], &diag);
    for k in (0..40).step_by(3) {
        let at = |ky: usize| {
            let c = otf.at(k, ky);
            Complex64::new(c.re as f64, c.im as f64)
        };
        assert!(
            (at(k) - up[k]).norm() < 1e-4,
            "k={k}: {} vs {}",
            at(k),
            up[k]
        );
        assert!((at((m - k) % m) - down[k]).norm() < 1e-4, "k={k}");
    }
    // Off the axis a separable mask's MTF is nearly the product of its axis MTFs, |H(f cos θ)·H(f sin θ)|: 5° from x
    // the cubic's is well below its MTF along x, which is why an edge's model is taken along the edge's normal.
    let f = [0.5 / 4.65e-3];
    let tilt = 5f64.to_radians();
    let (along_x, at_5) = (
        psf.mtf_x(&f)[0],
        psf.mtf_along([tilt.cos(), tilt.sin()], &f)[0],
    );
    assert!(at_5 < 0.8 * along_x, "{at_5} vs {along_x}");
}

#[test]
fn designed_preset_keeps_more_code_band_modulation_than_the_cubic_within_the_sag_limit() {
    // The shipped design (docs/design.md) against the off-the-shelf element, through the FFT model: its smallest
    // MTF over 18–28 in at the iris code's 4–25 lp/mm is higher, and its sag stays within 40 µm of PMMA.
    let min_mtf = |name: &str| {
        let camera = Camera::preset(name).unwrap();
        let freqs = [4.0, 8.0, 12.0, 16.0, 20.0, 25.0];
        (0..=10)
            .flat_map(|i| {
                let psf = camera.psf((18.0 + i as f64) * MM_PER_IN).unwrap();
                psf.mtf_x(&freqs)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let (designed, cubic) = (min_mtf("wfc-designed"), min_mtf("wfc-cubic"));
    assert!(
        designed > 1.1 * cubic,
        "designed {designed} vs cubic {cubic}"
    );
    let sag = Camera::preset("wfc-designed")
        .unwrap()
        .mask_stats()
        .unwrap()
        .pv_sag_um;
    assert!(sag <= 40.0, "{sag} µm");
    assert!(
        Camera::preset("wfc-cubic")
            .unwrap()
            .mask_stats()
            .unwrap()
            .pv_sag_um
            > 40.0
    );
}

#[test]
fn the_pupil_phase_step_bound_is_the_analytic_slope_and_refuses_an_aliased_pupil() {
    use wfiris_optics::psf::{max_phase_step_waves, pupil_samples_for};
    use wfiris_optics::PhaseTerm;
    // Defocus W020·ρ² is steepest at the rim along an axis: ∂W/∂x = 2·W020, so a step of 2·W020·2/N.
    let defocus = PupilPhase::new(vec![PhaseTerm::Defocus { w020_waves: 30.0 }]);
    let step = max_phase_step_waves(&defocus, 512);
    assert!((step - 4.0 * 30.0 / 512.0).abs() < 1e-6, "{step}");
    // A cubic a·(x³ + y³) adds 3a at x = ±1: 19.6 waves and 47 waves of defocus (12 in) need N ≥ 4·(2·47 + 58.8).
    let camera = Camera::preset("wfc-cubic").unwrap();
    let d = 12.0 * 25.4;
    let w020 = camera.w020_waves(d).unwrap();
    let needed = pupil_samples_for(&camera.pupil_phase(d).unwrap(), 512);
    let w040 = camera.w040_waves(d).unwrap();
    let analytic = 4.0 * (2.0 * w020 + 4.0 * w040 + 3.0 * 19.6);
    assert!(
        needed as f64 >= analytic - 1.0 && needed as f64 <= analytic + 3.0,
        "{needed} vs {analytic}"
    );
    let err = camera.psf(d).unwrap_err().to_string();
    assert!(
        err.starts_with("sampling.pupil_samples: 512 samples")
            && err.ends_with(&format!("use at least {needed}")),
        "{err}"
    );
    // With the samples it asks for, the PSF matches one computed with twice as many (a window twice as wide):
    // nothing wrapped around. The preset's 512, forced past the check, does not.
    let with = |n: usize| {
        let mut spec = camera.spec().clone();
        spec.sampling.pupil_samples = n;
        let c = Camera::from_spec(&spec).unwrap();
        c.psf_engine()
            .psf(&c.pupil_phase(d).unwrap())
            .mtf_x(&[5.0, 10.0, 20.0, 40.0])
    };
    let (aliased, enough, reference) = (with(512), with(needed), with(2 * needed));
    let worst = |m: &[f64]| {
        m.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    assert!(worst(&enough) < 0.005, "{enough:?} vs {reference:?}");
    assert!(worst(&aliased) > 0.01, "{aliased:?} vs {reference:?}");
    // 28 in, the paper's far end, is resolved by the preset's 512 samples.
    assert!(camera.psf(28.0 * 25.4).is_ok());
}

#[test]
fn an_astigmatic_psf_has_line_foci_w222_apart() {
    // Astigmatism W222·t² with the field along x: the meridional (x) section is in focus where its curvature
    // W020 + W222 vanishes, the sagittal (y) section at W020 = 0 (Mahajan, Optical Imaging and Aberrations I, §4.4).
    // The two line foci are W222 waves of defocus apart, Δz' = 8·N²·λ·W222 behind the lens (W020 = δz/8N²).
    let engine = engine(128);
    let w222 = 2.0;
    let field = PhaseTerm::Field {
        aberrations: wfiris_optics::seidel::FieldAberrations {
            w222_waves: w222,
            ..Default::default()
        },
        direction: (1.0, 0.0),
    };
    let freq = 0.3 / (0.78e-3 * 3.5); // 0.3 of the cut-off, lp/mm
    let scan: Vec<f64> = (0..=80).map(|i| -3.0 + 0.05 * i as f64).collect();
    let mtf = |w020: f64, direction: [f64; 2]| {
        let phase = PupilPhase::new(vec![PhaseTerm::Defocus { w020_waves: w020 }, field.clone()]);
        engine.psf(&phase).mtf_along(direction, &[freq])[0]
    };
    // The peak of each section's MTF through focus, refined by a parabola through its three best samples.
    let peak = |direction: [f64; 2]| {
        let m: Vec<f64> = scan.iter().map(|&w| mtf(w, direction)).collect();
        let i = (1..m.len() - 1)
            .max_by(|&a, &b| m[a].total_cmp(&m[b]))
            .unwrap();
        let (a, b, c) = (m[i - 1], m[i], m[i + 1]);
        scan[i] + 0.05 * 0.5 * (a - c) / (a - 2.0 * b + c)
    };
    let (tangential, sagittal) = (peak([1.0, 0.0]), peak([0.0, 1.0]));
    assert!(
        (tangential + w222).abs() < 0.02,
        "tangential focus at W020 = {tangential}"
    );
    assert!(sagittal.abs() < 0.02, "sagittal focus at W020 = {sagittal}");
    // At the sagittal focus the PSF is a line along x: the y section sharp, the x section spread.
    assert!(mtf(0.0, [0.0, 1.0]) > 3.0 * mtf(0.0, [1.0, 0.0]));
}
