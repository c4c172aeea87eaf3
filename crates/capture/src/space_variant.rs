//! Space-variant blur: a frame whose PSF changes across the field, as a sum of patch convolutions. The PSF is known
//! at the nodes of an nx × ny grid spanning the frame (corner to corner), each node the centre of an isoplanatic
//! patch; each node's PSF blurs the frame weighted by that node's bilinear (tent) weight, and the results add: out = Σ_p k_p ∗ (w_p · in) (Nagy & O'Leary, SIAM J. Sci.
//! Comput. 19, 1063, 1998). The weights sum to one everywhere, so every source point is blurred by the bilinear
//! interpolation of its neighbouring centres' PSFs — no seams between patches, and the exact PSF at each centre.
//! [`patch_grid_for`] chooses the grid from how fast the PSF changes; [`space_variant_direct`] is the reference
//! sum, every source pixel spreading its own PSF.

use crate::convolve::Convolver;
use crate::{CaptureError, Result};

/// Most nodes along a side of the grid.
pub const MAX_GRID_SIDE: usize = 64;

fn invalid(field: &'static str, reason: String) -> CaptureError {
    CaptureError::Invalid { field, reason }
}

/// The frame is `width` × `height` pixels with that many values, the kernel side odd and at most 4095.
fn check_frame(image: &[f32], width: usize, height: usize, size: usize) -> Result<()> {
    if width == 0 || height == 0 || width.checked_mul(height) != Some(image.len()) {
        return Err(invalid(
            "image",
            format!("{} values for a {width} × {height} frame", image.len()),
        ));
    }
    if size.is_multiple_of(2) || size > 4095 {
        return Err(invalid(
            "kernel",
            format!("the side must be odd and ≤ 4095, got {size}"),
        ));
    }
    Ok(())
}

/// A kernel from `kernel_at`, checked to be `size`² finite values.
fn kernel(kernel_at: &KernelAt<'_>, x: f64, y: f64, size: usize) -> Result<Vec<f32>> {
    let k = kernel_at(x, y);
    if k.len() != size * size || k.iter().any(|v| !v.is_finite()) {
        return Err(invalid(
            "kernel",
            format!(
                "the PSF at ({x}, {y}) has {} values (not all finite?), not {size}²",
                k.len()
            ),
        ));
    }
    Ok(k)
}

/// A PSF as a centred `size` × `size` kernel (row-major), sampled on the frame's pixels.
pub type KernelAt<'a> = dyn Fn(f64, f64) -> Vec<f32> + Sync + 'a;

/// The nodes of an `n`-node grid along a side of `len` pixels: from its first pixel to its last (the middle for
/// n = 1), so that every pixel lies between nodes and none is extrapolated.
pub(crate) fn centres(len: usize, n: usize) -> Vec<f64> {
    if n == 1 {
        return vec![(len as f64 - 1.0) / 2.0];
    }
    (0..n)
        .map(|i| i as f64 * (len as f64 - 1.0) / (n - 1) as f64)
        .collect()
}

/// The tent weights of `centres` at coordinate `x`: linear between neighbouring centres (constant beyond the outer
/// ones, which only the frame's replicated border reaches); they sum to one.
pub(crate) fn tent(centres: &[f64], x: f64) -> Vec<f64> {
    let n = centres.len();
    let mut w = vec![0.0; n];
    if n == 1 || x <= centres[0] {
        w[0] = 1.0;
    } else if x >= centres[n - 1] {
        w[n - 1] = 1.0;
    } else {
        let i = centres.partition_point(|&c| c <= x) - 1;
        let t = (x - centres[i]) / (centres[i + 1] - centres[i]);
        w[i] = 1.0 - t;
        w[i + 1] = t;
    }
    w
}

