//! Whole frames whose blur and light change over the field (issue 15): a [`FieldBlur`] is planned once per camera
//! and distance and then blurs any scene that covers the sensor.
//!
//! - **The PSF.** With a field model in the camera file (`[lens.field]`, [`Camera::has_field_model`]), the PSF of
//!   each sub-pixel's object point is [`Camera::psf_at`], blended between the nodes of a patch grid
//!   ([`crate::space_variant`]) whose size [`crate::space_variant::patch_grid_for`] chooses from how fast the PSF
//!   changes (at most [`MAX_FIELD_NODES`] a side). Without one, the axis' PSF everywhere, as [`crate::blur`].
//! - **The light.** Each pixel's irradiance × [`Camera::relative_illumination`] at its object point (cos⁴ and the
//!   clear aperture's vignetting), applied after the blur: it changes by under 1 % over a PSF's width.
//! - **The corneal reflection** is blurred by the blended PSF at its own position.

use std::collections::HashMap;
use std::sync::Mutex;

use wfiris_image::GreyImage;
use wfiris_optics::{Camera, PsfEngine};

use crate::space_variant::{
    centres, l1_distance, mean_kernel, patch_grid_for, space_variant_blur, tent, PATCH_TOLERANCE,
};
use crate::{
    add_reflection, corneal_reflection, integrate_pixels, resample_psf, splat_disc, subpixel_grid,
    CaptureError, Detector, Result, Scene, KERNEL_ENERGY_KEPT,
};

/// Most patch-grid nodes along a side of the frame (a 9 × 9 grid is planned from ≈ 1,000 PSFs); where the PSF changes
/// faster than it can follow, [`FieldBlur::interpolation_error`] says by how much.
pub const MAX_FIELD_NODES: usize = 9;
/// Radii at which the relative illumination is evaluated, from the axis to the frame's corner (it is a function of
/// the field height only; linear in between).
const ILLUMINATION_SAMPLES: usize = 65;

/// The blur and light of one camera at one distance over its whole frame.
#[derive(Debug, Clone)]
pub struct FieldBlur {
    distance_mm: f64,
    m: f64,
    /// The patch grid (nodes along x and y) and each node's kernel on the sub-pixel grid, row-major.
    grid: (usize, usize),
    size: usize,
    kernels: Vec<Vec<f32>>,
    /// The worst L1 difference between a true PSF and its interpolation at the grid's midpoints (0 for one node of a
    /// camera without a field model).
    interpolation_error: f64,
    /// Relative illumination at radii 0, step, 2·step, … sensor px from the frame's centre.
    illumination: Vec<f64>,
    radius_step_px: f64,
}

/// A kernel made `size` wide (odd): cropped about its centre or padded with zeros, renormalised to unit sum.
fn fit_kernel(n: usize, k: &[f32], size: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; size * size];
    let (hn, hs) = ((n / 2) as isize, (size / 2) as isize);
    for y in -hs..=hs {
        for x in -hs..=hs {
            let (sx, sy) = (x + hn, y + hn);
            if (0..n as isize).contains(&sx) && (0..n as isize).contains(&sy) {
                out[((y + hs) * size as isize + x + hs) as usize] =
                    k[sy as usize * n + sx as usize];
            }
        }
    }
    let total: f32 = out.iter().sum();
    if total > 0.0 {
        out.iter_mut().for_each(|v| *v /= total);
    }
    out
}

impl FieldBlur {
    /// Plans `camera`'s frames at `distance_mm` with the capture `engine` (its PSFs on the detector's sub-pixels,
    /// [`crate::capture_engine_over`]), with at most [`MAX_FIELD_NODES`] nodes a side.
    pub fn plan(
        camera: &Camera,
        engine: &PsfEngine,
        distance_mm: f64,
        detector: &Detector,
    ) -> Result<Self> {
        Self::plan_with_nodes(camera, engine, distance_mm, detector, MAX_FIELD_NODES)
    }

