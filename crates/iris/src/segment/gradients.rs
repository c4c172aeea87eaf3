//! Image gradients (Sobel) and order statistics, the measurements every stage builds on.

use wfiris_image::GreyImage;

/// Per-pixel gradient of an image, in intensity per px; zero on the one-pixel border.
pub(super) struct Gradients {
    pub w: usize,
    pub h: usize,
    pub gx: Vec<f32>,
    pub gy: Vec<f32>,
    pub mag: Vec<f32>,
}

/// The 3×3 Sobel operator, divided by its weight 8 so that a unit ramp has gradient 1.
pub(super) fn sobel(img: &GreyImage) -> Gradients {
    let (w, h) = (img.width(), img.height());
    let d = img.data();
    let mut gx = vec![0.0; w * h];
    let mut gy = vec![0.0; w * h];
    let mut mag = vec![0.0; w * h];
    for y in 1..h.saturating_sub(1) {
        for x in 1..w - 1 {
            let i = y * w + x;
            let a = |dx: isize, dy: isize| d[(i as isize + dy * w as isize + dx) as usize];
            let sx = (a(1, -1) + 2.0 * a(1, 0) + a(1, 1)) - (a(-1, -1) + 2.0 * a(-1, 0) + a(-1, 1));
            let sy = (a(-1, 1) + 2.0 * a(0, 1) + a(1, 1)) - (a(-1, -1) + 2.0 * a(0, -1) + a(1, -1));
            gx[i] = sx / 8.0;
            gy[i] = sy / 8.0;
            mag[i] = (sx * sx + sy * sy).sqrt() / 8.0;
        }
    }
    Gradients { w, h, gx, gy, mag }
}

impl Gradients {
    /// The magnitude above which a pixel counts as an edge: the strongest fifth (of every fifth pixel).
    pub fn edge_threshold(&self) -> f32 {
        let mut mags: Vec<f32> = self.mag.iter().step_by(5).copied().collect();
        percentile(&mut mags, 0.80).max(1e-3)
    }
}

/// The `q`-quantile of `values` (nearest rank; reorders them); 0 when empty.
pub(super) fn percentile(values: &mut [f32], q: f32) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((values.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize;
    let (_, v, _) = values.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *v
}
