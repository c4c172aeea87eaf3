//! Daugman's 2-D Gabor phase-quadrant encoder (J. Daugman, "How iris recognition works", IEEE TCSVT 14(1), 2004).

use num_complex::Complex32;

use super::{
    filled, quadrant_bits, radial_ring, valid_fraction_map, AngularFilter, CodeGrid, Encoder,
};
use crate::code::IrisCode;
use crate::normalize::Texture;

/// exp(−(r−r₀)²/α²)·exp(−(θ−θ₀)²/β²)·exp(−iω(θ−θ₀)): separable, so a radial Gaussian then an angular Gabor, whose
/// spectrum is a Gaussian of relative width `sigma_on_f` around ω (DC removed).
pub struct Gabor {
    grid: CodeGrid,
    f0: f32,
    sigma_on_f: f32,
    filter: AngularFilter,
}

impl Gabor {
    pub fn new(grid: CodeGrid, f0_cycles: f32, sigma_on_f: f32) -> Self {
        let s = sigma_on_f * f0_cycles;
        let filter = AngularFilter::new(grid.angular, |k| {
            (-(k - f0_cycles).powi(2) / (2.0 * s * s)).exp()
        });
        Self {
            grid,
            f0: f0_cycles,
            sigma_on_f,
            filter,
        }
    }
}

impl Encoder for Gabor {
    fn name(&self) -> &'static str {
        "gabor"
    }

    fn descriptor(&self) -> String {
        format!(
            "gabor;f0={};sigma_on_f={};rows={};cols={};angular={};fragile={}",
            self.f0,
            self.sigma_on_f,
            self.grid.rows,
            self.grid.cols,
            self.grid.angular,
            self.grid.fragile_fraction
        )
    }

    fn encode(&self, texture: &Texture) -> IrisCode {
        let g = &self.grid;
        let data = filled(texture);
        let mut code = IrisCode::new(g.rows, g.cols, 2);
        let band = texture.radial as f32 / g.rows as f32;
        let half = (texture.angular as f32 / self.f0 / 4.0).round() as usize;
        let step = texture.angular / g.cols;
        let mut response = Vec::new();
        let cells: Vec<Vec<(Complex32, f32)>> = (0..g.rows)
            .map(|r| {
                let centre = (r as f32 + 0.5) * band - 0.5;
                // The radial envelope spans about two code rows (α ≈ band).
                let ring = radial_ring(&data, texture, centre, band * 0.7);
                self.filter.apply(&ring, &mut response);
                let r0 = (r as f32 * band) as usize;
                let r1 = (((r + 1) as f32 * band) as usize).max(r0 + 1);
                let valid = valid_fraction_map(texture, r0, r1, half);
                (0..g.cols)
                    .map(|c| (response[c * step], valid[c * step]))
                    .collect()
            })
            .collect();
        quadrant_bits(&mut code, 0, &cells, g);
        code
    }
}