/// `image` (`width` × `height`, row-major) blurred by the space-variant PSF `kernel_at(x, y)` (a `size`² kernel for
/// a source at pixel (x, y)), interpolated between the centres of an `nx` × `ny` patch grid. Beyond the frame the
/// nearest edge pixel is used, with the PSF at that edge pixel (as [`space_variant_direct`]).
pub fn space_variant_blur(
    image: &[f32],
    width: usize,
    height: usize,
    size: usize,
    grid: (usize, usize),
    kernel_at: &KernelAt<'_>,
) -> Result<Vec<f32>> {
    check_frame(image, width, height, size)?;
    if !(1..=MAX_GRID_SIDE).contains(&grid.0) || !(1..=MAX_GRID_SIDE).contains(&grid.1) {
        return Err(invalid(
            "grid",
            format!(
                "each side in 1..={MAX_GRID_SIDE}, got {} × {}",
                grid.0, grid.1
            ),
        ));
    }
    let (nx, ny) = grid;
    let (cx, cy) = (centres(width, nx), centres(height, ny));
    let wx: Vec<Vec<f64>> = (0..width).map(|x| tent(&cx, x as f64)).collect();
    let wy: Vec<Vec<f64>> = (0..height).map(|y| tent(&cy, y as f64)).collect();
    let mut out = vec![0.0f32; width * height];
    let mut convolvers: Vec<((usize, usize), Convolver)> = Vec::new();
    for (j, &yc) in cy.iter().enumerate() {
        let (y0, y1) = window(&wy, j, size / 2, height);
        for (i, &xc) in cx.iter().enumerate() {
            // A node's share is zero outside its tent (between its neighbouring nodes), so only that window, with
            // the kernel's reach round it, is convolved: zeros replicate as zeros inside the frame, and at the
            // frame's edges the window's border is the frame's, as for the whole frame.
            let (x0, x1) = window(&wx, i, size / 2, width);
            let (ww, wh) = (x1 - x0, y1 - y0);
            let share: Vec<f32> = (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .map(|(x, y)| image[y * width + x] * (wx[x][i] * wy[y][j]) as f32)
                .collect();
            if share.iter().all(|&v| v == 0.0) {
                continue;
            }
            let conv = match convolvers.iter().position(|(d, _)| *d == (ww, wh)) {
                Some(k) => &convolvers[k].1,
                None => {
                    convolvers.push(((ww, wh), Convolver::new(ww, wh, size)));
                    &convolvers[convolvers.len() - 1].1
                }
            };
            let blurred = conv.convolve(&share, &kernel(kernel_at, xc, yc, size)?);
            for (y, row) in blurred.chunks_exact(ww).enumerate() {
                let o = &mut out[(y0 + y) * width + x0..][..ww];
                for (a, b) in o.iter_mut().zip(row) {
                    *a += b;
                }
            }
        }
    }
    Ok(out)
}

/// The pixels `lo..hi` along one side where node `i`'s tent `weights` are non-zero, widened by `reach` (the
/// kernel's half side) and clipped to the side's `len`.
fn window(weights: &[Vec<f64>], i: usize, reach: usize, len: usize) -> (usize, usize) {
    let first = weights.iter().position(|w| w[i] != 0.0).unwrap_or(0);
    let last = weights.iter().rposition(|w| w[i] != 0.0).unwrap_or(0);
    (first.saturating_sub(reach), (last + reach + 1).min(len))
}

/// The reference for [`space_variant_blur`]: out(x) = Σ_ξ in(ξ)·k_ξ(x − ξ), each source pixel ξ (the frame
/// extended by its edge pixels) spreading its own PSF. O(pixels × kernel²): for small cases and tests.
pub fn space_variant_direct(
    image: &[f32],
    width: usize,
    height: usize,
    size: usize,
    kernel_at: &KernelAt<'_>,
) -> Result<Vec<f32>> {
    check_frame(image, width, height, size)?;
    let half = (size / 2) as isize;
    let (w, h) = (width as isize, height as isize);
    let mut out = vec![0.0f32; width * height];
    for sy in -half..h + half {
        for sx in -half..w + half {
            let (ex, ey) = (sx.clamp(0, w - 1), sy.clamp(0, h - 1));
            let v = image[(ey * w + ex) as usize];
            if v == 0.0 {
                continue;
            }
            let k = kernel(kernel_at, ex as f64, ey as f64, size)?;
            for j in -half..=half {
                let y = sy + j;
                if !(0..h).contains(&y) {
                    continue;
                }
                for i in -half..=half {
                    let x = sx + i;
                    if (0..w).contains(&x) {
                        out[(y * w + x) as usize] +=
                            v * k[((j + half) * size as isize + i + half) as usize];
                    }
                }
            }
        }
    }
    Ok(out)
}

/// The L1 distance between two kernels of the same size.
pub(crate) fn l1_distance(a: &[f32], b: &[f32]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() as f64)
        .sum::<f64>()
}

/// The mean of kernels of the same size: the interpolation at the midpoint between them.
pub(crate) fn mean_kernel(ks: &[&Vec<f32>]) -> Vec<f32> {
    let n = ks.len() as f32;
    (0..ks[0].len())
        .map(|i| ks.iter().map(|k| k[i]).sum::<f32>() / n)
        .collect()
}

/// The default `tolerance` of [`patch_grid_for`]: 10 % of a PSF's L1 at the worst midpoint. Chosen on an
/// astigmatism-like blur growing as the field² (0.7 → 2.9 px), where it gives a 7 × 7 grid and 0.67 % RMS error
/// against the direct sum (5 × 5: 1.3 %); checked on a coma-like blur it was not chosen on (unit tests).
pub const PATCH_TOLERANCE: f64 = 0.1;

