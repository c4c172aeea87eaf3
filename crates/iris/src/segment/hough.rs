//! Gradient-directed circular Hough transform (Kimme, Ballard & Sklansky, "Finding circles by an array of
//! accumulators", CACM 1975): each edge pixel votes only along its gradient, not around a whole circle.

use super::gradients::Gradients;
use wfiris_image::Circle;

/// Gradient-directed circular Hough transform: edge pixels vote for centres at p − r·ĝ (the darker side), for
/// radii in `radii_px`, centres within `centre_window_px` of `around`. `accept(x, y, ĝx, ĝy)` picks the edge pixels
/// allowed to vote. Returns the best circle and its smoothed vote.
pub(super) fn hough(
    grad: &Gradients,
    around: (f32, f32),
    centre_window_px: f32,
    radii_px: (f32, f32),
    edge_threshold: f32,
    accept: impl Fn(f32, f32, f32, f32) -> bool,
) -> Option<(Circle, f32)> {
    let mut acc = Accumulator::new(around, centre_window_px, radii_px);
    acc.vote(grad, edge_threshold, accept);
    // Smooth over 3 radii and 3×3 centres (separable box sums), then take the peak.
    acc.smooth();
    acc.peak()
}

/// The layout of the votes: cell (ix, iy, k) is the centre (around.x + ix − win, around.y + iy − win) with radius
/// r_min + k·r_step. Copied into the hot loops (a `Copy` value stays in registers while the votes are written).
#[derive(Debug, Clone, Copy)]
struct Bins {
    around: (f32, f32),
    centre_window_px: f32,
    /// Half the side of the centre window, in whole pixels.
    win: isize,
    /// Centre cells per row and per column, 2·win + 1.
    side: usize,
    radii_px: (f32, f32),
    r_step_px: f32,
    /// Radius bins.
    nr: usize,
}

impl Bins {
    #[inline]
    fn idx(&self, ix: usize, iy: usize, k: usize) -> usize {
        (iy * self.side + ix) * self.nr + k
    }

    /// The radius of bin `k`, px.
    #[inline]
    fn radius_px(&self, k: usize) -> f32 {
        self.radii_px.0 + k as f32 * self.r_step_px
    }
}

/// Votes per candidate circle, laid out by [`Bins`].
struct Accumulator {
    bins: Bins,
    votes: Vec<f32>,
}

impl Accumulator {
    /// An empty accumulator over the centre window and the radius range.
    fn new(around: (f32, f32), centre_window_px: f32, radii_px: (f32, f32)) -> Self {
        let win = centre_window_px.ceil() as isize;
        let side = (2 * win + 1) as usize;
        // Radius bins of about 1 px for pupils, coarser for wide limbus ranges (≤ 64 bins).
        let r_step_px = ((radii_px.1 - radii_px.0) / 64.0).max(1.0);
        let nr = ((radii_px.1 - radii_px.0) / r_step_px).ceil().max(1.0) as usize + 1;
        Self {
            bins: Bins {
                around,
                centre_window_px,
                win,
                side,
                radii_px,
                r_step_px,
                nr,
            },
            votes: vec![0.0f32; side * side * nr],
        }
    }

