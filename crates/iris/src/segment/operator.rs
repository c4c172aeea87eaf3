//! Daugman's integro-differential operator (the paper's Eq. 1): max over (r, x₀, y₀) of
//! |G_σ(r) ∗ ∂/∂r ∮ I(x, y) ds / 2πr|, the circle across which the mean intensity steps most.

use super::geometry::peak_offset;
use wfiris_image::Circle;
use wfiris_image::GreyImage;

/// Which arcs a circle search looks at, as (start, end) angles in radians, image coordinates (y down).
#[derive(Clone, Copy)]
pub(super) enum Arcs {
    Full,
    /// The left and right sides of the iris, avoiding the eyelids.
    Lateral,
}

impl Arcs {
    /// About `n` unit directions (cos θ, sin θ) spread evenly over the arcs, at least 2 per arc.
    fn angles(self, n: usize) -> Vec<(f32, f32)> {
        let ranges: &[(f32, f32)] = match self {
            Arcs::Full => &[(0.0, 360.0)],
            Arcs::Lateral => &[(-35.0, 45.0), (135.0, 215.0)],
        };
        let total: f32 = ranges.iter().map(|r| r.1 - r.0).sum();
        let mut out = Vec::with_capacity(n);
        for &(a, b) in ranges {
            let k = ((b - a) / total * n as f32).round().max(2.0) as usize;
            for i in 0..k {
                let t = (a + (b - a) * (i as f32 + 0.5) / k as f32).to_radians();
                out.push((t.cos(), t.sin()));
            }
        }
        out
    }
}

/// Where and how finely [`integro_differential`] searches.
#[derive(Clone, Copy)]
pub(super) struct CircleSearch {
    /// Centres within ± this of the start circle's centre, px.
    pub centre_reach_px: f32,
    /// Spacing of the centre grid, px.
    pub centre_step_px: f32,
    /// Radii searched, px.
    pub radii_px: (f32, f32),
    pub arcs: Arcs,
    /// A circle the result must enclose with room for an iris around it (the pupil, when searching the limbus).
    pub enclose: Option<Circle>,
    /// Directions sampled on each circle.
    pub directions: usize,
    /// Spacing of the radius samples, px.
    pub dr_px: f32,
    /// σ of the Gaussian the radial derivative is smoothed with, px: 1 for a sharp image, the edge blur for a
    /// blurred one (the matched filter of a Gaussian-blurred step).
    pub smoothing_px: f32,
    /// Sectors the circle is split into, each differentiated on its own.
    pub sectors: usize,
    /// Sectors whose steps are averaged into the score: the strongest ones.
    pub keep: usize,
}

