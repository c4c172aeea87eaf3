//! Simulated capture: a best-focus eye image of known scale, imaged through a [`wfiris_optics::Camera`] at an object
//! distance onto its sensor.
//!
//! The chain (paper Sec. 5.D): the reference is resampled to a sub-pixel grid at the sensor by the magnification at
//! that distance ([`Scene`]); convolved by FFT with the camera's PSF at that distance, resampled to the same grid
//! ([`blur`]); integrated over each pixel's area; then Poisson shot noise from the camera's light at that distance
//! ([`Exposure`]: its illumination, lens and sensor), the full well, Gaussian read noise and an ADC
//! ([`Detector::expose`]). Everything is deterministic per seed.
//!
//! ```
//! use wfiris_capture::{blur, capture_engine, Detector, Exposure, Scene};
//! use wfiris_image::GreyImage;
//! use wfiris_optics::{units::MM_PER_IN, Camera};
//!
//! let camera = Camera::preset("traditional").unwrap();
//! let detector = Detector::default();
//! let engine = capture_engine(&camera, &detector).unwrap();
//! // A 20 mm square object, 0.1 mm per pixel, mid-grey: at 21.5 in it covers 20·m/4.65 µm ≈ 434 pixels.
//! let scene = Scene { image: GreyImage::filled(200, 200, 0.5), mm_per_px: 0.1, corneal_apex_px: None };
//! let d = 21.5 * MM_PER_IN;
//! let m = camera.magnification(d).unwrap();
//! let psf = engine.psf(&camera.pupil_phase(d).unwrap());
//! let clean = blur(&camera, &psf, &scene, d, &detector).unwrap();
//! assert_eq!(clean.width(), (20.0 * m / 4.65e-3).floor() as usize);
//! // A flat field stays flat; exposure adds shot noise around the same mean (the automatic gain puts a scene
//! // value of 1 at full scale).
//! assert!(clean.data().iter().all(|v| (v - 0.5).abs() < 1e-3));
//! let raw = detector.expose(&clean, &Exposure::of(&camera, d), 7);
//! let mean = raw.data().iter().sum::<f32>() / raw.data().len() as f32;
//! assert!((mean - 0.5).abs() < 2e-3);
//! ```

mod convolve;
pub mod edge;
pub mod field;
pub mod space_variant;

use rand::SeedableRng;
use rand_distr::{Distribution, Normal, Poisson, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use wfiris_image::GreyImage;
use wfiris_optics::{Camera, Psf, PsfEngine};

pub use convolve::{Convolver, KernelSpectrum};
pub use edge::{
    capture_edge, compare_with_model, edge_model_mtf, integrated_aperture_um, EdgeComparison,
    EdgeTarget, NYQUIST_CYCLES_PER_PX,
};
pub use field::FieldBlur;

#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum CaptureError {
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    #[error(transparent)]
    Optics(#[from] wfiris_optics::OpticsError),
}

pub type Result<T> = std::result::Result<T, CaptureError>;

/// The detector: full well, read noise, ADC. Defaults: a 4.65 µm interline CCD (Sony ICX204-class) — full well
/// 20,000 e⁻, read noise 10 e⁻, 10-bit ADC ([`wfiris_optics::spec`]'s defaults, which a camera file's `[sensor]`
/// overrides: [`Detector::for_camera`]). The light of each capture is an [`Exposure`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Detector {
    /// Full-well capacity, e⁻: a pixel holds no more.
    pub full_well_electrons: f64,
    pub read_noise_electrons: f64,
    pub adc_bits: u32,
    /// The ADC's pedestal, DN: black reads as this, and the signal spans the DNs above it.
    pub black_level_dn: u32,
    /// Sub-pixels per pixel side used for the optical convolution before integration over the pixel.
    pub subpixels: usize,
}