    /// Every accepted edge pixel within reach votes, weighted by its gradient magnitude over the radius.
    fn vote(
        &mut self,
        grad: &Gradients,
        edge_threshold: f32,
        accept: impl Fn(f32, f32, f32, f32) -> bool,
    ) {
        let (b, votes) = (self.bins, &mut self.votes);
        let (ax, ay) = b.around;
        let (window, r_min) = (b.centre_window_px, b.radii_px.0);
        let reach = b.radii_px.1 + window;
        // Cell (ix, iy) holds centres within half a cell of (ix − win, iy − win): offsets from `around` in
        // [−win − ½, win + ½).
        let half_cells = b.win as f32 + 0.5;
        let reach_cells = half_cells + 1.0;
        let inv_r: Vec<f32> = (0..b.nr).map(|k| 1.0 / b.radius_px(k).max(1.0)).collect();
        let x0 = (ax - reach).floor().max(1.0) as usize;
        let x1 = ((ax + reach).ceil() as usize).min(grad.w - 2);
        let y0 = (ay - reach).floor().max(1.0) as usize;
        let y1 = ((ay + reach).ceil() as usize).min(grad.h - 2);
        if x1 < x0 {
            return;
        }
        // The row's edge pixels, gathered without a branch per pixel: which pixel is an edge is unpredictable (half
        // of them are at the limbus' threshold), and a mispredicted branch cost more than the test.
        let mut edges = vec![0u32; x1 - x0 + 1];
        for y in y0..=y1 {
            let row = &grad.mag[y * grad.w..][x0..=x1];
            let mut n = 0;
            for (j, &m) in row.iter().enumerate() {
                edges[n] = j as u32;
                n += 1 - usize::from(m < edge_threshold);
            }
            for &j in &edges[..n] {
                let x = x0 + j as usize;
                let i = y * grad.w + x;
                let m = grad.mag[i];
                let (ux, uy) = (grad.gx[i] / m, grad.gy[i] / m);
                if !accept(x as f32, y as f32, ux, uy) {
                    continue;
                }
                // Only radii whose centre p − r·ĝ falls inside the centre window can vote: the radius interval where
                // the line crosses the window (half a cell wider, and one more px for rounding, than the cells).
                let (px, py) = (x as f32 - ax, y as f32 - ay);
                let Some((r_lo, r_hi)) = crossing(px, ux, reach_cells).and_then(|(lo, hi)| {
                    let (lo2, hi2) = crossing(py, uy, reach_cells)?;
                    Some((lo.max(lo2), hi.min(hi2)))
                }) else {
                    continue;
                };
                // And radii within 1.5 windows of this pixel's distance.
                let dist = (px * px + py * py).sqrt();
                let (r_lo, r_hi) = (r_lo.max(dist - 1.5 * window), r_hi.min(dist + 1.5 * window));
                let k0 = ((r_lo - r_min) / b.r_step_px).floor().max(0.0) as usize;
                let k1 = (((r_hi - r_min) / b.r_step_px).ceil().max(-1.0) + 1.0) as usize;
                for k in k0..k1.min(b.nr) {
                    let r = b.radius_px(k);
                    // The nearest cell, rounding halves up (cells ≥ 0 here, so truncation is the floor).
                    let (fx, fy) = (px - r * ux + half_cells, py - r * uy + half_cells);
                    if fx < 0.0 || fy < 0.0 {
                        continue;
                    }
                    let (ix, iy) = (fx as i32 as usize, fy as i32 as usize);
                    if ix >= b.side || iy >= b.side {
                        continue;
                    }
                    // Normalise by r so that large circles do not win by their length alone.
                    votes[b.idx(ix, iy, k)] += m * inv_r[k];
                }
            }
        }
    }

    /// Box sums over 3 radii and then 3 centre columns, in place (rows are summed in [`Accumulator::peak`]).
    fn smooth(&mut self) {
        let (b, votes) = (self.bins, &mut self.votes);
        let (side, nr) = (b.side, b.nr);
        let mut tmp = vec![0.0f32; votes.len()];
        for cell in 0..side * side {
            let row = &votes[cell * nr..(cell + 1) * nr];
            let out = &mut tmp[cell * nr..(cell + 1) * nr];
            for k in 1..nr.saturating_sub(1) {
                out[k] = row[k - 1] + row[k] + row[k + 1];
            }
        }
        for iy in 0..side {
            for ix in 1..side - 1 {
                for k in 0..nr {
                    let i = b.idx(ix, iy, k);
                    votes[i] = tmp[b.idx(ix - 1, iy, k)] + tmp[i] + tmp[b.idx(ix + 1, iy, k)];
                }
            }
        }
    }

    /// The interior cell with the largest sum over 3 centre rows; `None` when nothing voted.
    fn peak(&self) -> Option<(Circle, f32)> {
        let (b, votes) = (self.bins, &self.votes);
        let side = b.side;
        let mut best = (0.0f32, 0usize, 0usize, 0usize);
        for iy in 1..side.saturating_sub(1) {
            for ix in 1..side - 1 {
                for k in 1..b.nr.saturating_sub(1) {
                    let s = votes[b.idx(ix, iy - 1, k)]
                        + votes[b.idx(ix, iy, k)]
                        + votes[b.idx(ix, iy + 1, k)];
                    if s > best.0 {
                        best = (s, ix, iy, k);
                    }
                }
            }
        }
        if best.0 <= 0.0 {
            return None;
        }
        let (ax, ay) = b.around;
        Some((
            Circle {
                x: ax + best.1 as f32 - b.win as f32,
                y: ay + best.2 as f32 - b.win as f32,
                r: b.radius_px(best.3),
            },
            best.0,
        ))
    }
}

