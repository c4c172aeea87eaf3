//! Masek's 1-D log-Gabor encoder (L. Masek, *Recognition of Human Iris Patterns for Biometric Identification*, 2003).

use num_complex::Complex32;

use super::{
    filled, quadrant_bits, radial_ring, valid_fraction_map, AngularFilter, CodeGrid, Encoder,
};
use crate::code::IrisCode;
use crate::normalize::Texture;

/// G(f) = exp(−(ln(f/f₀))² / (2·(ln σ/f₀)²)) along θ, one ring per code row.
pub struct LogGabor {
    grid: CodeGrid,
    f0: f32,
    sigma_on_f: f32,
    filter: AngularFilter,
}

impl LogGabor {
    pub fn new(grid: CodeGrid, f0_cycles: f32, sigma_on_f: f32) -> Self {
        let l = sigma_on_f.ln();
        let filter = AngularFilter::new(grid.angular, |k| {
            (-(k / f0_cycles).ln().powi(2) / (2.0 * l * l)).exp()
        });
        Self {
            grid,
            f0: f0_cycles,
            sigma_on_f,
            filter,
        }
    }
}

impl Encoder for LogGabor {
    fn name(&self) -> &'static str {
        "log-gabor"
    }

    fn descriptor(&self) -> String {
        format!(
            "log-gabor;f0={};sigma_on_f={};rows={};cols={};angular={};fragile={}",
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
                let ring = radial_ring(&data, texture, centre, band / 3.0);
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
