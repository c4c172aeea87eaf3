//! Segmentation: pupil and limbus circles (centres by a gradient-directed circular Hough transform, radii and centres
//! refined by Daugman's integro-differential operator, the paper's Eq. 1), upper and lower eyelids (parabolas
//! found by the same operator along curves), and masks of eyelashes and specular reflections.

use serde::Serialize;

use crate::error::{IrisError, Result};
use wfiris_image::{rubber_sheet_point, GreyImage};
pub use wfiris_image::{Circle, Eyelid};

/// Image quality of one segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quality {
    /// Fraction of the iris annulus not covered by eyelids, lashes or reflections.
    pub usable_iris_fraction: f32,
    pub pupil_iris_ratio: f32,
    /// Mean |Laplacian| over usable iris pixels divided by their standard deviation (higher is sharper).
    pub sharpness: f32,
    /// Michelson contrast between iris and pupil.
    pub contrast: f32,
    pub iris_diameter_px: f32,
}

/// Noise-mask flags per pixel.
pub const MASK_LASH: u8 = 1;
pub const MASK_SPECULAR: u8 = 2;

/// Everything segmentation found in one image.
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    pub pupil: Circle,
    pub limbus: Circle,
    pub upper_lid: Option<Eyelid>,
    pub lower_lid: Option<Eyelid>,
    /// Per pixel of the image: [`MASK_LASH`] | [`MASK_SPECULAR`], 0 elsewhere.
    pub noise: Vec<u8>,
    pub width: usize,
    pub quality: Quality,
}

impl Segmentation {
    /// True where (x, y) is iris texture usable for coding: inside the annulus, between the eyelids, not a lash or a
    /// reflection.
    pub fn usable(&self, x: f32, y: f32) -> bool {
        if let Some(lid) = &self.upper_lid {
            if y < lid.y_at(x) {
                return false;
            }
        }
        if let Some(lid) = &self.lower_lid {
            if y > lid.y_at(x) {
                return false;
            }
        }
        if !(x >= -0.5 && y >= -0.5) {
            return false;
        }
        let (xi, yi) = ((x + 0.5) as usize, (y + 0.5) as usize);
        if xi >= self.width {
            return false;
        }
        match self.noise.get(yi * self.width + xi) {
            Some(&flags) => flags == 0,
            None => false,
        }
    }
}

/// Segmentation settings. The defaults scale with the image: radii are fractions of its shorter side.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(default)]
pub struct SegmentConfig {
    /// Smallest and largest pupil radius, as fractions of the image's shorter side.
    pub pupil_radius_frac: (f32, f32),
    /// Largest limbus radius, fraction of the shorter side.
    pub max_limbus_radius_frac: f32,
    /// Limbus/pupil radius ratio range searched.
    pub limbus_pupil_ratio: (f32, f32),
    /// Blur applied before gradients, px (at the working scale).
    pub blur_sigma_px: f32,
    /// Images whose shorter side exceeds this are searched at a reduced scale first.
    pub working_side_px: usize,
    /// Lashes: darker than the iris median by this many robust standard deviations.
    pub lash_sigmas: f32,
    /// Reflections: brighter than the iris median by this many robust standard deviations.
    pub specular_sigmas: f32,
    /// Refuse images whose usable iris fraction is below this.
    pub min_usable_fraction: f32,
}

impl Default for SegmentConfig {
    fn default() -> Self {
        Self {
            pupil_radius_frac: (0.03, 0.25),
            max_limbus_radius_frac: 0.62,
            limbus_pupil_ratio: (1.45, 6.0),
            blur_sigma_px: 1.5,
            working_side_px: 360,
            lash_sigmas: 3.0,
            specular_sigmas: 4.0,
            min_usable_fraction: 0.25,
        }
    }
}

struct Gradients {
    w: usize,
    h: usize,
    gx: Vec<f32>,
    gy: Vec<f32>,
    mag: Vec<f32>,
}

