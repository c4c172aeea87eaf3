//! Image gradients (Sobel) and order statistics, the measurements every stage builds on.

use wfiris_image::GreyImage;

/// Per-pixel gradient of an image, in intensity per px; zero on the one-pixel border.
pub(crate) struct Gradients {
    pub w: usize,
    pub h: usize,
    pub gx: Vec<f32>,
    pub gy: Vec<f32>,
    pub mag: Vec<f32>,
}

/// The 3×3 Sobel operator, divided by its weight 8 so that a unit ramp has gradient 1.
pub(crate) fn sobel(img: &GreyImage) -> Gradients {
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
        let mags: Vec<f32> = self.mag.iter().step_by(5).copied().collect();
        percentile(&mags, 0.80).max(1e-3)
    }
}

/// The `q`-quantile of `values` (nearest rank, in [`f32::total_cmp`]'s order); 0 when empty.
pub(crate) fn percentile(values: &[f32], q: f32) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((values.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize;
    // Selected as integers ordered as total_cmp orders the floats (its own bit transform): an integer comparison is
    // several times cheaper than total_cmp's.
    let mut keys: Vec<i32> = values.iter().map(|&v| total_order_key(v)).collect();
    let (_, key, _) = keys.select_nth_unstable(k);
    from_total_order_key(*key)
}

/// An integer whose order is [`f32::total_cmp`]'s: negative floats' magnitude bits flipped.
fn total_order_key(v: f32) -> i32 {
    let bits = v.to_bits() as i32;
    bits ^ ((((bits >> 31) as u32) >> 1) as i32)
}

/// The float of a [`total_order_key`] (the transform is its own inverse).
fn from_total_order_key(key: i32) -> f32 {
    f32::from_bits((key ^ ((((key >> 31) as u32) >> 1) as i32)) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_integer_keys_order_floats_as_total_cmp_does() {
        let values = [
            -f32::INFINITY,
            -3.5,
            -1e-30,
            -0.0,
            0.0,
            1e-30,
            0.25,
            0.5,
            7.0,
            f32::INFINITY,
        ];
        for a in values {
            assert_eq!(
                from_total_order_key(total_order_key(a)).to_bits(),
                a.to_bits()
            );
            for b in values {
                assert_eq!(
                    total_order_key(a).cmp(&total_order_key(b)),
                    a.total_cmp(&b),
                    "{a} {b}"
                );
            }
        }
    }

    #[test]
    fn percentiles_by_nearest_rank() {
        let values: Vec<f32> = (0..101).rev().map(|i| i as f32 / 100.0 - 0.3).collect();
        assert_eq!(percentile(&values, 0.0), -0.3);
        assert_eq!(percentile(&values, 0.5), 0.5 - 0.3);
        assert_eq!(percentile(&values, 0.8), values[20]);
        assert_eq!(percentile(&values, 1.0), 0.7);
        assert_eq!(percentile(&[], 0.5), 0.0);
    }
}