impl Default for Detector {
    fn default() -> Self {
        Self {
            full_well_electrons: wfiris_optics::spec::DEFAULT_FULL_WELL_E,
            read_noise_electrons: wfiris_optics::spec::DEFAULT_READ_NOISE_E,
            adc_bits: wfiris_optics::spec::DEFAULT_ADC_BITS,
            black_level_dn: 0,
            subpixels: 3,
        }
    }
}

/// The light of one capture, electrons per pixel: what a scene value of 1 gives, the dark signal over the exposure,
/// and the ADC's full scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Exposure {
    pub white_electrons: f64,
    pub dark_electrons: f64,
    pub full_scale_electrons: f64,
}

impl Exposure {
    /// `camera` imaging an eye at `distance_mm` under its `[illumination]` ([`Camera::white_electrons`], the
    /// gain of [`wfiris_optics::Photometry::adc_full_scale_e`]).
    pub fn of(camera: &Camera, distance_mm: f64) -> Self {
        let (white, p) = (camera.white_electrons(distance_mm), camera.photometry());
        Self {
            white_electrons: white,
            dark_electrons: p.dark_electrons(),
            full_scale_electrons: p.adc_full_scale_e(white),
        }
    }
}

impl Detector {
    pub fn validate(&self) -> Result<()> {
        let bad = |field, reason: String| Err(CaptureError::Invalid { field, reason });
        if !(self.full_well_electrons.is_finite() && self.full_well_electrons > 0.0) {
            return bad(
                "detector.full_well_electrons",
                format!("must be > 0, got {}", self.full_well_electrons),
            );
        }
        if !(self.read_noise_electrons.is_finite() && self.read_noise_electrons >= 0.0) {
            return bad(
                "detector.read_noise_electrons",
                format!("must be ≥ 0, got {}", self.read_noise_electrons),
            );
        }
        if !(1..=16).contains(&self.adc_bits) {
            return bad(
                "detector.adc_bits",
                format!("must be in 1..=16, got {}", self.adc_bits),
            );
        }
        if self.black_level_dn >= (1u32 << self.adc_bits) - 1 {
            return bad(
                "detector.black_level_dn",
                format!(
                    "must be below the {}-bit ADC's white, got {}",
                    self.adc_bits, self.black_level_dn
                ),
            );
        }
        if !(1..=8).contains(&self.subpixels) {
            return bad(
                "detector.subpixels",
                format!("must be in 1..=8, got {}", self.subpixels),
            );
        }
        Ok(())
    }

    /// This detector with `camera`'s sensor: its full well, read noise, ADC bits and black level (the camera
    /// file's `[sensor]`).
    pub fn for_camera(&self, camera: &wfiris_optics::Camera) -> Self {
        let s = camera.sensor();
        let p = camera.photometry();
        Self {
            full_well_electrons: p.full_well_e,
            read_noise_electrons: p.read_noise_e,
            adc_bits: s.adc_bits,
            black_level_dn: s.black_level_dn,
            ..self.clone()
        }
    }

    /// The DNs the signal spans: white minus the pedestal.
    fn signal_levels(&self) -> f64 {
        ((1u64 << self.adc_bits) - 1 - self.black_level_dn as u64) as f64
    }

    /// Noise-free signal (scene values, white = 1) → electrons (white × value + dark) → shot noise → the full well
    /// → read noise → gain and ADC (above the pedestal) → [0, 1] (DN / levels, as the frame file holds it;
    /// [`wfiris_image::frame::subtract_black_level`] takes the pedestal off).
    pub fn expose(&self, signal: &GreyImage, light: &Exposure, seed: u64) -> GreyImage {
        let mut rng = Pcg64::seed_from_u64(seed);
        let read = Normal::new(0.0, self.read_noise_electrons.max(0.0)).expect("finite");
        let levels = ((1u64 << self.adc_bits) - 1) as f64;
        let (black, span) = (self.black_level_dn as f64, self.signal_levels());
        let full_scale = light.full_scale_electrons.max(f64::MIN_POSITIVE);
        let data = signal
            .data()
            .iter()
            .map(|&v| {
                let mean = v.max(0.0) as f64 * light.white_electrons + light.dark_electrons;
                let collected = shot_noise(mean, &mut rng).min(self.full_well_electrons);
                let e = collected + read.sample(&mut rng);
                let dn = black + (e / full_scale * span).round().clamp(0.0, span);
                (dn / levels) as f32
            })
            .collect();
        GreyImage::new(signal.width(), signal.height(), data).expect("same size")
    }

