//! What the encoders share: the [`Encoder`] trait, the code grid, the analytic band-pass filter along θ applied by
//! FFT, and the helpers that turn filter responses into masked phase bits.

use std::sync::Arc;

use num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

use crate::code::IrisCode;
use crate::normalize::Texture;

/// Turns an unwrapped iris into a binary code with its mask.
pub trait Encoder: Send + Sync {
    /// A short name: `log-gabor`, `gabor`, `hilbert`.
    fn name(&self) -> &'static str;
    /// Every parameter that changes the code, as text; stored in templates so that only like codes are compared.
    fn descriptor(&self) -> String;
    fn encode(&self, texture: &Texture) -> IrisCode;
}

/// The layout shared by the encoders.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CodeGrid {
    pub rows: usize,
    pub cols: usize,
    pub angular: usize,
    pub fragile_fraction: f32,
    pub min_valid_fraction: f32,
}

impl CodeGrid {
    /// The grid's part of an encoder descriptor: `rows=..;cols=..;angular=..;fragile=..`.
    pub fn describe(&self) -> String {
        format!(
            "rows={};cols={};angular={};fragile={}",
            self.rows, self.cols, self.angular, self.fragile_fraction
        )
    }
}

/// A bank of analytic band-pass filters along θ, applied by FFT.
pub(crate) struct AngularFilter {
    fft: Arc<dyn Fft<f32>>,
    ifft: Arc<dyn Fft<f32>>,
    /// Weight per FFT bin (cycles per revolution k = 0..n/2, zero for negative frequencies: an analytic signal).
    weights: Vec<f32>,
}

impl AngularFilter {
    /// `weight(k)` for k cycles per revolution, k ≥ 1; DC and negative frequencies get 0.
    pub fn new(n: usize, weight: impl Fn(f32) -> f32) -> Self {
        let mut planner = FftPlanner::new();
        let mut weights = vec![0.0f32; n];
        for (k, w) in weights.iter_mut().enumerate().take(n / 2).skip(1) {
            // ×2 so that the real part of the analytic signal is the band-passed input.
            *w = 2.0 * weight(k as f32);
        }
        Self {
            fft: planner.plan_fft_forward(n),
            ifft: planner.plan_fft_inverse(n),
            weights,
        }
    }

    /// Filters one ring (length n) into its analytic band-passed signal.
    pub fn apply(&self, ring: &[f32], out: &mut Vec<Complex32>) {
        out.clear();
        out.extend(ring.iter().map(|&v| Complex32::new(v, 0.0)));
        self.fft.process(out);
        let inv = 1.0 / ring.len() as f32;
        for (v, &w) in out.iter_mut().zip(&self.weights) {
            *v *= w * inv;
        }
        self.ifft.process(out);
    }
}

/// The texture with invalid samples replaced by the mean of the valid ones (so that they add no edges), and the
/// mean removed.
pub(crate) fn filled(texture: &Texture) -> Vec<f32> {
    let (mut s, mut n) = (0.0f64, 0usize);
    for (&v, &ok) in texture.values.iter().zip(&texture.valid) {
        if ok {
            s += v as f64;
            n += 1;
        }
    }
    let mean = if n > 0 { (s / n as f64) as f32 } else { 0.0 };
    texture
        .values
        .iter()
        .zip(&texture.valid)
        .map(|(&v, &ok)| if ok { v - mean } else { 0.0 })
        .collect()
}

/// A ring of the texture smoothed radially with Gaussian weights centred on row `centre` (σ in rows; 0 = that row).
pub(crate) fn radial_ring(
    filled: &[f32],
    texture: &Texture,
    centre: f32,
    sigma_rows: f32,
) -> Vec<f32> {
    let n = texture.angular;
    let mut ring = vec![0.0f32; n];
    if sigma_rows <= 0.0 {
        let row = (centre.round() as usize).min(texture.radial - 1);
        ring.copy_from_slice(&filled[row * n..(row + 1) * n]);
        return ring;
    }
    let mut total = 0.0f32;
    for row in 0..texture.radial {
        let d = row as f32 - centre;
        let w = (-(d * d) / (2.0 * sigma_rows * sigma_rows)).exp();
        if w < 1e-3 {
            continue;
        }
        total += w;
        for (r, &v) in ring.iter_mut().zip(&filled[row * n..(row + 1) * n]) {
            *r += w * v;
        }
    }
    ring.iter_mut().for_each(|r| *r /= total.max(1e-6));
    ring
}