/// The radii r for which the offset p − r·u lies within ±`half_width`: an interval, everything when u = 0 and p is
/// within reach, `None` when it never is.
fn crossing(p: f32, u: f32, half_width: f32) -> Option<(f32, f32)> {
    if u.abs() < 1e-6 {
        return (p.abs() <= half_width).then_some((f32::NEG_INFINITY, f32::INFINITY));
    }
    let (a, b) = ((p - half_width) / u, (p + half_width) / u);
    Some((a.min(b), a.max(b)))
}

#[cfg(test)]
mod tests {
    use super::super::gradients::sobel;
    use super::*;
    use wfiris_image::GreyImage;

    /// A dark disk of radius `r` at (cx, cy) on a textured background, blurred like the working image.
    fn disk(w: usize, h: usize, (cx, cy, r): (f32, f32, f32)) -> GreyImage {
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let inside = ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() < r;
                let texture = 0.1 * (0.9 * x + 0.4 * y).sin() * (0.7 * y).cos();
                if inside {
                    0.1
                } else {
                    0.6 + texture
                }
            })
            .collect();
        GreyImage::new(w, h, data).unwrap().blurred(1.5)
    }

    /// Every edge pixel votes at every radius, the cell checked afterwards: what the clipped loop must equal.
    fn brute_force(acc: &mut Accumulator, grad: &Gradients, edge_threshold: f32) {
        let b = acc.bins;
        for y in 1..grad.h - 1 {
            for x in 1..grad.w - 1 {
                let i = y * grad.w + x;
                let m = grad.mag[i];
                if m < edge_threshold {
                    continue;
                }
                let (ux, uy) = (grad.gx[i] / m, grad.gy[i] / m);
                let (px, py) = (x as f32 - b.around.0, y as f32 - b.around.1);
                let dist = (px * px + py * py).sqrt();
                for k in 0..b.nr {
                    let r = b.radius_px(k);
                    if (r - dist).abs() > 1.5 * b.centre_window_px + b.r_step_px {
                        continue;
                    }
                    let (fx, fy) = (
                        px - r * ux + b.win as f32 + 0.5,
                        py - r * uy + b.win as f32 + 0.5,
                    );
                    if fx < 0.0 || fy < 0.0 || fx as usize >= b.side || fy as usize >= b.side {
                        continue;
                    }
                    acc.votes[b.idx(fx as usize, fy as usize, k)] += m / r.max(1.0);
                }
            }
        }
    }

    #[test]
    fn the_clipped_votes_equal_voting_at_every_radius() {
        let img = disk(120, 100, (57.3, 48.6, 21.0));
        let grad = sobel(&img);
        let threshold = grad.edge_threshold();
        for (around, window) in [((60.0, 50.0), 6.0), ((52.0, 45.0), 9.5)] {
            let mut clipped = Accumulator::new(around, window, (12.0, 34.0));
            clipped.vote(&grad, threshold, |_, _, _, _| true);
            let mut all = Accumulator::new(around, window, (12.0, 34.0));
            brute_force(&mut all, &grad, threshold);
            let total: f32 = all.votes.iter().sum();
            assert!(total > 0.0);
            for (a, b) in clipped.votes.iter().zip(&all.votes) {
                assert!((a - b).abs() <= 1e-4 * total, "{a} against {b}");
            }
        }
    }

    #[test]
    fn finds_a_blurred_disk() {
        let img = disk(120, 100, (57.3, 48.6, 21.0));
        let grad = sobel(&img);
        let (c, _) = hough(
            &grad,
            (61.0, 45.0),
            8.0,
            (12.0, 34.0),
            grad.edge_threshold(),
            |_, _, _, _| true,
        )
        .unwrap();
        assert!(
            (c.x - 57.3).abs() <= 1.0 && (c.y - 48.6).abs() <= 1.0,
            "{c:?}"
        );
        assert!((c.r - 21.0).abs() <= 1.5, "{c:?}");
    }
}