fn sobel(img: &GreyImage) -> Gradients {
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

fn percentile(values: &mut [f32], q: f32) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = ((values.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize;
    let (_, v, _) = values.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *v
}

/// A dark, round, compact region: the pupil's first estimate.
fn dark_blob(img: &GreyImage, r_min: f32, r_max: f32) -> Option<Circle> {
    let (w, h) = (img.width(), img.height());
    let mut sorted: Vec<f32> = img.data().iter().step_by(3).copied().collect();
    let lo = percentile(&mut sorted, 0.005);
    let median = percentile(&mut sorted, 0.5);
    for frac in [0.2f32, 0.3, 0.45] {
        let t = lo + frac * (median - lo);
        let dark: Vec<bool> = img.data().iter().map(|&v| v < t).collect();
        let mut label = vec![0u32; w * h];
        let mut best: Option<(f32, Circle)> = None;
        let mut next = 0u32;
        let mut stack = Vec::new();
        for start in 0..w * h {
            if !dark[start] || label[start] != 0 {
                continue;
            }
            next += 1;
            label[start] = next;
            stack.push(start);
            let (mut n, mut sx, mut sy) = (0usize, 0f64, 0f64);
            let (mut x0, mut x1, mut y0, mut y1) = (w, 0, h, 0);
            while let Some(i) = stack.pop() {
                let (x, y) = (i % w, i / w);
                n += 1;
                sx += x as f64;
                sy += y as f64;
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
                let mut push = |j: usize| {
                    if dark[j] && label[j] == 0 {
                        label[j] = next;
                        stack.push(j);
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
            let (bw, bh) = ((x1 - x0 + 1) as f32, (y1 - y0 + 1) as f32);
            let r_eq = (n as f32 / std::f32::consts::PI).sqrt();
            let fill = n as f32 / (std::f32::consts::PI * bw * bh / 4.0);
            let aspect = bw.min(bh) / bw.max(bh);
            let touches_border = x0 == 0 || y0 == 0 || x1 + 1 == w || y1 + 1 == h;
            if r_eq < r_min || r_eq > r_max || fill < 0.55 || aspect < 0.55 || touches_border {
                continue;
            }
            let score = n as f32 * fill * aspect;
            let c = Circle {
                x: (sx / n as f64) as f32,
                y: (sy / n as f64) as f32,
                r: (bw.max(bh) / 2.0).max(r_eq),
            };
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, c));
            }
        }
        if let Some((_, c)) = best {
            return Some(c);
        }
    }
    None
}

/// Which arcs a circle search looks at, as (start, end) angles in radians, image coordinates (y down).
#[derive(Clone, Copy)]
enum Arcs {
    Full,
    /// The left and right sides of the iris, avoiding the eyelids.
    Lateral,
}

impl Arcs {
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

/// Gradient-directed circular Hough transform: edge pixels vote for centres at p − r·ĝ (the darker side), for
/// radii in `radii`, centres within `centre_window` of `around`. Returns the best circle.
#[allow(clippy::too_many_arguments)]
fn hough(
    grad: &Gradients,
    around: (f32, f32),
    centre_window: f32,
    radii: (f32, f32),
    edge_threshold: f32,
    accept: impl Fn(f32, f32, f32, f32) -> bool,
) -> Option<(Circle, f32)> {
    let win = centre_window.ceil() as isize;
    let side = (2 * win + 1) as usize;
    // Radius bins of about 1 px for pupils, coarser for wide limbus ranges (≤ 64 bins).
    let r_step = ((radii.1 - radii.0) / 64.0).max(1.0);
    let nr = ((radii.1 - radii.0) / r_step).ceil().max(1.0) as usize + 1;
    let mut acc = vec![0.0f32; side * side * nr];
    let reach = radii.1 + centre_window;
    let (ax, ay) = around;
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
            let k0 = (((dist - 1.5 * centre_window - radii.0) / r_step)
                .floor()
                .max(0.0)) as usize;
            let k1 =
                ((((dist + 1.5 * centre_window - radii.0) / r_step).ceil()) as usize + 1).min(nr);
            for k in k0..k1 {
                let r = radii.0 + k as f32 * r_step;
                let cx = x as f32 - r * ux - ax;
                let cy = y as f32 - r * uy - ay;
                let (ix, iy) = (cx.round() as isize + win, cy.round() as isize + win);
                if ix < 0 || iy < 0 || ix >= side as isize || iy >= side as isize {
                    continue;
                }
                // Normalise by r so that large circles do not win by their length alone.
                acc[(iy as usize * side + ix as usize) * nr + k] += m / r.max(1.0);
            }
        }
    }
    // Smooth over 3 radii and 3×3 centres (separable box sums), then take the peak.
    let idx = |ix: usize, iy: usize, k: usize| (iy * side + ix) * nr + k;
    let mut tmp = vec![0.0f32; acc.len()];
    for cell in 0..side * side {
        let row = &acc[cell * nr..(cell + 1) * nr];
        let out = &mut tmp[cell * nr..(cell + 1) * nr];
        for k in 1..nr.saturating_sub(1) {
            out[k] = row[k - 1] + row[k] + row[k + 1];
        }
    }
    for iy in 0..side {
        for ix in 1..side - 1 {
            for k in 0..nr {
                acc[idx(ix, iy, k)] =
                    tmp[idx(ix - 1, iy, k)] + tmp[idx(ix, iy, k)] + tmp[idx(ix + 1, iy, k)];
            }
        }
    }
    let mut best = (0.0f32, 0usize, 0usize, 0usize);
    for iy in 1..side.saturating_sub(1) {
        for ix in 1..side - 1 {
            for k in 1..nr.saturating_sub(1) {
                let s = acc[idx(ix, iy - 1, k)] + acc[idx(ix, iy, k)] + acc[idx(ix, iy + 1, k)];
                if s > best.0 {
                    best = (s, ix, iy, k);
                }
            }
        }
    }
    if best.0 <= 0.0 {
        return None;
    }
    Some((
        Circle {
            x: ax + best.1 as f32 - win as f32,
            y: ay + best.2 as f32 - win as f32,
            r: radii.0 + best.3 as f32 * r_step,
        },
        best.0,
    ))
}

/// Daugman's integro-differential operator (the paper's Eq. 1): the centre (within ±`centre_reach` px of `start`, in
/// `step` px) and radius (in `radii`) maximising the Gaussian-smoothed radial derivative of the mean intensity on
/// the circle, with the brighter side outside. With `sectors` = (n, keep) the circle is split into n sectors, each
/// differentiated on its own, and the score is the mean of the `keep` strongest: occluded sectors (eyelids, lashes)
/// drop out instead of blurring the step. Returns the circle and its score.
#[allow(clippy::too_many_arguments)]
fn integro_differential(
    img: &GreyImage,
    start: Circle,
    centre_reach: f32,
    step: f32,
    radii: (f32, f32),
    arcs: Arcs,
    enclose: Option<Circle>,
    (directions, dr): (usize, f32),
    (sectors, keep): (usize, usize),
) -> (Circle, f32) {
    let dirs = arcs.angles(directions);
    let sectors = sectors.clamp(1, dirs.len());
    let keep = keep.clamp(1, sectors);
    let sector_of: Vec<usize> = (0..dirs.len()).map(|i| i * sectors / dirs.len()).collect();
    let per_sector = dirs.len() as f32 / sectors as f32;
    let nr = ((radii.1 - radii.0) / dr).ceil().max(3.0) as usize + 1;
    let steps = (centre_reach / step).round() as isize;
    let sigma = 1.0 / dr; // 1 px, in radius samples
    let kernel: Vec<f32> = (-4..=4)
        .map(|i| (-(i * i) as f32 / (2.0 * sigma * sigma)).exp())
        .collect();
    let ksum: f32 = kernel.iter().sum();
    let mut best = (f32::NEG_INFINITY, start);
    // profile[s * nr + k]: mean intensity of sector s at radius k.
    let mut profile = vec![0.0f32; sectors * nr];
    let mut sums = vec![(0.0f32, 0u32); sectors];
    let mut smoothed = vec![0.0f32; sectors * nr];
    let mut scores = vec![0.0f32; sectors];
    for sy in -steps..=steps {
        for sx in -steps..=steps {
            let (cx, cy) = (start.x + sx as f32 * step, start.y + sy as f32 * step);
            // A limbus must enclose the pupil with room for an iris: r ≥ offset + 1.3·r_pupil.
            let r_floor = enclose.map_or(f32::NEG_INFINITY, |p| {
                ((cx - p.x).powi(2) + (cy - p.y).powi(2)).sqrt() + 1.3 * p.r
            });
            for k in 0..nr {
                let r = radii.0 + k as f32 * dr;
                sums.iter_mut().for_each(|v| *v = (0.0, 0));
                for (&(c, si), &sec) in dirs.iter().zip(&sector_of) {
                    if let Some(v) = img.sample(cx + r * c, cy + r * si) {
                        sums[sec].0 += v;
                        sums[sec].1 += 1;
                    }
                }
                // Arcs that leave the image bias the mean: require nearly all of each sector.
                for (sec, &(sum, n)) in sums.iter().enumerate() {
                    profile[sec * nr + k] = if n as f32 >= 0.9 * per_sector {
                        sum / n as f32
                    } else {
                        f32::NAN
                    };
                }
            }
            for sec in 0..sectors {
                let p = &profile[sec * nr..(sec + 1) * nr];
                let out = &mut smoothed[sec * nr..(sec + 1) * nr];
                // Gaussian-smoothed central difference: Σ_j g_j·(p[k+j−3] − p[k+j−5]) / 2dr.
                for (k, o) in out
                    .iter_mut()
                    .enumerate()
                    .take(nr.saturating_sub(5))
                    .skip(5)
                {
                    let acc: f32 = kernel
                        .iter()
                        .enumerate()
                        .map(|(j, &kv)| kv * (p[k + j - 3] - p[k + j - 5]))
                        .sum();
                    *o = acc / (2.0 * dr * ksum);
                }
            }
            for k in 5..nr.saturating_sub(5) {
                if radii.0 + (k as f32) * dr < r_floor {
                    continue;
                }
                for (sec, sc) in scores.iter_mut().enumerate() {
                    let v = smoothed[sec * nr + k];
                    *sc = if v.is_finite() { v } else { f32::NEG_INFINITY };
                }
                scores.sort_unstable_by(|a, b| b.total_cmp(a));
                let s = scores[..keep].iter().sum::<f32>() / keep as f32;
                if s.is_finite() && s > best.0 {
                    best = (
                        s,
                        Circle {
                            x: cx,
                            y: cy,
                            r: radii.0 + k as f32 * dr,
                        },
                    );
                }
            }
        }
    }
    (best.1, best.0)
}

fn scaled(c: Circle, s: f32) -> Circle {
    Circle {
        x: c.x * s,
        y: c.y * s,
        r: c.r * s,
    }
}

/// Finds the eyelid parabola above (`upper`) or below the pupil that best separates iris from lid: the curve
/// maximising the mean absolute intensity step across it (Daugman's operator along parabolas). `None` when no
/// curve inside the iris steps more than the iris texture itself does.
fn find_eyelid(
    img: &GreyImage,
    pupil: Circle,
    limbus: Circle,
    upper: bool,
    texture_step: f32,
) -> Option<Eyelid> {
    let sign = if upper { -1.0f32 } else { 1.0 };
    let half_width = limbus.r * 0.9;
    let xs: Vec<f32> = (0..48)
        .map(|i| limbus.x - half_width + 2.0 * half_width * i as f32 / 47.0)
        .collect();
    let band = 2.0f32;
    let mut best: Option<(f32, Eyelid)> = None;
    // Apex from a fifth of the way out from the pupil to just past the limbus, in 1.5 px steps: closer in, the ring
    // of the collarette is as curved as a lid and out-steps it.
    let near = pupil.r + 0.2 * (limbus.r - pupil.r);
    let far = limbus.r + 4.0;
    let mut d = near;
    while d <= far {
        for k in 0..5 {
            // At the iris' sides the margin drops by up to 0.4 of the iris radius.
            let curvature = sign * -(k as f32) * 0.1 / limbus.r;
            let lid = Eyelid {
                apex_x: pupil.x,
                apex_y: pupil.y + sign * d,
                curvature,
            };
            let (mut s, mut n) = (0.0f32, 0u32);
            for &x in &xs {
                let y = lid.y_at(x);
                let inside =
                    (x - limbus.x).powi(2) + (y - limbus.y).powi(2) < (limbus.r * limbus.r);
                let in_pupil =
                    (x - pupil.x).powi(2) + (y - pupil.y).powi(2) < (pupil.r + 2.0).powi(2);
                if !inside || in_pupil {
                    continue;
                }
                let (Some(a), Some(b)) = (img.sample(x, y - band), img.sample(x, y + band)) else {
                    continue;
                };
                s += (a - b).abs();
                n += 1;
            }
            if n < 12 {
                continue;
            }
            let score = s / n as f32;
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, lid));
            }
        }
        d += 0.75;
    }
    best.filter(|(score, _)| *score > 2.5 * texture_step)
        .map(|(_, lid)| lid)
}