/// The coarsest grid (n × n nodes, n up to `max_side`) whose interpolation stands for the PSF it replaces: at the
/// midpoint between every pair of neighbouring nodes (and the middle of every cell), the PSF there and the
/// interpolated one differ by at most `tolerance` in L1 (kernels summing to one: 0 when equal, 2 when disjoint);
/// `max_side` if none is that fine. One node is enough where the PSF at the frame's corners and edges' middles is
/// within `tolerance` of the centre's.
pub fn patch_grid_for(
    width: usize,
    height: usize,
    kernel_at: &KernelAt<'_>,
    tolerance: f64,
    max_side: usize,
) -> Result<(usize, usize)> {
    if width == 0
        || height == 0
        || !(1..=MAX_GRID_SIDE).contains(&max_side)
        || tolerance.is_nan()
        || tolerance < 0.0
    {
        return Err(invalid(
            "grid",
            format!("a {width} × {height} frame, max_side in 1..={MAX_GRID_SIDE}, tolerance ≥ 0; got {max_side}, {tolerance}"),
        ));
    }
    // Every PSF asked for has the first one's size.
    let size = (kernel_at(0.0, 0.0).len() as f64).sqrt().round() as usize;
    let kernel_at = |x: f64, y: f64| kernel(kernel_at, x, y, size);
    let (l1, mix) = (l1_distance, mean_kernel);
    let (wl, hl) = (width as f64 - 1.0, height as f64 - 1.0);
    for n in 1..=max_side {
        let worst = if n == 1 {
            let c = kernel_at(wl / 2.0, hl / 2.0)?;
            let mut worst = 0.0f64;
            for (x, y) in [
                (0.0, 0.0),
                (wl, 0.0),
                (0.0, hl),
                (wl, hl),
                (wl / 2.0, 0.0),
                (0.0, hl / 2.0),
            ] {
                worst = worst.max(l1(&c, &kernel_at(x, y)?));
            }
            worst
        } else {
            let (cx, cy) = (centres(width, n), centres(height, n));
            let k: Vec<Vec<Vec<f32>>> = cy
                .iter()
                .map(|&y| {
                    cx.iter()
                        .map(|&x| kernel_at(x, y))
                        .collect::<Result<Vec<_>>>()
                })
                .collect::<Result<_>>()?;
            let mut worst = 0.0f64;
            for j in 0..n {
                for i in 0..n {
                    if i + 1 < n {
                        let mid = kernel_at((cx[i] + cx[i + 1]) / 2.0, cy[j])?;
                        worst = worst.max(l1(&mid, &mix(&[&k[j][i], &k[j][i + 1]])));
                    }
                    if j + 1 < n {
                        let mid = kernel_at(cx[i], (cy[j] + cy[j + 1]) / 2.0)?;
                        worst = worst.max(l1(&mid, &mix(&[&k[j][i], &k[j + 1][i]])));
                    }
                    if i + 1 < n && j + 1 < n {
                        let mid = kernel_at((cx[i] + cx[i + 1]) / 2.0, (cy[j] + cy[j + 1]) / 2.0)?;
                        let corners = [&k[j][i], &k[j][i + 1], &k[j + 1][i], &k[j + 1][i + 1]];
                        worst = worst.max(l1(&mid, &mix(&corners)));
                    }
                }
            }
            worst
        };
        if worst <= tolerance {
            return Ok((n, n));
        }
    }
    Ok((max_side, max_side))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An elliptical Gaussian of σx, σy on a `size`² grid, normalised.
    fn gaussian(size: usize, sx: f64, sy: f64) -> Vec<f32> {
        shifted_gaussian(size, sx, sy, 0.0)
    }

    /// [`gaussian`] centred `dx` px right of the grid's middle.
    fn shifted_gaussian(size: usize, sx: f64, sy: f64, dx: f64) -> Vec<f32> {
        let h = (size / 2) as f64;
        let mut k: Vec<f32> = (0..size * size)
            .map(|p| {
                let (x, y) = ((p % size) as f64 - h - dx, (p / size) as f64 - h);
                (-(x * x) / (2.0 * sx * sx) - (y * y) / (2.0 * sy * sy)).exp() as f32
            })
            .collect();
        let total: f32 = k.iter().sum();
        k.iter_mut().for_each(|v| *v /= total);
        k
    }

    /// A textured frame with a dark margin.
    fn frame(w: usize, h: usize) -> Vec<f32> {
        (0..w * h)
            .map(|p| {
                let (x, y) = ((p % w) as f64, (p / w) as f64);
                0.5 + 0.3 * (0.9 * x).sin() * (0.7 * y + 0.3).cos()
                    + 0.1 * ((x * 0.37 + y * 0.11) * 3.1).sin()
            })
            .map(|v| v as f32)
            .collect()
    }

    fn rms(a: &[f32]) -> f64 {
        (a.iter().map(|v| (*v as f64).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
    }

    #[test]
    fn patches_reproduce_the_direct_space_variant_sum_within_one_percent() {
        // Astigmatism-like blur growing with the square of the field: σx from 0.7 px at the centre to 2.9 px at the
        // corner, σy 0.7 → 1.6 px. Measured: a 7 × 7 grid, 0.67 % RMS; one patch 13 %.
        let (w, h, size) = (64, 48, 21);
        let (xc, yc) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);
        let r_max2 = xc * xc + yc * yc;
        let kernel_at = |x: f64, y: f64| {
            let r2 = ((x - xc).powi(2) + (y - yc).powi(2)) / r_max2;
            gaussian(size, 0.7 + 2.2 * r2, 0.7 + 0.9 * r2)
        };
        let img = frame(w, h);
        let direct = space_variant_direct(&img, w, h, size, &kernel_at).unwrap();
        let grid = patch_grid_for(w, h, &kernel_at, PATCH_TOLERANCE, 16).unwrap();
        let patched = space_variant_blur(&img, w, h, size, grid, &kernel_at).unwrap();
        let err: Vec<f32> = patched.iter().zip(&direct).map(|(a, b)| a - b).collect();
        let rel = rms(&err) / rms(&direct);
        assert!(rel < 0.01, "grid {grid:?}: {rel} RMS");
        assert!(grid.0 > 1, "the blur changes across the field: {grid:?}");
        // One patch (the centre's PSF everywhere) misses by far more: the test can tell.
        let one = space_variant_blur(&img, w, h, size, (1, 1), &kernel_at).unwrap();
        let err1: Vec<f32> = one.iter().zip(&direct).map(|(a, b)| a - b).collect();
        assert!(
            rms(&err1) / rms(&direct) > 3.0 * rel,
            "{} vs {rel}",
            rms(&err1) / rms(&direct)
        );
    }

    #[test]
    fn the_tolerance_holds_on_a_blur_it_was_not_chosen_on() {
        // A coma-like PSF: its centre pulled outwards by up to 2 px and its width growing linearly across x,
        // constant in y.
        let (w, h, size) = (56, 40, 19);
        let kernel_at = |x: f64, _y: f64| {
            let t = x / (w as f64 - 1.0);
            shifted_gaussian(size, 0.8 + 1.8 * t, 0.8 + 0.6 * t, 2.0 * t)
        };
        let img = frame(w, h);
        let direct = space_variant_direct(&img, w, h, size, &kernel_at).unwrap();
        let grid = patch_grid_for(w, h, &kernel_at, PATCH_TOLERANCE, 16).unwrap();
        let patched = space_variant_blur(&img, w, h, size, grid, &kernel_at).unwrap();
        let err: Vec<f32> = patched.iter().zip(&direct).map(|(a, b)| a - b).collect();
        // Measured: a 5 × 5 grid, 0.61 % RMS.
        let rel = rms(&err) / rms(&direct);
        assert!(rel < 0.01, "grid {grid:?}: {rel}");
    }

    #[test]
    fn a_constant_psf_is_one_convolution_whatever_the_grid() {
        let (w, h, size) = (40, 30, 9);
        let k = gaussian(size, 1.3, 0.8);
        let kernel_at = |_: f64, _: f64| k.clone();
        let img = frame(w, h);
        let plain = Convolver::new(w, h, size).convolve(&img, &k);
        for grid in [(1, 1), (3, 2), (5, 5)] {
            let patched = space_variant_blur(&img, w, h, size, grid, &kernel_at).unwrap();
            for (a, b) in patched.iter().zip(&plain) {
                assert!((a - b).abs() < 1e-4, "{grid:?}");
            }
        }
        assert_eq!(patch_grid_for(w, h, &kernel_at, 1e-6, 8).unwrap(), (1, 1));
        // Bad input is an error, not a panic.
        assert!(space_variant_blur(&img[1..], w, h, size, (2, 2), &kernel_at).is_err());
        assert!(space_variant_blur(&img, w, h, size + 1, (2, 2), &kernel_at).is_err());
        assert!(space_variant_blur(&img, w, h, size, (0, 2), &kernel_at).is_err());
        let short = |_: f64, _: f64| vec![1.0f32; 3];
        assert!(space_variant_direct(&img, w, h, size, &short).is_err());
        assert!(space_variant_blur(&img, w, h, size, (2, 2), &short).is_err());
        assert!(patch_grid_for(w, h, &kernel_at, f64::NAN, 8).is_err());
        let direct = space_variant_direct(&img, w, h, size, &kernel_at).unwrap();
        for (a, b) in direct.iter().zip(&plain) {
            assert!((a - b).abs() < 1e-4);
        }
    }
}