    /// Standard deviation of the noise at a mean scene value `v`, in units of the scene's white (so that it sits
    /// beside a texture spectrum of scene values, for filter design): √(v·W + dark + read² + q²/12) / W, W the white
    /// electrons and q the electrons per DN.
    pub fn noise_sigma(&self, v: f64, light: &Exposure) -> f64 {
        let e = v * light.white_electrons + light.dark_electrons;
        let q = light.full_scale_electrons / self.signal_levels();
        (e + self.read_noise_electrons.powi(2) + q * q / 12.0).sqrt() / light.white_electrons
    }
}

/// Mean electron count above which shot noise is drawn from the normal approximation N(λ, λ) of the Poisson law
/// (skewness 1/√λ ≤ 0.03; the exact sampler costs several transcendental calls per pixel).
pub const SHOT_NOISE_NORMAL_ABOVE_E: f64 = 1000.0;

/// One Poisson draw with mean `mean_e` electrons (normal approximation above [`SHOT_NOISE_NORMAL_ABOVE_E`]).
pub fn shot_noise(mean_e: f64, rng: &mut Pcg64) -> f64 {
    if mean_e <= 0.0 {
        return 0.0;
    }
    if mean_e > SHOT_NOISE_NORMAL_ABOVE_E {
        let z: f64 = StandardNormal.sample(rng);
        return (mean_e + z * mean_e.sqrt()).round();
    }
    Poisson::new(mean_e)
        .map(|p| p.sample(rng))
        .unwrap_or(mean_e)
}

/// A best-focus reference image of an eye and its scale at the object.
#[derive(Debug, Clone)]
pub struct Scene {
    pub image: GreyImage,
    /// Object size of one reference pixel, mm.
    pub mm_per_px: f64,
    /// Where the corneal apex is as the camera sees it, reference px (the pupil's centre for an eye looking at the
    /// lens): the camera's illuminator is reflected there at its true radiance ([`corneal_reflection`]); `None` for a
    /// scene without an eye, or whose reflection is in its image already.
    pub corneal_apex_px: Option<(f64, f64)>,
}

impl Scene {
    /// Scale from the iris: `iris_diameter_px` measured in the image spans `iris_diameter_mm` (≈ 11 mm in people).
    pub fn from_iris(
        image: GreyImage,
        iris_diameter_px: f64,
        iris_diameter_mm: f64,
    ) -> Result<Self> {
        if !(iris_diameter_px > 0.0
            && iris_diameter_mm > 0.0
            && iris_diameter_px.is_finite()
            && iris_diameter_mm.is_finite())
        {
            return Err(CaptureError::Invalid {
                field: "scene",
                reason: "iris diameter must be > 0".into(),
            });
        }
        Ok(Self {
            image,
            mm_per_px: iris_diameter_mm / iris_diameter_px,
            corneal_apex_px: None,
        })
    }

    /// This scene with its corneal apex at (`x_px`, `y_px`) of the reference image.
    pub fn with_corneal_apex(self, x_px: f64, y_px: f64) -> Self {
        Self {
            corneal_apex_px: Some((x_px, y_px)),
            ..self
        }
    }
}

