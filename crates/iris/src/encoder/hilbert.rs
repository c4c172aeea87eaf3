//! The paper's encoder (after Tisse, Martin, Torres & Robert, "Person identification technique using human iris
//! recognition", Vision Interface 2002): each ring band-passed at three frequencies, Hilbert-transformed into an
//! analytic signal z = x + i·H[x], whose emergent phase arg z and instantaneous frequency d(arg z)/dθ are
//! thresholded into two bits a cell.

use num_complex::Complex32;

use super::common::{
    filled, quantile_abs, radial_ring, valid_fraction_map, AngularFilter, CodeGrid, Encoder,
};
use crate::code::IrisCode;
use crate::normalize::Texture;

/// Three octave-spaced bands, the finest at f₀; code rows split 1/2, 1/4, 1/4 from fine to coarse.
pub struct Hilbert {
    grid: CodeGrid,
    f0: f32,
    bands: Vec<(f32, AngularFilter)>,
}

impl Hilbert {
    pub fn new(grid: CodeGrid, f0_cycles: f32) -> Self {
        let bands = [f0_cycles, f0_cycles / 2.0, f0_cycles / 4.0]
            .into_iter()
            .map(|fc| {
                // A raised-cosine band, one octave wide on a log scale, centred on fc.
                let filter = AngularFilter::new(grid.angular, move |k| {
                    let x = (k / fc).log2();
                    if x.abs() < 1.0 {
                        0.5 * (1.0 + (std::f32::consts::PI * x).cos())
                    } else {
                        0.0
                    }
                });
                (fc, filter)
            })
            .collect();
        Self {
            grid,
            f0: f0_cycles,
            bands,
        }
    }

    fn rows_per_band(&self) -> [usize; 3] {
        let r = self.grid.rows;
        [r / 2, r / 4, r - r / 2 - r / 4]
    }
}

impl Encoder for Hilbert {
    fn name(&self) -> &'static str {
        "hilbert"
    }

    fn descriptor(&self) -> String {
        format!("hilbert;f0={};bands=3;{}", self.f0, self.grid.describe())
    }

    fn encode(&self, texture: &Texture) -> IrisCode {
        let g = &self.grid;
        let data = filled(texture);
        let mut code = IrisCode::new(g.rows, g.cols, 2);
        let step = texture.angular / g.cols;
        let n = texture.angular as f32;
        let mut response = Vec::new();
        let mut first_row = 0;
        for ((fc, filter), rows) in self.bands.iter().zip(self.rows_per_band()) {
            let band = texture.radial as f32 / rows as f32;
            let half = (n / fc / 4.0).round() as usize;
            // (real part of z, instantaneous frequency − fc in cycles/revolution, valid fraction)
            let mut cells: Vec<Vec<(f32, f32, f32)>> = Vec::with_capacity(rows);
            for r in 0..rows {
                let centre = (r as f32 + 0.5) * band - 0.5;
                let ring = radial_ring(&data, texture, centre, band / 3.0);
                filter.apply(&ring, &mut response);
                let r0 = (r as f32 * band) as usize;
                let r1 = (((r + 1) as f32 * band) as usize).max(r0 + 1);
                let valid = valid_fraction_map(texture, r0, r1, half);
                let len = response.len();
                cells.push(
                    (0..g.cols)
                        .map(|c| {
                            let j = c * step;
                            let (a, b) = (response[(j + len - 1) % len], response[(j + 1) % len]);
                            // d(arg z)/dθ from the phase of b·conj(a), over two samples.
                            let dphi = (b * a.conj()).arg() / 2.0;
                            let inst_freq = dphi * n / std::f32::consts::TAU;
                            let z: Complex32 = response[j];
                            (z.re, inst_freq - fc, valid[j])
                        })
                        .collect(),
                );
            }
            let ok = |f: f32| f >= g.min_valid_fraction;
            let re: Vec<f32> = cells
                .iter()
                .flatten()
                .filter(|c| ok(c.2))
                .map(|c| c.0)
                .collect();
            let fr: Vec<f32> = cells
                .iter()
                .flatten()
                .filter(|c| ok(c.2))
                .map(|c| c.1)
                .collect();
            let (tre, tfr) = (
                quantile_abs(&re, g.fragile_fraction),
                quantile_abs(&fr, g.fragile_fraction),
            );
            for (r, row) in cells.iter().enumerate() {
                for (c, &(re, fr, f)) in row.iter().enumerate() {
                    code.set(first_row + r, c, 0, re > 0.0, ok(f) && re.abs() > tre);
                    code.set(first_row + r, c, 1, fr > 0.0, ok(f) && fr.abs() > tfr);
                }
            }
            first_row += rows;
        }
        code
    }
}