/// Fraction of valid texture samples in rows `r0..r1` and the angular window centred on column `j` of half-width
/// `half` (circular), for every j: one prefix-sum pass per call.
pub(crate) fn valid_fraction_map(texture: &Texture, r0: usize, r1: usize, half: usize) -> Vec<f32> {
    let n = texture.angular;
    let mut col_counts = vec![0u32; n];
    for row in r0..r1.min(texture.radial) {
        for (c, &ok) in col_counts
            .iter_mut()
            .zip(&texture.valid[row * n..(row + 1) * n])
        {
            *c += ok as u32;
        }
    }
    let rows = (r1.min(texture.radial) - r0).max(1) as f32;
    let width = 2 * half + 1;
    let scale = 1.0 / (rows * width as f32);
    // A sliding window over the columns, wrapping around: each step adds the column entering it and drops the one
    // leaving it (a window wider than the ring counts columns more than once, as the direct sum does).
    let col = |k: usize| col_counts[k % n];
    let mut s: u32 = (0..width).map(|d| col(d + n * (half / n + 1) - half)).sum();
    let mut out = Vec::with_capacity(n);
    for j in 0..n {
        if j > 0 {
            let base = j + n * (half / n + 1);
            s = s + col(base + half) - col(base - half - 1);
        }
        out.push(s as f32 * scale);
    }
    out
}

/// The value below which the weakest `fraction` of `values` lie.
pub(crate) fn quantile_abs(values: &[f32], fraction: f32) -> f32 {
    if values.is_empty() || fraction <= 0.0 {
        return 0.0;
    }
    let mut v: Vec<f32> = values.iter().map(|x| x.abs()).collect();
    let k = ((v.len() - 1) as f32 * fraction).round() as usize;
    let (_, q, _) = v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *q
}

/// The single-band phase-quadrant code shared by [`LogGabor`] and [`Gabor`]: each code row filters a ring smoothed
/// radially with σ = `radial_sigma_bands` × the band height, samples `grid.cols` cells and keeps the signs of Re and
/// Im.
pub(crate) fn single_band_code(
    grid: &CodeGrid,
    filter: &AngularFilter,
    f0_cycles: f32,
    radial_sigma_bands: f32,
    texture: &Texture,
) -> IrisCode {
    let data = filled(texture);
    let mut code = IrisCode::new(grid.rows, grid.cols, 2);
    let band = texture.radial as f32 / grid.rows as f32;
    let half = (texture.angular as f32 / f0_cycles / 4.0).round() as usize;
    let step = texture.angular / grid.cols;
    let mut response = Vec::new();
    let cells: Vec<Vec<(Complex32, f32)>> = (0..grid.rows)
        .map(|r| {
            let centre = (r as f32 + 0.5) * band - 0.5;
            let ring = radial_ring(&data, texture, centre, band * radial_sigma_bands);
            filter.apply(&ring, &mut response);
            let r0 = (r as f32 * band) as usize;
            let r1 = (((r + 1) as f32 * band) as usize).max(r0 + 1);
            let valid = valid_fraction_map(texture, r0, r1, half);
            (0..grid.cols)
                .map(|c| (response[c * step], valid[c * step]))
                .collect()
        })
        .collect();
    quadrant_bits(&mut code, 0, &cells, grid);
    code
}

/// Writes quadrature-phase bits for the code rows `first_row..` from complex responses sampled per cell, masking
/// invalid and fragile bits. `cells[row][col]` = (response, valid fraction).
pub(crate) fn quadrant_bits(
    code: &mut IrisCode,
    first_row: usize,
    cells: &[Vec<(Complex32, f32)>],
    grid: &CodeGrid,
) {
    let valid = |f: f32| f >= grid.min_valid_fraction;
    let re: Vec<f32> = cells
        .iter()
        .flatten()
        .filter(|c| valid(c.1))
        .map(|c| c.0.re)
        .collect();
    let im: Vec<f32> = cells
        .iter()
        .flatten()
        .filter(|c| valid(c.1))
        .map(|c| c.0.im)
        .collect();
    let (tre, tim) = (
        quantile_abs(&re, grid.fragile_fraction),
        quantile_abs(&im, grid.fragile_fraction),
    );
    for (r, row) in cells.iter().enumerate() {
        for (c, &(z, f)) in row.iter().enumerate() {
            let ok = valid(f);
            code.set(first_row + r, c, 0, z.re > 0.0, ok && z.re.abs() > tre);
            code.set(first_row + r, c, 1, z.im > 0.0, ok && z.im.abs() > tim);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sliding_valid_fraction_equals_the_direct_window_sum() {
        let (angular, radial) = (37, 6);
        let valid: Vec<bool> = (0..angular * radial)
            .map(|i| (i * 7 + i / 5) % 3 != 0)
            .collect();
        let texture = Texture {
            angular,
            radial,
            values: vec![0.0; angular * radial],
            valid,
        };
        for (r0, r1, half) in [(0, 6, 0), (1, 4, 3), (2, 9, 18), (0, 2, 36)] {
            let map = valid_fraction_map(&texture, r0, r1, half);
            let rows = r1.min(radial) - r0;
            for (j, &got) in map.iter().enumerate() {
                let mut count = 0;
                for d in 0..=2 * half {
                    let col = (j + 2 * angular + d - half) % angular;
                    for row in r0..r1.min(radial) {
                        count += usize::from(texture.valid[row * angular + col]);
                    }
                }
                let want = count as f32 / (rows * (2 * half + 1)) as f32;
                assert!((got - want).abs() < 1e-6, "j {j}: {got} against {want}");
            }
        }
    }
}