/// The corneal reflection of the camera's illuminator in a capture at `distance_mm`, in the sub-pixel grid of
/// spacing `q_um` at the sensor (magnification `m`): its centre (grid px, from the corneal apex at `apex_grid` and
/// the reflection's offset towards the source, +x), its diameter (grid px) and its flux (grid value × grid px: a
/// scene white's value over the area that reflects as much, [`wfiris_optics::photometry::Photometry::glint_white_mm2`]).
pub fn corneal_reflection(
    camera: &Camera,
    distance_mm: f64,
    apex_grid: (f64, f64),
    m: f64,
    q_um: f64,
) -> Option<((f64, f64), f64, f64)> {
    let p = camera.photometry();
    if p.cornea_reflectance <= 0.0 {
        return None;
    }
    let grid_mm = q_um * 1e-3 / m;
    let centre = (
        apex_grid.0 + p.glint_offset_mm(distance_mm) / grid_mm,
        apex_grid.1,
    );
    Some((
        centre,
        p.glint_diameter_mm(distance_mm) / grid_mm,
        p.glint_white_mm2() / (grid_mm * grid_mm),
    ))
}

/// Splats a uniform disc of `flux` centred at `centre` with `diameter` (grid px) onto grid cells: area weights from
/// 8 × 8 samples per cell; a disc too small to hold a sample goes to the four cells around its centre (bilinear).
/// Returns (cell x, cell y, flux) for the cells inside a `gw` × `gh` grid.
fn splat_disc(
    centre: (f64, f64),
    diameter: f64,
    flux: f64,
    gw: usize,
    gh: usize,
) -> Vec<(usize, usize, f64)> {
    const SS: usize = 8;
    let r = diameter / 2.0;
    let (x0, x1) = ((centre.0 - r).floor() as i64, (centre.0 + r).ceil() as i64);
    let (y0, y1) = ((centre.1 - r).floor() as i64, (centre.1 + r).ceil() as i64);
    let mut cells = Vec::new();
    let mut total = 0usize;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let mut inside = 0usize;
            for j in 0..SS {
                for i in 0..SS {
                    // Cell (x, y) covers [x − ½, x + ½): grid values sit at cell centres.
                    let sx = x as f64 - 0.5 + (i as f64 + 0.5) / SS as f64;
                    let sy = y as f64 - 0.5 + (j as f64 + 0.5) / SS as f64;
                    if (sx - centre.0).powi(2) + (sy - centre.1).powi(2) <= r * r {
                        inside += 1;
                    }
                }
            }
            if inside > 0 {
                cells.push((x, y, inside as f64));
                total += inside;
            }
        }
    }
    let cells: Vec<(i64, i64, f64)> = if total == 0 {
        let (fx, fy) = (centre.0 - centre.0.floor(), centre.1 - centre.1.floor());
        let (x, y) = (centre.0.floor() as i64, centre.1.floor() as i64);
        vec![
            (x, y, (1.0 - fx) * (1.0 - fy) * flux),
            (x + 1, y, fx * (1.0 - fy) * flux),
            (x, y + 1, (1.0 - fx) * fy * flux),
            (x + 1, y + 1, fx * fy * flux),
        ]
    } else {
        cells
            .into_iter()
            .map(|(x, y, w)| (x, y, w / total as f64 * flux))
            .collect()
    };
    cells
        .into_iter()
        .filter(|&(x, y, f)| f > 0.0 && x >= 0 && y >= 0 && (x as usize) < gw && (y as usize) < gh)
        .map(|(x, y, f)| (x as usize, y as usize, f))
        .collect()
}

/// Adds the blurred corneal reflection to a blurred sub-pixel image (`gw` wide): each splatted cell's flux times
/// the `n` × `n` kernel centred on it — the convolution of the reflection alone, summed directly rather than by
/// FFT, so that its ~10⁵ : 1 contrast leaves no round-off haze over the frame.
fn add_reflection(
    blurred: &mut [f32],
    gw: usize,
    cells: &[(usize, usize, f64)],
    n: usize,
    kernel: &[f32],
) {
    let gh = blurred.len() / gw;
    let half = (n / 2) as i64;
    for &(cx, cy, flux) in cells {
        for ky in 0..n {
            let y = cy as i64 + ky as i64 - half;
            if y < 0 || y >= gh as i64 {
                continue;
            }
            let row = &mut blurred[y as usize * gw..(y as usize + 1) * gw];
            for kx in 0..n {
                let x = cx as i64 + kx as i64 - half;
                if x < 0 || x >= gw as i64 {
                    continue;
                }
                row[x as usize] += (flux * kernel[ky * n + kx] as f64) as f32;
            }
        }
    }
}

