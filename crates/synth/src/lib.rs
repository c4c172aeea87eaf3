//! Synthetic near-infrared eye images with known geometry.
//!
//! An [`EyeIdentity`] (a person and a side) owns an iris texture, defined on the rubber-sheet coordinates (θ, ρ)
//! so that it stretches with the pupil: a stroma field whose power spectrum is the one measured on CASIA-IrisV1
//! ([`STROMA`]), with crypts, furrows and a collarette on it; left and right eyes of one person are independent.
//! [`render`] draws one capture of an eye — pupil dilation with the iris's non-linear deformation, rotation,
//! position, gaze, eyelids, lashes, illumination, a specular spot, a share of the stroma's appearance renewed, sensor
//! noise ([`CaptureVariation`]) — and returns it with its [`GroundTruth`]. The texture's spectrum and the variation
//! are calibrated so that `wfiris evaluate` scores these eyes as it scores CASIA-IrisV1 (genuine mean, d′; a test in
//! `crates/experiment/tests/synthetic_eyes.rs`). Everything is deterministic in (seed, identity, side, image index).
//! [`periocular`] sets both eyes of a [`periocular::Face`] into skin, with brows and nostrils, anywhere in a frame
//! larger than an eye: the scene the whole-frame eye search is tested on.
//!
//! ```
//! use wfiris_synth::{render, EyeIdentity, SceneConfig, Side};
//! let scene = SceneConfig::default();
//! let eye = EyeIdentity::new(scene.seed, 7, Side::Right);
//! let (img, truth) = render(&eye, 1, &scene);
//! assert_eq!((img.width(), img.height()), (scene.width, scene.height));
//! // The pupil is dark and the iris around it brighter, where the ground truth says.
//! let at = |x: f32, y: f32| img.sample(x, y).unwrap();
//! let (p, l) = (truth.pupil, truth.limbus);
//! assert!(at(p.x, p.y) < 0.2);
//! assert!(at(p.x + 0.5 * (p.r + l.r), p.y) > at(p.x, p.y) + 0.15);
//! // Deterministic: the same seed, eye and image index give the same pixels.
//! assert_eq!(render(&EyeIdentity::new(scene.seed, 7, Side::Right), 1, &scene).0, img);
//! ```

pub mod periocular;

use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use serde::Serialize;
use wfiris_image::{Circle, Eyelid, GreyImage};

/// Which eye.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub fn letter(self) -> char {
        match self {
            Side::Left => 'L',
            Side::Right => 'R',
        }
    }
}

/// Scene settings shared by every image.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    pub width: usize,
    pub height: usize,
    /// Image scale at the eye, pixels per mm (≈ 18 gives CASIA-like 100 px iris radii).
    pub px_per_mm: f64,
    /// Standard deviation of additive sensor noise, in units of full scale.
    pub noise_sigma: f64,
    /// How each capture of an eye differs from the others ([`CAPTURE_VARIATION`] by default).
    pub variation: CaptureVariation,
    pub seed: u64,
    /// Draw the illuminator's specular spot into the image, clipped at 0.97 of white (as an 8-bit camera records
    /// it). Off for scenes a simulated camera images, which add the corneal reflection at its true radiance and blur
    /// it before the sensor clips (`wfiris_capture::Scene::corneal_apex_px`).
    pub specular_spot: bool,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            width: 320,
            height: 280,
            px_per_mm: 18.0,
            noise_sigma: 0.012,
            variation: CAPTURE_VARIATION,
            seed: 2005,
            specular_spot: true,
        }
    }
}

/// A blob of the iris texture, in (θ in radians, ρ in 0..1).
#[derive(Debug, Clone, Copy)]
struct Blob {
    theta: f64,
    rho: f64,
    sigma_theta: f64,
    sigma_rho: f64,
    amplitude: f64,
}

/// One eye of one person: its iris and its anatomy.
#[derive(Debug, Clone)]
pub struct EyeIdentity {
    pub person: u32,
    pub side: Side,
    /// Limbus radius, mm.
    pub iris_radius_mm: f64,
    pub iris_level: f64,
    /// The stroma field, standard deviation 1, on a (θ, ρ) grid: `TEX_A` × `TEX_R`.
    stroma: Vec<f32>,
    /// The whole texture on the same grid: the features (crypts, furrows, collarette, the radial trend) plus
    /// [`STROMA`]`.contrast` × the stroma.
    texture: Vec<f32>,
}

const TEX_A: usize = 1024;
const TEX_R: usize = 96;