/// Segments an eye image. Refuses images with no dark round pupil, no limbus edge around it, or too little
/// visible iris, with the reason.
pub fn segment(img: &GreyImage, cfg: &SegmentConfig) -> Result<Segmentation> {
    let (w, h) = (img.width(), img.height());
    let side = w.min(h);
    if side < 48 {
        return Err(IrisError::refused(format!(
            "image is too small ({w}×{h} px)"
        )));
    }
    let mut sample: Vec<f32> = img.data().iter().step_by(7).copied().collect();
    let (p05, p95) = (percentile(&mut sample, 0.05), percentile(&mut sample, 0.95));
    if p95 - p05 < 0.02 {
        return Err(IrisError::refused("blank image (no contrast)"));
    }
    let factor = side.div_ceil(cfg.working_side_px).max(1);
    let work = img.downscaled(factor).blurred(cfg.blur_sigma_px);
    let s = factor as f32;
    let wside = side as f32 / s;
    let (pr_min, pr_max) = (
        cfg.pupil_radius_frac.0 * wside,
        cfg.pupil_radius_frac.1 * wside,
    );
    let grad = sobel(&work);

    // Pupil: dark blob → Hough centre and radius → integro-differential refinement at full resolution.
    let blob = dark_blob(&work, pr_min, pr_max)
        .ok_or_else(|| IrisError::refused("no pupil found (no dark, round region)"))?;
    let mut mags: Vec<f32> = grad.mag.iter().step_by(5).copied().collect();
    let edge_threshold = percentile(&mut mags, 0.80).max(1e-3);
    let radii = (
        (blob.r * 0.7).max(pr_min),
        (blob.r * 1.35 + 2.0).min(pr_max * 1.2),
    );
    let (pupil_h, _) = hough(
        &grad,
        (blob.x, blob.y),
        (blob.r * 0.4).max(3.0),
        radii,
        edge_threshold,
        |x, y, ux, uy| {
            // The gradient points from the dark pupil outwards.
            let (dx, dy) = (x - blob.x, y - blob.y);
            let d = (dx * dx + dy * dy).sqrt().max(1e-3);
            (ux * dx + uy * dy) / d > 0.7
        },
    )
    .unwrap_or((blob, 0.0));
    let full_blur = if factor > 1 {
        img.blurred(1.0)
    } else {
        work.clone()
    };
    let p0 = scaled(pupil_h, s);
    let (pupil, pupil_step) = integro_differential(
        &full_blur,
        p0,
        2.0 * s,
        1.0,
        ((p0.r - 4.0 * s).max(2.0), p0.r + 4.0 * s),
        Arcs::Full,
        None,
        (96, 0.5),
        (1, 1),
    );
    if pupil_step < 0.02 {
        return Err(IrisError::refused("pupil boundary too faint"));
    }

    // Limbus: lateral, outward-pointing edges vote; the operator refines on the lateral arcs.
    let pw = scaled(pupil, 1.0 / s);
    let lr_min = (pw.r * cfg.limbus_pupil_ratio.0).max(pw.r + 6.0);
    let lr_max = (pw.r * cfg.limbus_pupil_ratio.1).min(cfg.max_limbus_radius_frac * wside);
    if lr_max <= lr_min {
        return Err(IrisError::refused(
            "pupil too large for an iris to fit around it",
        ));
    }
    let (limbus_h, _) = hough(
        &grad,
        (pw.x, pw.y),
        (pw.r * 0.35).max(4.0),
        (lr_min, lr_max),
        edge_threshold * 0.5,
        |x, y, ux, uy| {
            let (dx, dy) = (x - pw.x, y - pw.y);
            let d = (dx * dx + dy * dy).sqrt().max(1e-3);
            ux.abs() > 0.75 && (ux * dx + uy * dy) / d > 0.6
        },
    )
    .ok_or_else(|| IrisError::refused("no limbus (iris boundary) found"))?;
    // The Hough peak gives the centre; the operator searches the whole radius range around it (texture edges
    // inside the iris can out-vote the limbus in the Hough space, not in the operator's arc averages), on a more
    // blurred image so that the texture averages out, then refines centre and radius together.
    // At half the working resolution and blurred once more, the texture averages out and the search is cheap.
    let half = work.downscaled(2).blurred(cfg.blur_sigma_px * 0.7);
    let hs = 2.0 * s;
    // Texture edges can pull the Hough centre away; the pupil centre is the other candidate (the limbus is nearly
    // concentric with it), and the operator's step decides between them.
    let ph = scaled(pw, 0.5);
    let coarse = [scaled(limbus_h, 0.5), ph]
        .into_iter()
        .map(|c| {
            integro_differential(
                &half,
                c,
                2.0,
                1.0,
                (lr_min / 2.0, lr_max / 2.0),
                Arcs::Lateral,
                Some(ph),
                (48, 1.0),
                (1, 1),
            )
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(c, _)| c)
        .expect("two candidates");
    let l0 = scaled(coarse, hs);
    let (mut limbus, limbus_step) = integro_differential(
        &full_blur,
        l0,
        3.0 * s,
        1.0,
        (
            (l0.r - 4.0 * s).max(pupil.r * cfg.limbus_pupil_ratio.0),
            l0.r + 4.0 * s,
        ),
        Arcs::Full,
        Some(pupil),
        (128, 0.5),
        (16, 11),
    );
    // The limbus must enclose the pupil.
    let offset = ((limbus.x - pupil.x).powi(2) + (limbus.y - pupil.y).powi(2)).sqrt();
    if offset + pupil.r + 2.0 > limbus.r {
        limbus = Circle {
            x: pupil.x,
            y: pupil.y,
            r: limbus.r.max(pupil.r * cfg.limbus_pupil_ratio.0),
        };
    }
    if limbus_step < 0.004 {
        return Err(IrisError::refused("limbus (iris boundary) too faint"));
    }

    // Iris statistics over the annulus, for lid, lash and reflection thresholds.
    let mut iris_vals = Vec::new();
    let mut steps = Vec::new();
    let mut pupil_vals = Vec::new();
    for k in 0..720 {
        let t = (k as f32 * 0.5).to_radians();
        let (c, si) = (t.cos(), t.sin());
        for j in 0..12 {
            let (x, y) = rubber_sheet_point(pupil, limbus, c, si, 0.15 + 0.7 * j as f32 / 11.0);
            if let (Some(v), Some(v2)) = (full_blur.sample(x, y), full_blur.sample(x, y + 3.0)) {
                iris_vals.push(v);
                steps.push((v - v2).abs());
            }
        }
        if let Some(v) = img.sample(pupil.x + 0.5 * pupil.r * c, pupil.y + 0.5 * pupil.r * si) {
            pupil_vals.push(v);
        }
    }
    let iris_median = percentile(&mut iris_vals.clone(), 0.5);
    let mut dev: Vec<f32> = iris_vals.iter().map(|v| (v - iris_median).abs()).collect();
    let iris_sigma = (1.4826 * percentile(&mut dev, 0.5)).max(0.01);
    let texture_step = percentile(&mut steps, 0.5);
    let pupil_level = percentile(&mut pupil_vals, 0.5);

    let lid = |upper: bool| {
        find_eyelid(
            &half,
            scaled(pupil, 1.0 / hs),
            scaled(limbus, 1.0 / hs),
            upper,
            texture_step,
        )
        .map(|l| Eyelid {
            apex_x: l.apex_x * hs,
            apex_y: l.apex_y * hs,
            curvature: l.curvature / hs,
        })
    };
    let (upper_lid, lower_lid) = (lid(true), lid(false));

    // Lashes and reflections inside the limbus.
    let lash_t = (iris_median - cfg.lash_sigmas * iris_sigma).max(pupil_level + 0.02);
    let spec_t = (iris_median + cfg.specular_sigmas * iris_sigma).min(0.98);
    let mut noise = vec![0u8; w * h];
    let (bx0, bx1) = (
        (limbus.x - limbus.r).floor().max(0.0) as usize,
        ((limbus.x + limbus.r).ceil() as usize).min(w - 1),
    );
    let (by0, by1) = (
        (limbus.y - limbus.r).floor().max(0.0) as usize,
        ((limbus.y + limbus.r).ceil() as usize).min(h - 1),
    );
    let mut specular = Vec::new();
    for y in by0..=by1 {
        for x in bx0..=bx1 {
            let v = img.at(x, y);
            if v < lash_t {
                noise[y * w + x] |= MASK_LASH;
            } else if v > spec_t {
                specular.push((x, y));
            }
        }
    }
    for (x, y) in specular {
        for yy in y.saturating_sub(2)..=(y + 2).min(h - 1) {
            for xx in x.saturating_sub(2)..=(x + 2).min(w - 1) {
                noise[yy * w + xx] |= MASK_SPECULAR;
            }
        }
    }

    let mut seg = Segmentation {
        pupil,
        limbus,
        upper_lid,
        lower_lid,
        noise,
        width: w,
        quality: Quality {
            usable_iris_fraction: 0.0,
            pupil_iris_ratio: pupil.r / limbus.r,
            sharpness: 0.0,
            contrast: (iris_median - pupil_level) / (iris_median + pupil_level).max(1e-3),
            iris_diameter_px: 2.0 * limbus.r,
        },
    };
    let (mut usable, mut total, mut lap, mut sum, mut sum2) =
        (0usize, 0usize, 0.0f64, 0.0f64, 0.0f64);
    for y in by0.max(1)..by1.min(h - 2) {
        for x in bx0.max(1)..bx1.min(w - 2) {
            let (fx, fy) = (x as f32, y as f32);
            let dl = ((fx - limbus.x).powi(2) + (fy - limbus.y).powi(2)).sqrt();
            let dp = ((fx - pupil.x).powi(2) + (fy - pupil.y).powi(2)).sqrt();
            if dl > limbus.r || dp < pupil.r {
                continue;
            }
            total += 1;
            if seg.usable(fx, fy) {
                usable += 1;
                let v = img.at(x, y) as f64;
                let l = 4.0 * v
                    - (img.at(x - 1, y) + img.at(x + 1, y) + img.at(x, y - 1) + img.at(x, y + 1))
                        as f64;
                lap += l.abs();
                sum += v;
                sum2 += v * v;
            }
        }
    }
    let frac = usable as f32 / total.max(1) as f32;
    let std = if usable > 1 {
        ((sum2 / usable as f64) - (sum / usable as f64).powi(2))
            .max(0.0)
            .sqrt()
    } else {
        0.0
    };
    seg.quality.usable_iris_fraction = frac;
    seg.quality.sharpness = if std > 0.0 {
        (lap / usable.max(1) as f64 / std) as f32
    } else {
        0.0
    };
    if frac < cfg.min_usable_fraction {
        return Err(IrisError::refused(format!(
            "only {:.0} % of the iris is visible (eyelids, lashes, reflections)",
            100.0 * frac
        )));
    }
    Ok(seg)
}