/// Share of the PSF's energy the convolution kernel keeps: the central square outside which each marginal holds at
/// most 0.5 % (diffraction's far wings, a faint near-uniform veil); the kernel is renormalised to unit sum, so the
/// MTF changes by at most 2 % — much less at the iris code's frequencies.
pub const KERNEL_ENERGY_KEPT: f64 = 0.99;

/// The PSF resampled onto a grid of spacing `spacing_um` (energy-conserving bilinear splatting), cropped to the
/// square holding [`KERNEL_ENERGY_KEPT`] of its energy; the chief ray stays at the returned array's centre.
pub fn resample_psf(psf: &Psf, spacing_um: f64) -> (usize, Vec<f32>) {
    let window = psf.energy_window(KERNEL_ENERGY_KEPT);
    let src = psf.crop(window);
    let ratio = src.dx_um() / spacing_um;
    let half = ((src.size() / 2) as f64 * ratio).ceil() as usize + 1;
    let n = 2 * half + 1;
    let mut out = vec![0.0f32; n * n];
    let c_src = (src.size() / 2) as f64;
    for iy in 0..src.size() {
        let y = (iy as f64 - c_src) * ratio + half as f64;
        let (y0, fy) = (y.floor() as usize, (y - y.floor()) as f32);
        for ix in 0..src.size() {
            let v = src.data()[iy * src.size() + ix];
            if v == 0.0 {
                continue;
            }
            let x = (ix as f64 - c_src) * ratio + half as f64;
            let (x0, fx) = (x.floor() as usize, (x - x.floor()) as f32);
            if x0 + 1 >= n || y0 + 1 >= n {
                continue;
            }
            out[y0 * n + x0] += v * (1.0 - fx) * (1.0 - fy);
            out[y0 * n + x0 + 1] += v * fx * (1.0 - fy);
            out[(y0 + 1) * n + x0] += v * (1.0 - fx) * fy;
            out[(y0 + 1) * n + x0 + 1] += v * fx * fy;
        }
    }
    let total: f32 = out.iter().sum();
    if total > 0.0 {
        out.iter_mut().for_each(|v| *v /= total);
    }
    (n, out)
}

/// A PSF engine whose samples fall on the capture's sub-pixel grid (pitch / subpixels), so that the PSF needs no
/// resampling: the FFT size M is the fast size (2^a·3^b) nearest N·Q, Q = λ·N_w·k/pitch (N_w the working
/// F-number), and the pupil samples N' ≈ M/Q (within 10 % of the camera's N), so that λ·N_w·N'/M = pitch/k to 1/N'.
pub fn capture_engine(camera: &Camera, detector: &Detector) -> Result<PsfEngine> {
    capture_engine_with(camera, detector, camera.spec().sampling.pupil_samples)
}

/// [`capture_engine`] with enough pupil samples for every distance of `distances_mm`: the camera's, or more where
/// its phase would alias (a wide sweep's defocus plus the mask's slope; [`wfiris_optics::psf::pupil_samples_for`]).
pub fn capture_engine_over(
    camera: &Camera,
    detector: &Detector,
    distances_mm: &[f64],
) -> Result<PsfEngine> {
    let phases = distances_mm
        .iter()
        .map(|&d| camera.pupil_phase(d))
        .collect::<wfiris_optics::Result<Vec<_>>>()?;
    capture_engine_for(camera, detector, &phases)
}