/// The iris stroma's power spectrum in the object plane, S(u) ∝ (1 + (u/u_c)²)^−p with u in cycles/mm: the fit to
/// CASIA-IrisV1 by the `texture_spectrum` example (u_c = 0.058 cycles per sensor pixel of `traditional` at focus,
/// 46.1 µm at the eye, i.e. 1.26 cycles/mm; p = 1.50; docs/simulation.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureSpectrum {
    /// u_c, cycles/mm at the eye.
    pub corner_cycles_per_mm: f64,
    /// p.
    pub exponent: f64,
    /// The texture's standard deviation, full scale (the stroma field; crypts, furrows and the collarette add to it).
    pub contrast: f64,
    /// How much longer the stroma's features are along ρ than along θ (radial fibres): radial frequencies are
    /// scaled by this before the spectrum is applied.
    pub radial_elongation: f64,
}

/// The calibrated stroma: the spectrum's shape from CASIA-IrisV1, its contrast chosen so that the synthetic
/// spectrum's level matches CASIA's too (docs/simulation.md, "Synthetic eyes calibrated against CASIA-IrisV1").
pub const STROMA: TextureSpectrum = TextureSpectrum {
    corner_cycles_per_mm: 1.26,
    exponent: 1.35,
    contrast: 0.03,
    radial_elongation: 1.5,
};

/// How an iris's appearance changes between captures, beyond geometry and noise: the fraction κ of the stroma's
/// variance that is new in each capture (the 3-D relief lit from a different angle, a different accommodation of the
/// stroma; drawn per capture uniformly in this range) and the non-linear part of its deformation with pupil
/// dilation (the iris does not stretch as a rubber sheet: Wyatt, Vision Res. 40:2167, 2000; Clark et al., Proc.
/// BTAS 2013). Calibrated so that genuine scores match CASIA-IrisV1's (docs/simulation.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaptureVariation {
    /// κ² = this.0 · u^this.1 with u uniform in [0, 1): the share of the stroma's variance renewed per capture
    /// (most captures renew little, a few much, as in a real database's spread of genuine scores).
    pub renewed_variance: (f64, f64),
    /// Radial displacement in the normalised iris, ρ units, per unit of pupil-to-iris ratio away from
    /// [`PUPIL_RATIO_REFERENCE`], at mid-iris (ρ = 0.5), with the profile 4ρ(1 − ρ).
    pub nonlinear_dilation: f64,
    /// Off-axis gaze, degrees: drawn uniformly in 0 ..= this, in a uniform direction.
    pub max_gaze_deg: f64,
    /// Illumination: gain drawn in 1 ± this, and a linear gradient of up to this across the image.
    pub illumination: f64,
}

/// The calibrated between-capture variation.
pub const CAPTURE_VARIATION: CaptureVariation = CaptureVariation {
    renewed_variance: (0.65, 3.0),
    nonlinear_dilation: 0.25,
    max_gaze_deg: 4.0,
    illumination: 0.08,
};

/// The pupil-to-iris radius ratio at which the rendered iris is its identity's texture undeformed.
pub const PUPIL_RATIO_REFERENCE: f64 = 0.41;

/// Adults' horizontal visible iris diameter, mean and standard deviation, mm: 11.71 ± 0.42 (Rüfer, Schröder & Erb,
/// Cornea 24:259, 2005; domain notes).
pub const HUMAN_IRIS_DIAMETER_MM: (f64, f64) = (11.71, 0.42);

/// The iris diameter at quantile `u` of [`HUMAN_IRIS_DIAMETER_MM`] taken as normal, truncated to its central 99 %
/// (10.63–12.79 mm), mm.
pub fn human_iris_diameter_mm(u: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    let (mean, sd) = HUMAN_IRIS_DIAMETER_MM;
    Normal::new(mean, sd)
        .expect("finite, positive sd")
        .inverse_cdf(u.clamp(0.005, 0.995))
}

fn rng_for(seed: u64, person: u32, side: Side, stream: u64) -> Pcg64 {
    let s = seed
        ^ (person as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ ((side.letter() as u64) << 48)
        ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03);
    Pcg64::seed_from_u64(s)
}