/// Daugman's integro-differential operator (the paper's Eq. 1): the centre (within ±`centre_reach_px` of `start`, in
/// `centre_step_px` steps) and radius (in `radii_px`) maximising the Gaussian-smoothed radial derivative of the mean
/// intensity on the circle, with the brighter side outside. With `sectors` = n and `keep` the circle is split into n
/// sectors, each differentiated on its own, and the score is the mean of the `keep` strongest: occluded sectors
/// (eyelids, lashes) drop out instead of blurring the step. The best centre is then placed to a fraction of a step
/// (the parabola through its neighbours' scores, along x and along y); the radius and the score are the grid's.
/// Returns the circle and its score.
pub(super) fn integro_differential(
    img: &GreyImage,
    start: Circle,
    search: &CircleSearch,
) -> (Circle, f32) {
    let mut op = Operator::new(search);
    let step = search.centre_step_px;
    let steps = (search.centre_reach_px / step).round() as isize;
    // Whole-pixel centre steps move every sample by whole pixels: its bilinear weights are the same at every centre.
    let taps = (step.fract() == 0.0 && step >= 1.0).then(|| Taps::new(&op, img, start));
    let mut best = (f32::NEG_INFINITY, start);
    let side = (2 * steps + 1) as usize;
    let mut scores = vec![f32::NEG_INFINITY; side * side];
    let mut best_at = (0usize, 0usize);
    for sy in -steps..=steps {
        for sx in -steps..=steps {
            let (cx, cy) = (start.x + sx as f32 * step, start.y + sy as f32 * step);
            // A limbus must enclose the pupil with room for an iris: r ≥ offset + 1.3·r_pupil.
            let r_floor = search.enclose.map_or(f32::NEG_INFINITY, |p| {
                ((cx - p.x).powi(2) + (cy - p.y).powi(2)).sqrt() + 1.3 * p.r
            });
            let shift = (sx * step as isize, sy * step as isize);
            match &taps {
                Some(t) => op.sample_taps(img, t, shift),
                None => op.sample_profiles(img, cx, cy),
            }
            op.differentiate();
            if let Some((s, r)) = op.best_radius(r_floor) {
                let (ix, iy) = ((sx + steps) as usize, (sy + steps) as usize);
                scores[iy * side + ix] = s;
                if s > best.0 {
                    best = (s, Circle { x: cx, y: cy, r });
                    best_at = (ix, iy);
                }
            }
        }
    }
    // The centre to a fraction of a step, in x and in y: the vertex of the parabola through the best score and its
    // neighbours on the grid (as `ray_edges` places an edge between its samples); a peak on the grid's edge stays.
    {
        let (ix, iy) = best_at;
        let at = |x: usize, y: usize| scores[y * side + x];
        if ix > 0 && ix + 1 < side {
            best.1.x += step * peak_offset(at(ix - 1, iy), at(ix, iy), at(ix + 1, iy));
        }
        if iy > 0 && iy + 1 < side {
            best.1.y += step * peak_offset(at(ix, iy - 1), at(ix, iy), at(ix, iy + 1));
        }
    }
    (best.1, best.0)
}

/// The operator's samples around one centre as pixel offsets and bilinear weights: moved by a whole-pixel centre
/// shift, a sample keeps its weights and its offset moves by the shift, so the search reads them instead of
/// recomputing every position (the same values as [`GreyImage::sample`], to rounding).
struct Taps {
    /// Per radius k and direction d (index k·dirs + d).
    taps: Vec<Tap>,
    /// The top-left pixel's column and row, per tap.
    column: Vec<i32>,
    row: Vec<i32>,
    /// The extent of the top-left pixels, px: (x_min, x_max, y_min, y_max).
    extent: (isize, isize, isize, isize),
    /// The same per radius k and sector s (index k·sectors + s).
    sector_extent: Vec<(isize, isize, isize, isize)>,
    width: isize,
    height: isize,
}

/// One sample: the index of its top-left pixel at the start centre, and the bilinear weights towards the right and the
/// lower pixel.
#[derive(Clone, Copy)]
struct Tap {
    index: isize,
    fx: f32,
    fy: f32,
}

impl Taps {
    /// The samples of `op`'s pattern around `start` in `img`.
    fn new(op: &Operator, img: &GreyImage, start: Circle) -> Self {
        let n = op.nr * op.dirs.len();
        let (mut taps, mut column, mut row) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        let width = img.width() as isize;
        let mut extent = (isize::MAX, isize::MIN, isize::MAX, isize::MIN);
        for k in 0..op.nr {
            let r = op.radii_px.0 + k as f32 * op.dr_px;
            for &(c, s) in &op.dirs {
                let (x, y) = (start.x + r * c, start.y + r * s);
                let (x0, y0) = (x.floor(), y.floor());
                let (ix, iy) = (x0 as isize, y0 as isize);
                extent = (
                    extent.0.min(ix),
                    extent.1.max(ix),
                    extent.2.min(iy),
                    extent.3.max(iy),
                );
                taps.push(Tap {
                    index: iy * width + ix,
                    fx: x - x0,
                    fy: y - y0,
                });
                column.push(ix as i32);
                row.push(iy as i32);
            }
        }
        let sector_extent = (0..op.nr)
            .flat_map(|k| {
                let (column, row) = (&column, &row);
                op.sector_dirs.iter().map(move |range| {
                    let first = k * op.dirs.len();
                    let cols = &column[first + range.start..first + range.end];
                    let rows = &row[first + range.start..first + range.end];
                    let (x0, x1) = min_max(cols);
                    let (y0, y1) = min_max(rows);
                    (x0, x1, y0, y1)
                })
            })
            .collect();
        Self {
            taps,
            column,
            row,
            extent,
            sector_extent,
            width,
            height: img.height() as isize,
        }
    }