/// [`capture_engine_over`] for any pupil phases of `camera` (those at points off the axis too, where its file models
/// field aberrations: [`Camera::pupil_phase_at`]): enough pupil samples that none of them aliases.
pub fn capture_engine_for(
    camera: &Camera,
    detector: &Detector,
    phases: &[wfiris_optics::PupilPhase],
) -> Result<PsfEngine> {
    // The fewest pupil samples at which no phase aliases.
    let mut need = 0;
    for phase in phases {
        need = need.max(wfiris_optics::psf::pupil_samples_for(phase, 2));
    }
    let mut n = camera.spec().sampling.pupil_samples.max(need);
    // The engine's own pupil samples land within 10 % of the N asked for: ask for 10 % more than the phase needs.
    if n > camera.spec().sampling.pupil_samples {
        n = (n as f64 * 1.1).ceil() as usize & !1;
    }
    let mut engine = capture_engine_with(camera, detector, n)?;
    // The camera's own sampling can also land below the need (wfc-designed at 12 in: 512 asked, 502 given, 510
    // needed): ask for 5 % more until the engine's samples cover the phase.
    for _ in 0..16 {
        if engine.pupil_samples() >= need {
            break;
        }
        n = ((n as f64 * 1.05).ceil() as usize + 1) & !1;
        engine = capture_engine_with(camera, detector, n)?;
    }
    Ok(engine)
}

fn capture_engine_with(camera: &Camera, detector: &Detector, n: usize) -> Result<PsfEngine> {
    detector.validate()?;
    let q_um = camera.sensor().pitch_um / detector.subpixels as f64;
    let lambda_fno_um = camera.wavelength_nm() * 1e-3 * camera.working_f_number();
    let q = (lambda_fno_um / q_um).max(1.0);
    let target = n as f64 * q;
    let m = [
        convolve::good_size((target * 0.9) as usize),
        convolve::good_size(target as usize),
    ]
    .into_iter()
    .filter(|&m| m % 2 == 0)
    .min_by(|a, b| {
        (*a as f64 - target)
            .abs()
            .total_cmp(&(*b as f64 - target).abs())
    })
    .unwrap_or((target.round() as usize + 1) & !1);
    let n2 = (((m as f64 / q) / 2.0).round() as usize * 2).max(16);
    PsfEngine::new(
        n2,
        m as f64 / n2 as f64,
        camera.wavelength_nm() * 1e-3,
        camera.working_f_number(),
    )
    .map_err(|e| CaptureError::Invalid {
        field: "camera",
        reason: format!(
            "{}: its PSF (λ·N_w = {lambda_fno_um:.3} µm) cannot be sampled at the detector's sub-pixels \
             ({q_um:.3} µm) with {n} pupil samples ({e})",
            camera.name()
        ),
    })
}

/// The noise-free sensor image of `scene` at `distance_mm` through `camera` with `psf` (the camera's PSF at that
/// distance, ideally from [`capture_engine`]): resampled by the magnification, convolved, integrated over the
/// pixels. Values: white object = 1.
pub fn blur(
    camera: &Camera,
    psf: &Psf,
    scene: &Scene,
    distance_mm: f64,
    detector: &Detector,
) -> Result<GreyImage> {
    let mut out = blur_all(
        camera,
        psf,
        std::slice::from_ref(scene),
        distance_mm,
        detector,
    )?;
    Ok(out.remove(0))
}

