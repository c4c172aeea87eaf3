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
        let x0 = (ax - reach).floor().max(1.0) as usize;
        let x1 = ((ax + reach).ceil() as usize).min(grad.w - 2);
        let y0 = (ay - reach).floor().max(1.0) as usize;
        let y1 = ((ay + reach).ceil() as usize).min(grad.h - 2);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let i = y * grad.w + x;
                let m = grad.mag[i];
                if m < edge_threshold {
                    continue;
                }
                let (ux, uy) = (grad.gx[i] / m, grad.gy[i] / m);
                if !accept(x as f32, y as f32, ux, uy) {
                    continue;
                }
                // Only radii within the centre window's reach of this pixel's distance can vote inside the window.
                let dist = ((x as f32 - ax).powi(2) + (y as f32 - ay).powi(2)).sqrt();
                let k0 = (((dist - 1.5 * window - r_min) / b.r_step_px)
                    .floor()
                    .max(0.0)) as usize;
                let k1 =
                    ((((dist + 1.5 * window - r_min) / b.r_step_px).ceil()) as usize + 1).min(b.nr);
                for k in k0..k1 {
                    let r = b.radius_px(k);
                    let cx = x as f32 - r * ux - ax;
                    let cy = y as f32 - r * uy - ay;
                    let (ix, iy) = (cx.round() as isize + b.win, cy.round() as isize + b.win);
                    let side = b.side as isize;
                    if ix < 0 || iy < 0 || ix >= side || iy >= side {
                        continue;
                    }
                    // Normalise by r so that large circles do not win by their length alone.
                    votes[b.idx(ix as usize, iy as usize, k)] += m / r.max(1.0);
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