    /// Whether every sample, moved by `shift` px, has its four pixels inside the image.
    fn inside(&self, shift: (isize, isize)) -> bool {
        self.fits(self.extent, shift)
    }

    /// Whether top-left pixels spanning `extent`, moved by `shift` px, have their 2 × 2 blocks inside the image.
    fn fits(&self, extent: (isize, isize, isize, isize), shift: (isize, isize)) -> bool {
        // Saturating: an empty extent (min above max) must not overflow.
        let (x0, x1, y0, y1) = extent;
        x0.saturating_add(shift.0) >= 0
            && x1.saturating_add(shift.0 + 1) < self.width
            && y0.saturating_add(shift.1) >= 0
            && y1.saturating_add(shift.1 + 1) < self.height
    }
}

/// The operator's sampling pattern and its buffers, reused over the centres searched.
struct Operator {
    radii_px: (f32, f32),
    dr_px: f32,
    /// Radius samples.
    nr: usize,
    dirs: Vec<(f32, f32)>,
    sector_of: Vec<usize>,
    /// The directions of each sector, a contiguous range.
    sector_dirs: Vec<std::ops::Range<usize>>,
    /// Directions per sector (fractional when they do not divide evenly).
    per_sector: f32,
    keep: usize,
    /// Half-width of the kernel, radius samples: 4, or two σ when that is more.
    half: usize,
    /// Gaussian of σ = `smoothing_px` over ±`half` radius samples, unnormalised, and its sum.
    kernel: Vec<f32>,
    ksum: f32,
    /// profile[s * nr + k]: mean intensity of sector s at radius k.
    profile: Vec<f32>,
    sums: Vec<(f32, u32)>,
    /// smoothed[s * nr + k]: the smoothed radial derivative of profile s at radius k.
    smoothed: Vec<f32>,
    scores: Vec<f32>,
}

impl Operator {
    /// The directions, sectors and kernel of `search`.
    fn new(search: &CircleSearch) -> Self {
        let (radii, dr) = (search.radii_px, search.dr_px);
        let dirs = search.arcs.angles(search.directions);
        let sectors = search.sectors.clamp(1, dirs.len());
        let keep = search.keep.clamp(1, sectors);
        let sector_of: Vec<usize> = (0..dirs.len()).map(|i| i * sectors / dirs.len()).collect();
        let per_sector = dirs.len() as f32 / sectors as f32;
        let sector_dirs = (0..sectors)
            .map(|sec| {
                let first = sector_of.iter().position(|&s| s == sec).unwrap_or(0);
                let count = sector_of.iter().filter(|&&s| s == sec).count();
                first..first + count
            })
            .collect();
        let nr = ((radii.1 - radii.0) / dr).ceil().max(3.0) as usize + 1;
        let sigma = search.smoothing_px / dr; // in radius samples
        let half = (2.0 * sigma).ceil().max(4.0) as isize;
        let kernel: Vec<f32> = (-half..=half)
            .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
            .collect();
        let ksum: f32 = kernel.iter().sum();
        Self {
            radii_px: radii,
            dr_px: dr,
            nr,
            dirs,
            sector_of,
            sector_dirs,
            per_sector,
            keep,
            half: half as usize,
            kernel,
            ksum,
            profile: vec![0.0f32; sectors * nr],
            sums: vec![(0.0f32, 0u32); sectors],
            smoothed: vec![0.0f32; sectors * nr],
            scores: vec![0.0f32; sectors],
        }
    }