/// [`blur`] for several scenes at one distance; scenes whose sensor images have the same size share one kernel
/// spectrum.
pub fn blur_all(
    camera: &Camera,
    psf: &Psf,
    scenes: &[Scene],
    distance_mm: f64,
    detector: &Detector,
) -> Result<Vec<GreyImage>> {
    detector.validate()?;
    let m = camera.magnification(distance_mm)?;
    let k = detector.subpixels;
    let q_um = camera.sensor().pitch_um / k as f64;
    let (n, kernel) = if (psf.dx_um() / q_um - 1.0).abs() < 5e-3 {
        let c = psf.crop(psf.energy_window(KERNEL_ENERGY_KEPT));
        let total: f32 = c.data().iter().sum();
        (c.size(), c.data().iter().map(|v| v / total).collect())
    } else {
        resample_psf(psf, q_um)
    };
    let mut plans: Vec<((usize, usize), Convolver, KernelSpectrum)> = Vec::new();
    let mut out = Vec::with_capacity(scenes.len());
    for scene in scenes {
        let (sw, sh, grid) = subpixel_grid(camera, scene, m, k);
        let (gw, gh) = (sw * k, sh * k);
        if !plans.iter().any(|p| p.0 == (gw, gh)) {
            let conv = Convolver::new(gw, gh, n);
            let spectrum = conv.spectrum(&kernel);
            plans.push(((gw, gh), conv, spectrum));
        }
        let (_, conv, spectrum) = plans.iter().find(|p| p.0 == (gw, gh)).expect("just added");
        let mut blurred = conv.convolve_with(&grid, spectrum);
        if let Some((ax, ay)) = scene.corneal_apex_px {
            // Reference px → grid px: a grid value at cell g samples the reference at (g + ½)·step − ½.
            let step = q_um / (scene.mm_per_px * 1e3 * m);
            let apex = ((ax + 0.5) / step - 0.5, (ay + 0.5) / step - 0.5);
            if let Some((centre, diameter, flux)) =
                corneal_reflection(camera, distance_mm, apex, m, q_um)
            {
                let cells = splat_disc(centre, diameter, flux, gw, gh);
                add_reflection(&mut blurred, gw, &cells, n, &kernel);
            }
        }
        out.push(integrate_pixels(camera, &blurred, sw, sh, k));
    }
    Ok(out)
}

/// The scene resampled to the sub-pixel grid at the sensor (pitch / `k`) for magnification `m`: the sensor size it
/// covers in pixels and the grid (bilinear; a box pre-filter first when the grid is coarser than the reference).
fn subpixel_grid(camera: &Camera, scene: &Scene, m: f64, k: usize) -> (usize, usize, Vec<f32>) {
    let pitch_um = camera.sensor().pitch_um;
    let q_um = pitch_um / k as f64;
    // Reference pixel at the sensor, µm; sensor pixels the reference covers.
    let ref_um = scene.mm_per_px * 1e3 * m;
    let sw = ((scene.image.width() as f64 * ref_um / pitch_um).floor() as usize)
        .clamp(1, camera.sensor().width_px as usize);
    let sh = ((scene.image.height() as f64 * ref_um / pitch_um).floor() as usize)
        .clamp(1, camera.sensor().height_px as usize);
    let (gw, gh) = (sw * k, sh * k);
    let step = q_um / ref_um;
    let pre = step.floor() as usize;
    let reference = if pre >= 2 {
        scene.image.downscaled(pre)
    } else {
        scene.image.clone()
    };
    let scale = if pre >= 2 { pre as f64 } else { 1.0 };
    let mut grid = vec![0.0f32; gw * gh];
    let mean = reference.data().iter().sum::<f32>() / reference.data().len() as f32;
    for gy in 0..gh {
        let y = ((gy as f64 + 0.5) * step / scale - 0.5) as f32;
        for gx in 0..gw {
            let x = ((gx as f64 + 0.5) * step / scale - 0.5) as f32;
            grid[gy * gw + gx] = reference.sample(x, y).unwrap_or(mean);
        }
    }
    (sw, sh, grid)
}

/// Integrates the sub-pixel image over each pixel (100 % fill factor: all k×k sub-pixels; less: the central ones).
fn integrate_pixels(camera: &Camera, blurred: &[f32], sw: usize, sh: usize, k: usize) -> GreyImage {
    let gw = sw * k;
    let active = edge::active_subpixels(camera, k);
    let off = (k - active) / 2;
    let inv = 1.0 / (active * active) as f32;
    let mut out = vec![0.0f32; sw * sh];
    for y in 0..sh {
        for x in 0..sw {
            let mut acc = 0.0;
            for dy in 0..active {
                let row = &blurred[(y * k + off + dy) * gw + x * k + off..][..active];
                acc += row.iter().sum::<f32>();
            }
            out[y * sw + x] = acc * inv;
        }
    }
    GreyImage::new(sw, sh, out).expect("sizes match")
}
