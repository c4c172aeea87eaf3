//! Dark blobs: connected regions below an intensity threshold, scored by how much they look like a pupil.

use super::gradients::percentile_pair;
use wfiris_image::Circle;
use wfiris_image::GreyImage;

/// A dark, round, compact region: the pupil's first estimate. Thresholds at 20, 30 and 45 % of the way from the
/// darkest pixels (0.5th percentile) to the median, and returns the best region of the first that has one.
pub(super) fn dark_blob(img: &GreyImage, r_min_px: f32, r_max_px: f32) -> Option<Circle> {
    let sample: Vec<f32> = img.data().iter().step_by(3).copied().collect();
    let (lo, median) = percentile_pair(&sample, 0.005, 0.5);
    [0.2f32, 0.3, 0.45].into_iter().find_map(|frac| {
        let t = lo + frac * (median - lo);
        roundest_region(img, t, r_min_px, r_max_px)
    })
}

/// Of the 4-connected regions darker than `threshold`, the pupil-sized one clear of the border with the largest
/// area × fill × aspect.
fn roundest_region(
    img: &GreyImage,
    threshold: f32,
    r_min_px: f32,
    r_max_px: f32,
) -> Option<Circle> {
    let (w, h) = (img.width(), img.height());
    let mut regions = Labeller {
        w,
        h,
        dark: img.data().iter().map(|&v| v < threshold).collect(),
        label: vec![0u32; w * h],
        stack: Vec::new(),
    };
    let mut best: Option<(f32, Circle)> = None;
    let mut next = 0u32;
    for start in 0..w * h {
        if !regions.dark[start] || regions.label[start] != 0 {
            continue;
        }
        next += 1;
        let region = regions.flood(start, next);
        let Some((score, c)) = region.as_pupil(w, h, r_min_px, r_max_px) else {
            continue;
        };
        if best.is_none_or(|(s, _)| score > s) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c)
}

/// Connected-component labelling of a binary image by flood fill.
struct Labeller {
    w: usize,
    h: usize,
    dark: Vec<bool>,
    /// Region number per pixel, 0 while unvisited.
    label: Vec<u32>,
    stack: Vec<usize>,
}

impl Labeller {
    /// Labels the region of `start` as `id` and measures it.
    fn flood(&mut self, start: usize, id: u32) -> Region {
        let (w, h) = (self.w, self.h);
        self.label[start] = id;
        self.stack.push(start);
        let mut r = Region {
            n: 0,
            sx: 0.0,
            sy: 0.0,
            x0: w,
            x1: 0,
            y0: h,
            y1: 0,
        };
        while let Some(i) = self.stack.pop() {
            let (x, y) = (i % w, i / w);
            r.n += 1;
            r.sx += x as f64;
            r.sy += y as f64;
            r.x0 = r.x0.min(x);
            r.x1 = r.x1.max(x);
            r.y0 = r.y0.min(y);
            r.y1 = r.y1.max(y);
            let mut push = |j: usize| {
                if self.dark[j] && self.label[j] == 0 {
                    self.label[j] = id;
                    self.stack.push(j);
                }
            };
            if x > 0 {
                push(i - 1);
            }
            if x + 1 < w {
                push(i + 1);
            }
            if y > 0 {
                push(i - w);
            }
            if y + 1 < h {
                push(i + w);
            }
        }
        r
    }
}

/// Pixel count, coordinate sums and inclusive bounding box of one region.
struct Region {
    n: usize,
    sx: f64,
    sy: f64,
    x0: usize,
    x1: usize,
    y0: usize,
    y1: usize,
}

impl Region {
    /// The region's score and circle if it could be a pupil in a `w` × `h` image: equivalent radius in range, at
    /// least 55 % of its bounding ellipse filled, aspect ≥ 0.55, not touching the border.
    fn as_pupil(&self, w: usize, h: usize, r_min_px: f32, r_max_px: f32) -> Option<(f32, Circle)> {
        let n = self.n;
        let (bw, bh) = (
            (self.x1 - self.x0 + 1) as f32,
            (self.y1 - self.y0 + 1) as f32,
        );
        let r_eq = (n as f32 / std::f32::consts::PI).sqrt();
        let fill = n as f32 / (std::f32::consts::PI * bw * bh / 4.0);
        let aspect = bw.min(bh) / bw.max(bh);
        let touches_border = self.x0 == 0 || self.y0 == 0 || self.x1 + 1 == w || self.y1 + 1 == h;
        if r_eq < r_min_px || r_eq > r_max_px || fill < 0.55 || aspect < 0.55 || touches_border {
            return None;
        }
        let score = n as f32 * fill * aspect;
        let c = Circle {
            x: (self.sx / n as f64) as f32,
            y: (self.sy / n as f64) as f32,
            r: (bw.max(bh) / 2.0).max(r_eq),
        };
        Some((score, c))
    }
}