    /// The mean intensity of every sector at every radius around (cx, cy); NaN where a sector leaves the image.
    fn sample_profiles(&mut self, img: &GreyImage, cx: f32, cy: f32) {
        // Fields as locals: the hot loop then keeps them in registers.
        let Self {
            radii_px,
            dr_px,
            nr,
            dirs,
            sector_of,
            per_sector,
            profile,
            sums,
            ..
        } = self;
        let nr = *nr;
        for k in 0..nr {
            let r = radii_px.0 + k as f32 * *dr_px;
            sums.iter_mut().for_each(|v| *v = (0.0, 0));
            for (&(c, si), &sec) in dirs.iter().zip(sector_of.iter()) {
                if let Some(v) = img.sample(cx + r * c, cy + r * si) {
                    sums[sec].0 += v;
                    sums[sec].1 += 1;
                }
            }
            // Arcs that leave the image bias the mean: require nearly all of each sector.
            for (sec, &(sum, n)) in sums.iter().enumerate() {
                profile[sec * nr + k] = if n as f32 >= 0.9 * *per_sector {
                    sum / n as f32
                } else {
                    f32::NAN
                };
            }
        }
    }

    /// [`Operator::sample_profiles`] around the start centre of `taps` moved by `shift` px: samples whose pixels
    /// leave the image are dropped, as there (checked one by one only when the pattern does not fit).
    fn sample_taps(&mut self, img: &GreyImage, taps: &Taps, shift: (isize, isize)) {
        let (nr, dirs) = (self.nr, self.dirs.len());
        let data = img.data();
        let w = taps.width as usize;
        let offset = shift.1 * taps.width + shift.0;
        let check = !taps.inside(shift);
        // Top-left pixels (at the start centre) whose 2 × 2 block, moved by the shift, lies inside the image.
        let (columns, rows) = (
            (-shift.0) as i32..(taps.width - 1 - shift.0) as i32,
            (-shift.1) as i32..(taps.height - 1 - shift.1) as i32,
        );
        let sectors = self.sector_dirs.len();
        for k in 0..nr {
            let row = &taps.taps[k * dirs..(k + 1) * dirs];
            for (sec, range) in self.sector_dirs.iter().enumerate() {
                let sector = &row[range.clone()];
                // Per sector too: a sector inside the image takes the unchecked sum even when others leave it.
                let (sum, n) = if check && !taps.fits(taps.sector_extent[k * sectors + sec], shift)
                {
                    let first = k * dirs + range.start;
                    let inside = |t: &usize| {
                        columns.contains(&taps.column[first + t])
                            && rows.contains(&taps.row[first + t])
                    };
                    (0..sector.len())
                        .filter(inside)
                        .fold((0.0f32, 0u32), |(sum, n), t| {
                            (sum + bilinear(data, w, sector[t], offset), n + 1)
                        })
                } else {
                    // Four partial sums: the additions do not wait on each other.
                    let mut sums = [0.0f32; 4];
                    let mut chunks = sector.chunks_exact(4);
                    for chunk in &mut chunks {
                        for (acc, &tap) in sums.iter_mut().zip(chunk) {
                            *acc += bilinear(data, w, tap, offset);
                        }
                    }
                    let rest: f32 = chunks
                        .remainder()
                        .iter()
                        .map(|&tap| bilinear(data, w, tap, offset))
                        .sum();
                    (
                        (sums[0] + sums[1]) + (sums[2] + sums[3]) + rest,
                        sector.len() as u32,
                    )
                };
                self.profile[sec * nr + k] = if n as f32 >= 0.9 * self.per_sector {
                    sum / n as f32
                } else {
                    f32::NAN
                };
            }
        }
    }