    /// [`Self::plan`] with at most `max_nodes` (1..=[`crate::space_variant::MAX_GRID_SIDE`]) nodes a side.
    pub fn plan_with_nodes(
        camera: &Camera,
        engine: &PsfEngine,
        distance_mm: f64,
        detector: &Detector,
        max_nodes: usize,
    ) -> Result<Self> {
        detector.validate()?;
        let m = camera.magnification(distance_mm)?;
        let s = camera.sensor();
        let k = detector.subpixels;
        let q_um = s.pitch_um / k as f64;
        let (gw, gh) = (s.width_px as usize * k, s.height_px as usize * k);
        // A sub-pixel's object point, mm from the axis (the frame is upright: +x on the sensor is +x in the object).
        let field_mm = |gx: f64, gy: f64| {
            (
                ((gx + 0.5) - 0.5 * gw as f64) * q_um * 1e-3 / m,
                ((gy + 0.5) - 0.5 * gh as f64) * q_um * 1e-3 / m,
            )
        };
        let psf_kernel = |field: (f64, f64)| -> Result<(usize, Vec<f32>)> {
            let psf = engine.psf_checked(&camera.pupil_phase_at(distance_mm, field)?)?;
            Ok(if (psf.dx_um() / q_um - 1.0).abs() < 5e-3 {
                let c = psf.crop(psf.energy_window(KERNEL_ENERGY_KEPT));
                (c.size(), c.data().to_vec())
            } else {
                resample_psf(&psf, q_um)
            })
        };
        let (grid, size, kernels, interpolation_error) = if camera.has_field_model() {
            // One kernel size for every node: the largest of the centre's, the edges' and the corners'.
            let (wl, hl) = ((gw - 1) as f64, (gh - 1) as f64);
            let mut size = 1;
            for (x, y) in [
                (0.5, 0.5),
                (0.0, 0.0),
                (1.0, 0.0),
                (0.0, 1.0),
                (1.0, 1.0),
                (0.5, 0.0),
                (0.0, 0.5),
                (1.0, 0.5),
                (0.5, 1.0),
            ] {
                size = size.max(psf_kernel(field_mm(x * wl, y * hl))?.0);
            }
            size |= 1;
            // Each PSF once (the grids share corners and nodes), as the kernel `size` wide.
            let memo: Mutex<HashMap<(u64, u64), Vec<f32>>> = Mutex::new(HashMap::new());
            let failure: Mutex<Option<CaptureError>> = Mutex::new(None);
            let kernel_at = |x: f64, y: f64| -> Vec<f32> {
                let key = (x.to_bits(), y.to_bits());
                if let Some(k) = memo.lock().expect("not poisoned").get(&key) {
                    return k.clone();
                }
                match psf_kernel(field_mm(x, y)) {
                    Ok((n, k)) => {
                        let k = fit_kernel(n, &k, size);
                        memo.lock().expect("not poisoned").insert(key, k.clone());
                        k
                    }
                    Err(e) => {
                        *failure.lock().expect("not poisoned") = Some(e);
                        // A kernel of the wrong size: the caller stops with the error above.
                        Vec::new()
                    }
                }
            };
            let grid = patch_grid_for(gw, gh, &kernel_at, PATCH_TOLERANCE, max_nodes);
            if let Some(e) = failure.lock().expect("not poisoned").take() {
                return Err(e);
            }
            let grid = grid?;
            let (cx, cy) = (centres(gw, grid.0), centres(gh, grid.1));
            let kernels: Vec<Vec<f32>> = cy
                .iter()
                .flat_map(|&y| cx.iter().map(move |&x| (x, y)))
                .map(|(x, y)| kernel_at(x, y))
                .collect();
            let error = interpolation_error(&cx, &cy, &kernels, &kernel_at);
            if let Some(e) = failure.lock().expect("not poisoned").take() {
                return Err(e);
            }
            (grid, size, kernels, error)
        } else {
            let (n, k) = psf_kernel((0.0, 0.0))?;
            let total: f32 = k.iter().sum();
            ((1, 1), n, vec![k.iter().map(|v| v / total).collect()], 0.0)
        };
        let corner_px = 0.5 * (s.width_px as f64).hypot(s.height_px as f64);
        let radius_step_px = corner_px / (ILLUMINATION_SAMPLES - 1) as f64;
        let (dx, dy) = (
            1.0 / corner_px * 0.5 * s.width_px as f64,
            1.0 / corner_px * 0.5 * s.height_px as f64,
        );
        let illumination = (0..ILLUMINATION_SAMPLES)
            .map(|i| {
                // Along the diagonal: the radius is all that matters.
                let r_mm = i as f64 * radius_step_px * s.pitch_um * 1e-3 / m;
                camera.relative_illumination(distance_mm, (r_mm * dx, r_mm * dy))
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        Ok(Self {
            distance_mm,
            m,
            grid,
            size,
            kernels,
            interpolation_error,
            illumination,
            radius_step_px,
        })
    }

    /// The patch grid's nodes along x and y.
    pub fn grid(&self) -> (usize, usize) {
        self.grid
    }

    /// The worst L1 difference between the true PSF and the interpolated one at the grid's midpoints (kernels of
    /// unit sum: 0 when equal, 2 when disjoint); at most [`PATCH_TOLERANCE`] unless the grid hit
    /// [`MAX_FIELD_NODES`].
    pub fn interpolation_error(&self) -> f64 {
        self.interpolation_error
    }

    /// The relative illumination at sensor pixel (x, y) (its centre), interpolated in radius.
    pub fn relative_illumination_at(
        &self,
        width_px: usize,
        height_px: usize,
        x: f64,
        y: f64,
    ) -> f64 {
        let r = (x + 0.5 - 0.5 * width_px as f64).hypot(y + 0.5 - 0.5 * height_px as f64)
            / self.radius_step_px;
        let i = (r.floor() as usize).min(ILLUMINATION_SAMPLES - 2);
        let t = (r - i as f64).clamp(0.0, 1.0);
        self.illumination[i] * (1.0 - t) + self.illumination[i + 1] * t
    }

    /// The kernel at sub-pixel (x, y) of a `gw` × `gh` grid: the nodes' kernels blended by their tent weights.
    fn kernel_at(&self, gw: usize, gh: usize, x: f64, y: f64) -> Vec<f32> {
        let (nx, ny) = self.grid;
        let (wx, wy) = (tent(&centres(gw, nx), x), tent(&centres(gh, ny), y));
        let mut out = vec![0.0f32; self.size * self.size];
        for (j, &b) in wy.iter().enumerate() {
            for (i, &a) in wx.iter().enumerate() {
                let w = (a * b) as f32;
                if w != 0.0 {
                    for (o, v) in out.iter_mut().zip(&self.kernels[j * nx + i]) {
                        *o += w * v;
                    }
                }
            }
        }
        out
    }

    /// `scene` (which must cover the whole sensor: a whole frame) blurred by the field's PSFs, the corneal
    /// reflection added, integrated over the pixels and × the relative illumination: the clean frame, as
    /// [`crate::blur`] gives it for the axis.
    pub fn blur(&self, camera: &Camera, scene: &Scene, detector: &Detector) -> Result<GreyImage> {
        let k = detector.subpixels;
        let s = camera.sensor();
        let (sw, sh, grid) = subpixel_grid(camera, scene, self.m, k);
        if (sw, sh) != (s.width_px as usize, s.height_px as usize) {
            return Err(CaptureError::Invalid {
                field: "scene",
                reason: format!(
                    "covers {sw} × {sh} px of the {} × {} sensor: a field blur needs a whole frame",
                    s.width_px, s.height_px
                ),
            });
        }
        let (gw, gh) = (sw * k, sh * k);
        let q_um = s.pitch_um / k as f64;
        let mut blurred = if self.grid == (1, 1) {
            crate::Convolver::new(gw, gh, self.size).convolve(&grid, &self.kernels[0])
        } else {
            // space_variant_blur asks only at its nodes, where the blend is the node's own kernel.
            let node = |x: f64, y: f64| self.kernel_at(gw, gh, x, y);
            space_variant_blur(&grid, gw, gh, self.size, self.grid, &node)?
        };
        if let Some((ax, ay)) = scene.corneal_apex_px {
            let step = q_um / (scene.mm_per_px * 1e3 * self.m);
            let apex = ((ax + 0.5) / step - 0.5, (ay + 0.5) / step - 0.5);
            if let Some((centre, diameter, flux)) =
                corneal_reflection(camera, self.distance_mm, apex, self.m, q_um)
            {
                let cells = splat_disc(centre, diameter, flux, gw, gh);
                let kernel = self.kernel_at(gw, gh, centre.0, centre.1);
                add_reflection(&mut blurred, gw, &cells, self.size, &kernel);
            }
        }
        drop(grid);
        let frame = integrate_pixels(camera, &blurred, sw, sh, k);
        let mut data = frame.data().to_vec();
        for (p, v) in data.iter_mut().enumerate() {
            let (x, y) = ((p % sw) as f64, (p / sw) as f64);
            *v *= self.relative_illumination_at(sw, sh, x, y) as f32;
        }
        Ok(GreyImage::new(sw, sh, data).expect("sizes match"))
    }
}

/// The worst L1 difference between the PSF at each midpoint of the grid (`cx` × `cy` nodes with `kernels`) and
/// the mean of its neighbouring nodes' kernels.
fn interpolation_error(
    cx: &[f64],
    cy: &[f64],
    kernels: &[Vec<f32>],
    kernel_at: &dyn Fn(f64, f64) -> Vec<f32>,
) -> f64 {
    let nx = cx.len();
    let (l1, mean) = (l1_distance, mean_kernel);
    let k = |i: usize, j: usize| &kernels[j * nx + i];
    let mut worst = 0.0f64;
    if nx == 1 && cy.len() == 1 {
        // One node: the PSF at the frame's corners and edges' middles against the centre's.
        let (wl, hl) = (2.0 * cx[0], 2.0 * cy[0]);
        for (x, y) in [
            (0.0, 0.0),
            (wl, 0.0),
            (0.0, hl),
            (wl, hl),
            (cx[0], 0.0),
            (0.0, cy[0]),
        ] {
            worst = worst.max(l1(&kernel_at(x, y), k(0, 0)));
        }
        return worst;
    }
    for j in 0..cy.len() {
        for i in 0..nx {
            if i + 1 < nx {
                let mid = kernel_at(0.5 * (cx[i] + cx[i + 1]), cy[j]);
                worst = worst.max(l1(&mid, &mean(&[k(i, j), k(i + 1, j)])));
            }
            if j + 1 < cy.len() {
                let mid = kernel_at(cx[i], 0.5 * (cy[j] + cy[j + 1]));
                worst = worst.max(l1(&mid, &mean(&[k(i, j), k(i, j + 1)])));
            }
        }
    }
    worst
}