/// A stroma field on the (θ, ρ) grid with the spectrum of [`STROMA`] at an iris of `iris_radius_mm` whose pupil
/// is at [`PUPIL_RATIO_REFERENCE`] (the grid's spacing measured at mid-iris), standard deviation 1: white noise
/// shaped by √S. The grid is periodic in θ; ρ is drawn over twice its span and cut, so that ρ = 0 and 1 are not
/// made alike.
fn stroma_field(rng: &mut Pcg64, iris_radius_mm: f64) -> Vec<f64> {
    let rows = 2 * TEX_R;
    let white: Vec<f64> = (0..TEX_A * rows)
        .map(|_| rng.sample::<f64, _>(rand_distr::StandardNormal))
        .collect();
    let mid_radius_mm = 0.5 * (1.0 + PUPIL_RATIO_REFERENCE) * iris_radius_mm;
    let dtheta_mm = std::f64::consts::TAU * mid_radius_mm / TEX_A as f64;
    let drho_mm = (1.0 - PUPIL_RATIO_REFERENCE) * iris_radius_mm / (TEX_R - 1) as f64;
    let s = STROMA;
    let field = wfiris_image::shape_spectrum(&white, TEX_A, rows, &|fx, fy| {
        let (ut, ur) = (fx / dtheta_mm, s.radial_elongation * fy / drho_mm);
        (1.0 + (ut * ut + ur * ur) / (s.corner_cycles_per_mm * s.corner_cycles_per_mm))
            .powf(-0.5 * s.exponent)
    });
    let mut cut = field[..TEX_A * TEX_R].to_vec();
    let n = cut.len() as f64;
    let mean = cut.iter().sum::<f64>() / n;
    let sd = (cut.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    cut.iter_mut()
        .for_each(|v| *v = (*v - mean) / sd.max(1e-12));
    cut
}

impl EyeIdentity {
    /// The iris diameter of this eye, mm, without making its texture: the first draw of its stream.
    pub fn diameter_mm(seed: u64, person: u32, side: Side) -> f64 {
        human_iris_diameter_mm(rng_for(seed, person, side, 0).gen_range(0.0..1.0))
    }

    pub fn new(seed: u64, person: u32, side: Side) -> Self {
        let mut rng = rng_for(seed, person, side, 0);
        let iris_radius_mm = human_iris_diameter_mm(rng.gen_range(0.0..1.0)) / 2.0;
        let iris_level = rng.gen_range(0.38..0.52);
        let mut blobs = Vec::new();
        // Crypts: dark, compact.
        for _ in 0..40 {
            blobs.push(Blob {
                theta: rng.gen_range(0.0..std::f64::consts::TAU),
                rho: rng.gen_range(0.1..0.7),
                sigma_theta: rng.gen_range(0.02..0.06),
                sigma_rho: rng.gen_range(0.03..0.08),
                amplitude: rng.gen_range(-0.03..-0.01),
            });
        }
        // Concentric furrows: thin in ρ, wide in θ.
        for _ in 0..25 {
            blobs.push(Blob {
                theta: rng.gen_range(0.0..std::f64::consts::TAU),
                rho: rng.gen_range(0.45..0.95),
                sigma_theta: rng.gen_range(0.2..0.8),
                sigma_rho: rng.gen_range(0.01..0.025),
                amplitude: rng.gen_range(-0.03..-0.01),
            });
        }
        let collarette_rho = rng.gen_range(0.25..0.4);
        let stroma: Vec<f32> = stroma_field(&mut rng, iris_radius_mm)
            .into_iter()
            .map(|v| v as f32)
            .collect();
        let mut texture = bake(&blobs, collarette_rho);
        let c = STROMA.contrast as f32;
        texture
            .iter_mut()
            .zip(&stroma)
            .for_each(|(t, s)| *t += c * s);
        Self {
            person,
            side,
            iris_radius_mm,
            iris_level,
            stroma,
            texture,
        }
    }

    /// Texture value at (θ, ρ), bilinear, periodic in θ.
    pub fn texture_at(&self, theta: f64, rho: f64) -> f64 {
        self.iris_level + grid_at(&self.texture, theta, rho)
    }

    /// This eye's texture as it appears in one capture: a share κ² of the stroma's variance renewed (κ² and the
    /// new stroma drawn from `rng`), the rest kept.
    fn texture_for_capture(&self, rng: &mut Pcg64, variation: &CaptureVariation) -> Vec<f32> {
        let (scale, power) = variation.renewed_variance;
        let k2 = (scale * rng.gen_range(0.0f64..1.0).powf(power)).clamp(0.0, 1.0);
        if k2 <= 0.0 {
            return self.texture.clone();
        }
        let fresh = stroma_field(rng, self.iris_radius_mm);
        // stroma' = √(1−κ²)·stroma + κ·fresh keeps the stroma's variance; the features are kept as they are.
        let c = STROMA.contrast;
        let (keep, new) = (
            (c * ((1.0 - k2).sqrt() - 1.0)) as f32,
            (c * k2.sqrt()) as f32,
        );
        self.texture
            .iter()
            .zip(&self.stroma)
            .zip(&fresh)
            .map(|((&t, &s), &f)| t + keep * s + new * f as f32)
            .collect()
    }
}
/// The features on the (θ, ρ) grid: the blobs' sum, a collarette ring at `collarette_rho`, and a pupillary zone a
/// little brighter than the periphery.
fn bake(blobs: &[Blob], collarette_rho: f64) -> Vec<f32> {
    let mut tex = vec![0.0f32; TEX_A * TEX_R];
    for b in blobs {
        let ja = (3.0 * b.sigma_theta / std::f64::consts::TAU * TEX_A as f64).ceil() as isize;
        let jr = (3.0 * b.sigma_rho * (TEX_R - 1) as f64).ceil() as isize;
        let ca = (b.theta / std::f64::consts::TAU * TEX_A as f64) as isize;
        let cr = (b.rho * (TEX_R - 1) as f64) as isize;
        for dr in -jr..=jr {
            let ir = cr + dr;
            if ir < 0 || ir >= TEX_R as isize {
                continue;
            }
            let rho = ir as f64 / (TEX_R - 1) as f64;
            let er = ((rho - b.rho) / b.sigma_rho).powi(2);
            for da in -ja..=ja {
                let ia = (ca + da).rem_euclid(TEX_A as isize) as usize;
                let mut dt = ia as f64 / TEX_A as f64 * std::f64::consts::TAU - b.theta;
                dt = (dt + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
                let e = er + (dt / b.sigma_theta).powi(2);
                tex[ir as usize * TEX_A + ia] += (b.amplitude * (-0.5 * e).exp()) as f32;
            }
        }
    }
    for ir in 0..TEX_R {
        let rho = ir as f64 / (TEX_R - 1) as f64;
        let ring = 0.03 * (-((rho - collarette_rho) / 0.03).powi(2)).exp() + 0.02 * (0.5 - rho);
        for ia in 0..TEX_A {
            tex[ir * TEX_A + ia] += ring as f32;
        }
    }
    tex
}

/// A (θ, ρ) grid's value at (θ, ρ), bilinear, periodic in θ, ρ clamped to [0, 1].
fn grid_at(grid: &[f32], theta: f64, rho: f64) -> f64 {
    let a = theta.rem_euclid(std::f64::consts::TAU) / std::f64::consts::TAU * TEX_A as f64;
    let r = rho.clamp(0.0, 1.0) * (TEX_R - 1) as f64;
    let (a0, r0) = (
        a.floor() as usize % TEX_A,
        (r.floor() as usize).min(TEX_R - 2),
    );
    let (fa, fr) = (a - a.floor(), r - r0 as f64);
    let a1 = (a0 + 1) % TEX_A;
    let t = |ia: usize, ir: usize| grid[ir * TEX_A + ia] as f64;
    let top = t(a0, r0) * (1.0 - fa) + t(a1, r0) * fa;
    let bottom = t(a0, r0 + 1) * (1.0 - fa) + t(a1, r0 + 1) * fa;
    top * (1.0 - fr) + bottom * fr
}

/// The geometry of one rendered image.
#[derive(Debug, Clone, Serialize)]
pub struct GroundTruth {
    pub person: u32,
    pub side: Side,
    pub image: u32,
    pub pupil: Circle,
    pub limbus: Circle,
    pub upper_lid: Eyelid,
    pub lower_lid: Eyelid,
    pub rotation_deg: f64,
    pub px_per_mm: f64,
    pub iris_diameter_mm: f64,
}

fn smoothstep(edge: f64, x: f64, width: f64) -> f64 {
    // 0 well below `edge`, 1 well above, linear over `width` (anti-aliasing).
    ((x - edge) / width + 0.5).clamp(0.0, 1.0)
}

/// Renders capture number `image` of `eye`.
pub fn render(eye: &EyeIdentity, image: u32, scene: &SceneConfig) -> (GreyImage, GroundTruth) {
    render_window(eye, image, scene, None)
}

/// A window of an eye image, px relative to the limbus centre: `x` from `dx.0` to `dx.1`, `y` from `dy.0` to
/// `dy.1` (either may be empty).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EyeWindow {
    pub dx: (f64, f64),
    pub dy: (f64, f64),
}

/// [`render`], drawing only the pixels inside `window` (all of them for `None`): the others are 0. The pixels
/// drawn and the geometry are those [`render`] gives (each pixel's noise is drawn from the same stream whether or
/// not it is drawn), so a caller that needs only part of the eye pays only for that part.
pub fn render_window(
    eye: &EyeIdentity,
    image: u32,
    scene: &SceneConfig,
    window: Option<EyeWindow>,
) -> (GreyImage, GroundTruth) {
    let mut rng = rng_for(scene.seed, eye.person, eye.side, 1 + image as u64);
    let (w, h) = (scene.width, scene.height);
    let s = scene.px_per_mm;
    let rl = eye.iris_radius_mm * s;
    let cx = w as f64 / 2.0 + rng.gen_range(-0.08..0.08) * w as f64;
    let cy = h as f64 / 2.0 + rng.gen_range(-0.06..0.06) * h as f64;
    let limbus = Circle {
        x: cx as f32,
        y: cy as f32,
        r: rl as f32,
    };
    let pupil_ratio = rng.gen_range(0.3..0.52);
    let rp = rl * pupil_ratio;
    let (px, py) = (
        cx + rng.gen_range(-0.04..0.04) * rl,
        cy + rng.gen_range(-0.04..0.04) * rl,
    );
    let pupil = Circle {
        x: px as f32,
        y: py as f32,
        r: rp as f32,
    };
    let rotation = rng.gen_range(-6.0f64..6.0).to_radians();
    let upper_lid = Eyelid {
        apex_x: cx as f32,
        apex_y: (cy - rl * rng.gen_range(0.6..1.1)) as f32,
        curvature: (rng.gen_range(0.3..0.6) / rl) as f32,
    };
    let lower_lid = Eyelid {
        apex_x: cx as f32,
        apex_y: (cy + rl * rng.gen_range(0.85..1.2)) as f32,
        curvature: -(rng.gen_range(0.2..0.4) / rl) as f32,
    };
    let spec = (
        px + rp * rng.gen_range(-0.6..0.6),
        py - rp * rng.gen_range(0.2..0.7),
        rng.gen_range(3.0..5.5) * s / 18.0,
    );
    // Lashes: dark strokes hanging from the upper lid.
    let lashes: Vec<(f64, f64, f64, f64)> = (0..rng.gen_range(25..60))
        .map(|_| {
            let x0 = cx + rng.gen_range(-1.4..1.4) * rl;
            let len = rng.gen_range(0.1..0.35) * rl;
            let slant = rng.gen_range(-0.5..0.5);
            (x0, len, slant, rng.gen_range(0.6..1.6))
        })
        .collect();
    let sclera = rng.gen_range(0.68..0.8);
    let skin = rng.gen_range(0.62..0.78);
    let pupil_level = rng.gen_range(0.04..0.1);
    let noise = Normal::new(0.0, scene.noise_sigma.max(1e-9)).expect("finite sigma");
    // Between-capture variation, from a stream of its own so that the geometry above is drawn as before.
    let var = &scene.variation;
    let mut vrng = rng_for(scene.seed, eye.person, eye.side, (1 << 40) + image as u64);
    let texture = eye.texture_for_capture(&mut vrng, var);
    let dilation_shift = var.nonlinear_dilation * (pupil_ratio - PUPIL_RATIO_REFERENCE);
    // Gaze γ off the axis towards φ: the eye's disc is foreshortened by cos γ along φ.
    let gaze = vrng.gen_range(0.0..=var.max_gaze_deg.max(0.0)).to_radians();
    let (gaze_c, gaze_s) = {
        let phi = vrng.gen_range(0.0..std::f64::consts::TAU);
        (phi.cos(), phi.sin())
    };
    let foreshortening = gaze.cos();
    let gain = 1.0 + var.illumination * vrng.gen_range(-1.0..=1.0);
    let (grad_x, grad_y) = {
        let (m, psi) = (
            var.illumination * vrng.gen_range(0.0..=1.0),
            vrng.gen_range(0.0..std::f64::consts::TAU),
        );
        (m * psi.cos() / w as f64, m * psi.sin() / w as f64)
    };

    // The rows the lashes reach: t = (y − y0 + 4)/len in 0..=1 for some lash.
    let lashes_rows = lashes
        .iter()
        .map(|&(x0, len, _, _)| {
            let y0 = upper_lid.y_at(x0 as f32) as f64;
            (y0 - 4.0, y0 - 4.0 + len)
        })
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
    let inside = |x: f64, y: f64| {
        window.is_none_or(|win| {
            (win.dx.0..=win.dx.1).contains(&(x - cx)) && (win.dy.0..=win.dy.1).contains(&(y - cy))
        })
    };
    let mut data = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let (ix, iy) = (x as f64, y as f64);
            if !inside(ix, iy) {
                // Keep the noise stream of the pixels that are drawn.
                let _: f64 = noise.sample(&mut rng);
                continue;
            }
            // The point on the eye's disc this pixel sees (undoing the foreshortening about the limbus centre).
            let (gx, gy) = (ix - cx, iy - cy);
            let along = (gx * gaze_c + gy * gaze_s) / foreshortening;
            let across = -gx * gaze_s + gy * gaze_c;
            let (fx, fy) = (
                cx + along * gaze_c - across * gaze_s,
                cy + along * gaze_s + across * gaze_c,
            );
            // Iris texture in rubber-sheet coordinates about the pupil centre.
            let (dx, dy) = (fx - px, fy - py);
            let d = (dx * dx + dy * dy).sqrt();
            let theta = dy.atan2(dx);
            let (ux, uy) = if d > 0.0 {
                (dx / d, dy / d)
            } else {
                (1.0, 0.0)
            };
            // Distance along the ray to the limbus circle.
            let (ox, oy) = (px - cx, py - cy);
            let b = ox * ux + oy * uy;
            let to_limbus = -b + (b * b - (ox * ox + oy * oy - rl * rl)).max(0.0).sqrt();
            let rho = (d - rp) / (to_limbus - rp).max(1.0);
            let rho_tex = rho + dilation_shift * 4.0 * rho * (1.0 - rho);
            let iris = eye.iris_level + grid_at(&texture, theta - rotation, rho_tex);
            let dl = ((fx - cx).powi(2) + (fy - cy).powi(2)).sqrt();
            let in_iris = 1.0 - smoothstep(rl, dl, 2.0);
            let in_pupil = 1.0 - smoothstep(rp, d, 1.2);
            let mut v = sclera * (1.0 - in_iris) + iris * in_iris;
            v = pupil_level * in_pupil + v * (1.0 - in_pupil);
            // Eyelids, lashes and the specular spot are in front of the eye's disc: image coordinates.
            // Eyelids: skin beyond the margins, with a darker rim.
            let up = upper_lid.y_at(ix as f32) as f64;
            let low = lower_lid.y_at(ix as f32) as f64;
            let lid = smoothstep(iy, up, 1.5).max(smoothstep(low, iy, 1.5));
            // The rims' Gaussians are below 1e-40 of their peak past 27 px: 0 at any output level.
            let gauss = |d: f64| {
                if d.abs() < 27.0 {
                    (-d * d / 8.0).exp()
                } else {
                    0.0
                }
            };
            let rim = 0.12 * (gauss(iy - up) + gauss(iy - low));
            v = v * (1.0 - lid) + skin * lid - rim;
            // Lashes (only rows that some lash reaches).
            let near_lashes = lashes_rows.is_some_and(|(lo, hi)| (lo..=hi).contains(&iy));
            let row_lashes: &[(f64, f64, f64, f64)] = if near_lashes { &lashes } else { &[] };
            for &(x0, len, slant, width) in row_lashes {
                let y0 = upper_lid.y_at(x0 as f32) as f64;
                let t = (iy - y0 + 4.0) / len;
                if (0.0..=1.0).contains(&t) {
                    let lx = x0 + slant * (iy - y0) + 6.0 * t * t * slant.signum();
                    let dist = (ix - lx).abs();
                    if dist < 2.5 * width {
                        v -= 0.35 * (1.0 - t) * (-(dist / width).powi(2)).exp();
                    }
                }
            }
            // The illumination's level and gradient.
            v *= gain * (1.0 + grad_x * (ix - 0.5 * w as f64) + grad_y * (iy - 0.5 * h as f64));
            // Specular reflection of the illuminator.
            if scene.specular_spot {
                let ds = ((ix - spec.0).powi(2) + (iy - spec.1).powi(2)).sqrt();
                v = v.max(0.97 * (1.0 - smoothstep(spec.2, ds, 1.5)));
            }
            v += noise.sample(&mut rng);
            data[y * w + x] = ((v.clamp(0.0, 1.0) * 255.0).round() / 255.0) as f32;
        }
    }
    let img = GreyImage::new(w, h, data).expect("sizes match");
    let truth = GroundTruth {
        person: eye.person,
        side: eye.side,
        image,
        pupil,
        limbus,
        upper_lid,
        lower_lid,
        rotation_deg: rotation.to_degrees(),
        px_per_mm: s,
        iris_diameter_mm: 2.0 * eye.iris_radius_mm,
    };
    (img, truth)
}