    /// The Gaussian-smoothed radial derivative of every sector's profile, away from the ends of the radius range.
    fn differentiate(&mut self) {
        let Self {
            nr,
            dr_px,
            half,
            kernel,
            ksum,
            profile,
            smoothed,
            scores,
            ..
        } = self;
        let (nr, h, scale) = (*nr, *half, 2.0 * *dr_px * *ksum);
        for sec in 0..scores.len() {
            let p = &profile[sec * nr..(sec + 1) * nr];
            let out = &mut smoothed[sec * nr..(sec + 1) * nr];
            // Gaussian-smoothed central difference: Σ_j g_j·(p[k+j−h+1] − p[k+j−h−1]) / 2dr.
            for (k, o) in out
                .iter_mut()
                .enumerate()
                .take(nr.saturating_sub(h + 1))
                .skip(h + 1)
            {
                let acc: f32 = kernel
                    .iter()
                    .enumerate()
                    .map(|(j, &kv)| kv * (p[k + j + 1 - h] - p[k + j - 1 - h]))
                    .sum();
                *o = acc / scale;
            }
        }
    }

    /// The first radius not below `r_floor` with the best mean step of the `keep` strongest sectors, and that step.
    fn best_radius(&mut self, r_floor: f32) -> Option<(f32, f32)> {
        let (nr, keep, h) = (self.nr, self.keep, self.half);
        let mut best: Option<(f32, f32)> = None;
        for k in h + 1..nr.saturating_sub(h + 1) {
            if self.radii_px.0 + (k as f32) * self.dr_px < r_floor {
                continue;
            }
            for (sec, sc) in self.scores.iter_mut().enumerate() {
                let v = self.smoothed[sec * nr + k];
                *sc = if v.is_finite() { v } else { f32::NEG_INFINITY };
            }
            self.scores.sort_unstable_by(|a, b| b.total_cmp(a));
            let s = self.scores[..keep].iter().sum::<f32>() / keep as f32;
            if s.is_finite() && best.is_none_or(|(b, _)| s > b) {
                best = Some((s, self.radii_px.0 + k as f32 * self.dr_px));
            }
        }
        best
    }
}

/// The smallest and the largest of `values` (empty: an empty range).
fn min_max(values: &[i32]) -> (isize, isize) {
    values
        .iter()
        .fold((isize::MAX, isize::MIN), |(lo, hi), &v| {
            (lo.min(v as isize), hi.max(v as isize))
        })
}

