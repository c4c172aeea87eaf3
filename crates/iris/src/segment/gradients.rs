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

/// The `lo`- and `hi`-quantiles of `values` as [`percentile`] gives them (`lo` ≤ `hi`), from one set of keys: the
/// `hi` rank is selected first, and the `lo` rank among the values below it (they are the smallest ones), so the
/// second selection covers only part of the values.
pub(crate) fn percentile_pair(values: &[f32], lo: f32, hi: f32) -> (f32, f32) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let rank = |q: f32| ((values.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize;
    let (k_lo, k_hi) = (rank(lo), rank(hi));
    debug_assert!(k_lo <= k_hi);
    let mut keys: Vec<i32> = values.iter().map(|&v| total_order_key(v)).collect();
    let (below, key_hi, _) = keys.select_nth_unstable(k_hi);
    let key_hi = *key_hi;
    let key_lo = if k_lo == k_hi {
        key_hi
    } else {
        *below.select_nth_unstable(k_lo).1
    };
    (from_total_order_key(key_lo), from_total_order_key(key_hi))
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

    #[test]
    fn a_pair_of_percentiles_is_each_percentile() {
        // Ties, a NaN-free mix of signs, and sizes where the two ranks coincide or are neighbours.
        for n in [1usize, 2, 3, 10, 101, 1000] {
            let values: Vec<f32> = (0..n)
                .map(|i| ((i * 37 % 17) as f32 - 5.0) * 0.25)
                .collect();
            for (lo, hi) in [
                (0.0, 1.0),
                (0.005, 0.5),
                (0.05, 0.95),
                (0.5, 0.5),
                (0.49, 0.51),
            ] {
                let (a, b) = percentile_pair(&values, lo, hi);
                assert_eq!(
                    a.to_bits(),
                    percentile(&values, lo).to_bits(),
                    "n {n} q {lo}"
                );
                assert_eq!(
                    b.to_bits(),
                    percentile(&values, hi).to_bits(),
                    "n {n} q {hi}"
                );
            }
        }
        assert_eq!(percentile_pair(&[], 0.1, 0.9), (0.0, 0.0));
    }
}