/// The folder name of an eye in the evaluation layout: `007L`.
pub fn eye_folder(person: u32, side: Side) -> String {
    format!("{person:03}{}", side.letter())
}

/// Most persons [`write_dataset`] writes.
pub const MAX_IDENTITIES: u32 = 100_000;
/// Most images per eye [`write_dataset`] writes.
pub const MAX_IMAGES_PER_EYE: u32 = 1000;
/// Most images one [`write_dataset`] writes in all (≈ 50 kB of PNG each: 10 GB).
pub const MAX_IMAGES: u64 = 200_000;

/// Why a synthetic dataset could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    #[error("{field}: {reason}")]
    Invalid { field: &'static str, reason: String },
    #[error("{}: {source}", path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Image(#[from] wfiris_image::ImageError),
}

/// Writes `identities` persons × both eyes × `images_per_eye` images into `out` in the evaluation layout (one folder
/// per eye, [`eye_folder`]): `<eye>_<k>.png` and its ground truth `<eye>_<k>.json`, k = 1..=images_per_eye, on all
/// cores; `progress` is called after each image. Returns the number of eyes written.
pub fn write_dataset(
    out: &std::path::Path,
    identities: u32,
    images_per_eye: u32,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<usize, SynthError> {
    use rayon::prelude::*;
    for (field, v, max) in [
        ("identities", identities, MAX_IDENTITIES),
        ("images_per_eye", images_per_eye, MAX_IMAGES_PER_EYE),
    ] {
        if v == 0 || v > max {
            return Err(SynthError::Invalid {
                field,
                reason: format!("must be in 1..={max}, got {v}"),
            });
        }
    }
    let total = 2 * identities as u64 * images_per_eye as u64;
    if total > MAX_IMAGES {
        return Err(SynthError::Invalid {
            field: "identities",
            reason: format!(
                "{total} images (2 eyes × identities × images per eye), more than {MAX_IMAGES}"
            ),
        });
    }
    let scene = SceneConfig {
        seed,
        ..SceneConfig::default()
    };
    let jobs: Vec<(u32, Side)> = (1..=identities)
        .flat_map(|p| [(p, Side::Left), (p, Side::Right)])
        .collect();
    jobs.par_iter()
        .try_for_each(|&(person, side)| -> Result<(), SynthError> {
            let eye = EyeIdentity::new(seed, person, side);
            let dir = out.join(eye_folder(person, side));
            std::fs::create_dir_all(&dir).map_err(|source| SynthError::Io {
                path: dir.clone(),
                source,
            })?;
            for k in 1..=images_per_eye {
                let (img, truth) = render(&eye, k, &scene);
                let stem = format!("{}_{k}", eye_folder(person, side));
                img.save_png(&dir.join(format!("{stem}.png")))?;
                let json = dir.join(format!("{stem}.json"));
                let text =
                    serde_json::to_string_pretty(&truth).expect("plain data serialises") + "\n";
                wfiris_image::write_atomic(&json, text.as_bytes())
                    .map_err(|source| SynthError::Io { path: json, source })?;
                progress();
            }
            Ok(())
        })?;
    Ok(jobs.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iris_diameters_follow_the_human_distribution() {
        // 2,000 eyes: mean 11.71 mm and SD 0.42 mm (Rüfer et al. 2005) within sampling error, within 10.63–12.79.
        let d: Vec<f64> = (0..1000)
            .flat_map(|p| [Side::Left, Side::Right].map(|s| EyeIdentity::diameter_mm(9, p, s)))
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt();
        assert!((mean - 11.71).abs() < 0.03, "mean {mean}");
        assert!((sd - 0.42).abs() < 0.03, "sd {sd}");
        assert!(d.iter().all(|v| (10.62..=12.80).contains(v)));
        assert!((human_iris_diameter_mm(0.5) - 11.71).abs() < 1e-9);
        let eye = EyeIdentity::new(9, 4, Side::Right);
        assert_eq!(
            2.0 * eye.iris_radius_mm,
            EyeIdentity::diameter_mm(9, 4, Side::Right)
        );
        assert!((human_iris_diameter_mm(0.8413447) - 12.13).abs() < 1e-3);
    }

    /// The correlation of two grids over all their points.
    fn correlation(a: &[f32], b: &[f32]) -> f64 {
        let n = a.len() as f64;
        let (ma, mb) = (
            a.iter().map(|&v| v as f64).sum::<f64>() / n,
            b.iter().map(|&v| v as f64).sum::<f64>() / n,
        );
        let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
        for (&x, &y) in a.iter().zip(b) {
            let (x, y) = (x as f64 - ma, y as f64 - mb);
            sab += x * y;
            saa += x * x;
            sbb += y * y;
        }
        sab / (saa * sbb).sqrt()
    }

    #[test]
    fn a_capture_keeps_the_share_of_the_stroma_it_does_not_renew() {
        let eye = EyeIdentity::new(5, 2, Side::Left);
        let c = STROMA.contrast as f32;
        for k2 in [0.0, 0.3, 0.8] {
            let variation = CaptureVariation {
                renewed_variance: (k2, 1.0),
                ..CAPTURE_VARIATION
            };
            // κ² = k2 · u with u uniform: the stroma the capture shows, less the features, correlates with the
            // identity's stroma as √(1 − κ²) for the κ² drawn; over the draws it lies within [√(1 − k2), 1].
            let mut rng = Pcg64::seed_from_u64(11);
            for _ in 0..4 {
                let tex = eye.texture_for_capture(&mut rng, &variation);
                let seen: Vec<f32> = tex
                    .iter()
                    .zip(&eye.texture)
                    .zip(&eye.stroma)
                    .map(|((&t, &whole), &s)| (t - whole) / c + s)
                    .collect();
                let r = correlation(&seen, &eye.stroma);
                assert!(
                    r <= 1.0 + 1e-9 && r >= (1.0 - k2).sqrt() - 0.02,
                    "κ² ≤ {k2}: correlation {r}"
                );
            }
        }
    }

    #[test]
    fn the_stroma_field_has_unit_variance_and_falls_with_frequency_as_prescribed() {
        let mut rng = Pcg64::seed_from_u64(3);
        let f = stroma_field(&mut rng, 5.85);
        let n = f.len() as f64;
        let mean = f.iter().sum::<f64>() / n;
        let var = f.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        assert!(mean.abs() < 1e-9 && (var - 1.0).abs() < 1e-9);
        // Along θ (the grid's rows), the power at two frequencies well above u_c falls as u^−2p within the
        // estimate's scatter: rows' periodograms averaged over the 96 rows and a band of bins.
        let mid_mm = 0.5 * (1.0 + PUPIL_RATIO_REFERENCE) * 5.85;
        let dtheta_mm = std::f64::consts::TAU * mid_mm / TEX_A as f64;
        let power_at = |cycles_per_mm: f64| {
            let k0 = (cycles_per_mm * dtheta_mm * TEX_A as f64).round() as usize;
            let mut p = 0.0;
            for row in f.chunks_exact(TEX_A) {
                for k in k0 - 4..=k0 + 4 {
                    let (mut re, mut im) = (0.0, 0.0);
                    for (j, v) in row.iter().enumerate() {
                        let ph = std::f64::consts::TAU * (k * j) as f64 / TEX_A as f64;
                        re += v * ph.cos();
                        im -= v * ph.sin();
                    }
                    p += re * re + im * im;
                }
            }
            p
        };
        // The 1-D spectrum along θ of a 2-D field (1 + u²/u_c²)^−p, integrated over the radial frequency, falls as
        // u^(1−2p) well above u_c.
        let (u1, u2) = (4.0, 8.0);
        let measured = (power_at(u2) / power_at(u1)).log2();
        let expected = 1.0 - 2.0 * STROMA.exponent;
        assert!(
            (measured - expected).abs() < 0.25,
            "slope {measured}, expected {expected}"
        );
    }

    #[test]
    fn deterministic_per_seed_and_distinct_per_eye() {
        let scene = SceneConfig::default();
        let a = EyeIdentity::new(1, 3, Side::Left);
        let (i1, t1) = render(&a, 0, &scene);
        let (i2, _) = render(&EyeIdentity::new(1, 3, Side::Left), 0, &scene);
        assert_eq!(i1, i2);
        let b = EyeIdentity::new(1, 3, Side::Right);
        let diff: f64 = (0..200)
            .map(|k| {
                (a.texture_at(k as f64 * 0.03, 0.5) - b.texture_at(k as f64 * 0.03, 0.5)).abs()
            })
            .sum();
        assert!(diff > 1.0, "left and right textures too alike: {diff}");
        assert!(t1.limbus.r > 90.0 && t1.limbus.r < 115.0);
        assert!(t1.pupil.r < t1.limbus.r * 0.55);
    }
}