/// The bilinear sample of `tap` moved by `offset` pixels in `data`, rows of `w`.
#[inline(always)]
fn bilinear(data: &[f32], w: usize, tap: Tap, offset: isize) -> f32 {
    let i = (tap.index + offset) as usize;
    // One bounds check for the 2 × 2 block: the four reads are within the slice's known length.
    let block = &data[i..i + w + 2];
    let (top, bottom) = ([block[0], block[1]], [block[w], block[w + 1]]);
    let t = top[0] + (top[1] - top[0]) * tap.fx;
    let b = bottom[0] + (bottom[1] - bottom[0]) * tap.fx;
    t + (b - t) * tap.fy
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth, non-symmetric test image: every bilinear weight matters.
    fn texture(w: usize, h: usize) -> GreyImage {
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                0.5 + 0.3 * (0.37 * x + 0.11 * y).sin() * (0.23 * y - 0.05 * x).cos()
            })
            .collect();
        GreyImage::new(w, h, data).unwrap()
    }

    fn search(sectors: usize, keep: usize) -> CircleSearch {
        CircleSearch {
            centre_reach_px: 3.0,
            centre_step_px: 1.0,
            radii_px: (20.0, 31.0),
            arcs: Arcs::Full,
            enclose: None,
            directions: 100,
            dr_px: 0.5,
            smoothing_px: 1.0,
            sectors,
            keep,
        }
    }

    #[test]
    fn the_precomputed_samples_equal_bilinear_sampling_at_every_shift() {
        let img = texture(90, 80);
        let start = Circle {
            x: 44.3,
            y: 39.7,
            r: 25.0,
        };
        for (sectors, keep) in [(1, 1), (16, 11), (7, 3)] {
            let mut op = Operator::new(&search(sectors, keep));
            let taps = Taps::new(&op, &img, start);
            for shift in [(0, 0), (3, -2), (-3, 3), (-25, 0), (0, 20), (22, -20)] {
                op.sample_taps(&img, &taps, shift);
                let fast = op.profile.clone();
                op.sample_profiles(&img, start.x + shift.0 as f32, start.y + shift.1 as f32);
                let mut dropped = 0;
                for (a, b) in fast.iter().zip(&op.profile) {
                    dropped += usize::from(b.is_nan());
                    assert!(
                        (a - b).abs() < 1e-5 || (a.is_nan() && b.is_nan()),
                        "{a} against {b}"
                    );
                }
                // Only shifts that leave the image drop sectors' radii, and the far ones do.
                assert!(dropped == 0 || !taps.inside(shift));
                assert!(dropped > 0 || shift.0.abs().max(shift.1.abs()) < 20);
            }
        }
    }

    #[test]
    fn samples_that_would_leave_the_image_are_not_taken_from_the_taps() {
        let img = texture(60, 60);
        let op = Operator::new(&search(1, 1));
        let taps = Taps::new(
            &op,
            &img,
            Circle {
                x: 30.0,
                y: 30.0,
                r: 25.0,
            },
        );
        // Radii up to 31 px around (30, 30): inside 60 × 60 only without a shift.
        assert!(!taps.inside((0, 0)));
        let img = texture(70, 70);
        let taps = Taps::new(
            &op,
            &img,
            Circle {
                x: 35.0,
                y: 35.0,
                r: 25.0,
            },
        );
        assert!(taps.inside((0, 0)) && taps.inside((1, 1)) && !taps.inside((4, 0)));
    }

    #[test]
    fn finds_a_dark_disk_near_the_edge_and_in_the_middle() {
        for (cx, cy) in [(60.4, 55.2), (30.6, 29.0)] {
            let (w, h) = (120, 110);
            let data = (0..w * h)
                .map(|i| {
                    let (x, y) = ((i % w) as f32 - cx, (i / w) as f32 - cy);
                    if (x * x + y * y).sqrt() < 24.5 {
                        0.1
                    } else {
                        0.7
                    }
                })
                .collect();
            let img = GreyImage::new(w, h, data).unwrap().blurred(1.0);
            let start = Circle {
                x: cx.round() + 2.0,
                y: cy.round() - 1.0,
                r: 26.0,
            };
            let (c, step) = integro_differential(&img, start, &search(16, 11));
            assert!(step > 0.1, "step {step}");
            assert!((c.x - cx).abs() <= 1.0 && (c.y - cy).abs() <= 1.0, "{c:?}");
            assert!((c.r - 24.5).abs() <= 1.0, "{c:?}");
        }
    }

    /// A disc whose centre lies between the grid's whole-pixel steps: the grid alone can only be within half a step
    /// of it, the parabola through the scores places it closer.
    #[test]
    fn the_centre_is_found_between_the_grid_steps() {
        let mut worst: f32 = 0.0;
        for (cx, cy) in [(60.3, 55.7), (59.6, 54.4), (60.45, 55.05), (60.0, 55.5)] {
            let (w, h) = (120, 110);
            let data = (0..w * h)
                .map(|i| {
                    // The disc's coverage of each pixel, 8 × 8 subsamples: an edge at sub-pixel positions.
                    let (px, py) = ((i % w) as f32, (i / w) as f32);
                    let inside = (0..64)
                        .filter(|k| {
                            let (x, y) = (
                                px + ((k % 8) as f32 + 0.5) / 8.0 - 0.5 - cx,
                                py + ((k / 8) as f32 + 0.5) / 8.0 - 0.5 - cy,
                            );
                            (x * x + y * y).sqrt() < 24.5
                        })
                        .count() as f32
                        / 64.0;
                    0.7 - 0.6 * inside
                })
                .collect();
            let img = GreyImage::new(w, h, data).unwrap().blurred(1.0);
            let start = Circle {
                x: 60.0,
                y: 55.0,
                r: 26.0,
            };
            let (c, _) = integro_differential(&img, start, &search(16, 11));
            worst = worst.max((c.x - cx).abs()).max((c.y - cy).abs());
        }
        assert!(worst <= 0.2, "centre off by up to {worst} px");
    }
}
