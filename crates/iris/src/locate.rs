//! Eyes found in a whole frame: the paper's first step, "locate the eye in the field of view" (Sec. 3.A), before
//! segmentation.
//!
//! [`locate_eyes`] searches a frame of any size for up to [`LocateConfig::max_eyes`] eyes whose limbus radius lies
//! in [`LocateConfig::iris_radius_px`] (for a camera: the human iris diameters × its magnification over its range of
//! distances / the pixel pitch). Candidates come from a gradient-directed circular Hough transform of the whole frame
//! at a scale where the smallest iris is ≈ 12 px across its radius: each edge pixel votes, 1/r per radius, for the
//! centres its gradient points away from, so the concentric pupil and limbus of an eye pile their votes on one
//! centre whatever their size. Each candidate is then *verified* by segmenting a window around it, and the window
//! re-framed on the limbus found and segmented again (a window centred on the eye even at the frame's edge, past
//! which its crop repeats the edge's pixels: the segmenter is made for centred eyes), and the segmentation must then look like an eye by the ISO/IEC
//! 29794-6 metrics of [`LocateConfig::eye_policy`] (a pupil darker than its iris, in proportion to it): a brow, a
//! nostril or a frame with no eye is refused there. The result is the [`FoundEye`]s, each with its [`Window`],
//! [`Segmentation`] and [`IsoQuality`]; none is "no eye".
//!
//! ```
//! use wfiris_iris::locate::{locate_eyes, LocateConfig};
//! use wfiris_iris::GreyImage;
//! use wfiris_synth::periocular::{render_face, Face, FaceFrame, HeadPose};
//! use wfiris_synth::SceneConfig;
//!
//! let face = Face::new(2005, 2);
//! let frame = FaceFrame { width: 960, height: 480, px_per_mm: 8.0 };
//! let (img, truth) = render_face(&face, 1, &HeadPose::default(), &frame, &SceneConfig::default());
//! let found = locate_eyes(&img, &LocateConfig::for_iris_radius_px(35.0, 60.0)).unwrap();
//! assert_eq!(found.len(), 2);
//! for (eye, placed) in found.iter().zip(&truth.eyes) {
//!     let (l, t) = (eye.limbus, placed.truth.limbus);
//!     assert!((l.x - t.x).hypot(l.y - t.y) < 3.0 && (l.r / t.r - 1.0).abs() < 0.05);
//! }
//! // A frame with no eye in it: no eye, not an error.
//! assert!(locate_eyes(&GreyImage::filled(960, 480, 0.6), &LocateConfig::default()).unwrap().is_empty());
//! ```

use crate::error::{IrisError, Result};
use crate::segment::gradients::{percentile, sobel};
use crate::segment::{
    iso_quality, margin_adequacy_pct, remeasure_texture, segment, sharpness_pct, sharpness_power,
    IsoQuality, QualityPolicy, SegmentConfig, Segmentation, MASK_OUTSIDE,
};
use serde::Serialize;
use wfiris_image::{Circle, GreyImage};

/// Largest frame searched, px (a 64-megapixel frame; the search's memory is a few times the frame's).
pub const MAX_FRAME_PX: usize = 64 << 20;
/// The widest range of limbus radii one search may cover (its largest radius over its smallest).
pub const MAX_RADIUS_RATIO: f32 = 16.0;
/// The widest range one pass of the Hough transform covers: wider ranges are searched in bands of at most this
/// ratio, each at its own coarse scale and window (the segmenter's window is framed for a band's largest radius).
pub const BAND_RADIUS_RATIO: f32 = 4.0;
/// Most candidates verified per frame.
pub const MAX_CANDIDATES: usize = 64;
/// Coarse-scale px the smallest iris radius is searched at.
const COARSE_RADIUS_PX: f32 = 12.0;
/// A segmentation window's width and height, in limbus radii: the framing of CASIA-IrisV1's 320 × 280 images, whose
/// iris radius is ≈ 105 px, which the segmenter's settings are made for.
const WINDOW_RADII: (f32, f32) = (3.1, 2.7);

/// How the whole frame is searched.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LocateConfig {
    /// The smallest and largest limbus radius an eye can have in the frame, px.
    pub iris_radius_px: (f32, f32),
    /// Most eyes returned (2: a face).
    pub max_eyes: usize,
    /// How many of the Hough transform's strongest centres are verified by segmentation.
    pub candidates: usize,
    /// The segmentation of each candidate's window.
    pub segment: SegmentConfig,
    /// What a verified candidate's segmentation must pass to be an eye ([`LocateConfig::eye_policy`] by default).
    pub policy: QualityPolicy,
}

impl Default for LocateConfig {
    /// Irises of 40–160 px radius (an iris camera's sampling, ISO/IEC 19794-6: ≥ 200 px across is good, ≥ 150
    /// acceptable, 100 marginal), two eyes, eight candidates.
    fn default() -> Self {
        Self::for_iris_radius_px(40.0, 160.0)
    }
}

impl LocateConfig {
    /// Searches for irises of `min`–`max` px radius, with the other settings at their defaults.
    pub fn for_iris_radius_px(min: f32, max: f32) -> Self {
        Self {
            iris_radius_px: (min, max),
            max_eyes: 2,
            candidates: 8,
            segment: SegmentConfig::default(),
            policy: Self::eye_policy(),
        }
    }

    /// The test that a segmented candidate is an eye: the limits ISO/IEC 29794-6:2015 recommends for the iris–pupil
    /// contrast (≥ 30 %, 6.2.3) and the pupil–iris ratio (20–70 %, 6.2.7), as restated in biqt-iris' README
    /// (docs/quality.md). A brow's or a nostril's "pupil" is barely darker than its "iris" (≈ 19 % in the whole-frame
    /// test, eyes ≥ 69 %); decoded eyes far from their filter's range keep ≥ 42 % (docs/quality.md).
    pub fn eye_policy() -> QualityPolicy {
        QualityPolicy {
            min_iris_pupil_contrast_pct: Some(30.0),
            min_pupil_iris_ratio_pct: Some(20.0),
            max_pupil_iris_ratio_pct: Some(70.0),
            ..QualityPolicy::none()
        }
    }

    /// Refuses radii that are not finite, positive and ordered, a range wider than [`MAX_RADIUS_RATIO`]:1, and
    /// candidate counts of 0 or above [`MAX_CANDIDATES`].
    pub fn validate(&self) -> Result<()> {
        let (lo, hi) = self.iris_radius_px;
        let bad = |field: &str, reason: String| {
            Err(IrisError::InvalidParameter {
                field: field.into(),
                reason,
            })
        };
        if !(lo.is_finite() && hi.is_finite() && lo >= 8.0 && hi >= lo) {
            return bad(
                "iris_radius_px",
                format!("must be finite, at least 8 px and ordered (got {lo}–{hi})"),
            );
        }
        if hi > MAX_RADIUS_RATIO * lo {
            return bad(
                "iris_radius_px",
                format!("{lo}–{hi} px spans more than {MAX_RADIUS_RATIO}:1"),
            );
        }
        if self.max_eyes == 0 {
            return bad("max_eyes", "must be at least 1".into());
        }
        if self.candidates == 0 || self.candidates > MAX_CANDIDATES {
            return bad(
                "candidates",
                format!("must be 1 to {MAX_CANDIDATES} (got {})", self.candidates),
            );
        }
        self.policy.validate()
    }
}

/// A rectangle of a frame's plane, px: it may reach past the frame's edges, where [`Window::crop`] repeats the
/// frame's edge pixels (so that an eye near the edge still sits at its window's centre, as the segmenter expects).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Window {
    /// Its top-left pixel in the frame's px (negative past the frame's left or top edge).
    pub x0: i64,
    pub y0: i64,
    pub width: usize,
    pub height: usize,
}

impl Window {
    /// The window of `width` × `height` centred on (`cx`, `cy`), wherever that puts it; at most as large as the
    /// frame, and overlapping it by at least half its size (rounded up) in each direction.
    fn around(cx: f32, cy: f32, width: f32, height: f32, frame: &GreyImage) -> Self {
        let place = |c: f32, size: f32, limit: usize| {
            let size = (size.round() as usize).clamp(1, limit);
            // At least ⌈size/2⌉ of the window's pixels on the frame on either side.
            let (lo, hi) = ((size / 2) as f32, (limit - size.div_ceil(2)) as f32);
            let start = (c - 0.5 * size as f32).round().clamp(-lo, hi) as i64;
            (start, size)
        };
        let (x0, width) = place(cx, width, frame.width());
        let (y0, height) = place(cy, height, frame.height());
        Self {
            x0,
            y0,
            width,
            height,
        }
    }

    /// This window's pixels of `frame`; past the frame's edges, the nearest edge pixel's value.
    pub fn crop(&self, frame: &GreyImage) -> GreyImage {
        let (w, h) = (frame.width() as i64, frame.height() as i64);
        let data = (self.y0..self.y0 + self.height as i64)
            .flat_map(|y| {
                let row = y.clamp(0, h - 1) * w;
                (self.x0..self.x0 + self.width as i64)
                    .map(move |x| frame.data()[(row + x.clamp(0, w - 1)) as usize])
            })
            .collect();
        GreyImage::new(self.width, self.height, data).expect("the window's size")
    }

    /// Whether the window reaches past any of `frame`'s edges.
    pub fn reaches_past(&self, frame: &GreyImage) -> bool {
        self.x0 < 0
            || self.y0 < 0
            || self.x0 + self.width as i64 > frame.width() as i64
            || self.y0 + self.height as i64 > frame.height() as i64
    }

    /// The part of the window that lies on `frame` (the window itself when it does not reach past it).
    pub fn inside(&self, frame: &GreyImage) -> Window {
        let span = |start: i64, size: usize, limit: usize| {
            let (a, b) = (start.max(0), (start + size as i64).min(limit as i64));
            (a, (b - a).max(1) as usize)
        };
        let (x0, width) = span(self.x0, self.width, frame.width());
        let (y0, height) = span(self.y0, self.height, frame.height());
        Window {
            x0,
            y0,
            width,
            height,
        }
    }

    /// Flags `seg`'s pixels (of this window's crop) that lie past `frame`'s edges as [`MASK_OUTSIDE`]: the crop
    /// repeats the edge there, which is not image, so no code bit and no quality statistic may come from them.
    pub fn mark_outside(&self, frame: &GreyImage, seg: &mut Segmentation) {
        let (fw, fh) = (frame.width() as i64, frame.height() as i64);
        for (i, flags) in seg.noise.iter_mut().enumerate() {
            let (x, y) = (
                self.x0 + (i % self.width) as i64,
                self.y0 + (i / self.width) as i64,
            );
            if !(0..fw).contains(&x) || !(0..fh).contains(&y) {
                *flags |= MASK_OUTSIDE;
            }
        }
    }

    fn to_frame(self, c: Circle) -> Circle {
        Circle {
            x: c.x + self.x0 as f32,
            y: c.y + self.y0 as f32,
            r: c.r,
        }
    }
}

/// An eye found in a frame.
#[derive(Debug, Clone)]
pub struct FoundEye {
    /// The window it was segmented in: [`Window::crop`] gives the eye image, [`crate::Pipeline::encode_found`]
    /// its code.
    pub window: Window,
    /// Its segmentation, in the window's px, with the window's pixels past the frame flagged [`MASK_OUTSIDE`].
    pub segmentation: Segmentation,
    /// Its pupil and limbus in the frame's px.
    pub pupil: Circle,
    pub limbus: Circle,
    /// The Hough transform's votes within 2 coarse px of its candidate centre, each edge pixel voting 1/(2πr) per
    /// radius r: a strength to rank candidates by (every px of a boundary's edge band and every radius within 2 px
    /// of the true one add to it), not a count of circles.
    pub votes: f32,
    /// Its ISO/IEC 29794-6 quality in the window (its margins and sharpness the frame's), which passed
    /// [`LocateConfig::policy`].
    pub iso: IsoQuality,
}

/// Finds up to `cfg.max_eyes` eyes in `frame`, strongest candidate first, then ordered left to right. An empty list
/// means no eye; errors are only for bad settings or a frame too large or too small to search.
pub fn locate_eyes(frame: &GreyImage, cfg: &LocateConfig) -> Result<Vec<FoundEye>> {
    cfg.validate()?;
    let (w, h) = (frame.width(), frame.height());
    if w * h > MAX_FRAME_PX {
        return Err(IrisError::InvalidParameter {
            field: "frame".into(),
            reason: format!("{w}×{h} px is larger than the {MAX_FRAME_PX} px searched"),
        });
    }
    let r_min = cfg.iris_radius_px.0;
    if (w.min(h) as f32) < 2.0 * r_min {
        return Err(IrisError::InvalidParameter {
            field: "frame".into(),
            reason: format!("{w}×{h} px cannot hold an iris of {r_min} px radius"),
        });
    }
    let mut found: Vec<FoundEye> = Vec::new();
    for band in bands(cfg.iris_radius_px) {
        let cfg = LocateConfig {
            iris_radius_px: band,
            ..cfg.clone()
        };
        search_band(frame, &cfg, &mut found);
    }
    found.sort_by(|a, b| a.limbus.x.total_cmp(&b.limbus.x));
    Ok(found)
}

/// `lo`–`hi` split geometrically into the fewest bands of at most [`BAND_RADIUS_RATIO`]:1.
fn bands((lo, hi): (f32, f32)) -> Vec<(f32, f32)> {
    let n = ((hi / lo).ln() / BAND_RADIUS_RATIO.ln()).ceil().max(1.0) as usize;
    let step = (hi / lo).powf(1.0 / n as f32);
    (0..n)
        .map(|i| {
            let a = lo * step.powi(i as i32);
            (a, if i + 1 == n { hi } else { a * step })
        })
        .collect()
}

/// Adds to `found` the eyes of one band of radii (`cfg.iris_radius_px` within [`BAND_RADIUS_RATIO`]:1), up to
/// `cfg.max_eyes` in all, skipping any where an eye already is.
fn search_band(frame: &GreyImage, cfg: &LocateConfig, found: &mut Vec<FoundEye>) {
    let r_min = cfg.iris_radius_px.0;
    for (cx, cy, votes) in candidates(frame, cfg) {
        if found.len() >= cfg.max_eyes {
            break;
        }
        let near_found = |c: Circle| {
            found
                .iter()
                .any(|e| (e.limbus.x - c.x).hypot(e.limbus.y - c.y) < e.limbus.r.max(c.r))
        };
        if near_found(Circle {
            x: cx,
            y: cy,
            r: r_min,
        }) {
            continue;
        }
        let Some(eye) = verify(frame, cfg, cx, cy, votes) else {
            continue;
        };
        if !near_found(eye.limbus) {
            found.push(eye);
        }
    }
}

/// The Hough transform's strongest local maxima, frame px, with their votes in whole circles.
fn candidates(frame: &GreyImage, cfg: &LocateConfig) -> Vec<(f32, f32, f32)> {
    let (r_min, r_max) = cfg.iris_radius_px;
    let k = ((r_min / COARSE_RADIUS_PX).floor() as usize).max(1);
    let coarse = frame.downscaled(k).blurred(1.0);
    let g = sobel(&coarse);
    let (cw, ch) = (g.w, g.h);
    let mags: Vec<f32> = g.mag.iter().step_by(3).copied().collect();
    // Edges: the strongest 15 % of the frame, and at least a 1 % step per px (a flat frame has none).
    let threshold = percentile(&mags, 0.85).max(0.01);
    // Radii from the smallest pupil (a fifth of the smallest limbus) to the largest limbus, coarse px.
    let radii: Vec<f32> = {
        let (lo, hi) = ((0.2 * r_min / k as f32).max(2.0), r_max / k as f32);
        let n = (hi - lo).ceil() as usize + 1;
        (0..n)
            .map(|i| lo + i as f32 * (hi - lo) / (n - 1).max(1) as f32)
            .collect()
    };
    let mut acc = vec![0.0f32; cw * ch];
    for y in 1..ch.saturating_sub(1) {
        for x in 1..cw.saturating_sub(1) {
            let i = y * cw + x;
            let m = g.mag[i];
            if m < threshold {
                continue;
            }
            // The gradient points from dark to bright: from a pupil or an iris outwards.
            let (ux, uy) = (g.gx[i] / m, g.gy[i] / m);
            for &r in &radii {
                let (vx, vy) = (x as f32 - ux * r, y as f32 - uy * r);
                if vx >= 0.0 && vy >= 0.0 && (vx as usize) < cw && (vy as usize) < ch {
                    acc[vy as usize * cw + vx as usize] += 1.0 / (std::f32::consts::TAU * r);
                }
            }
        }
    }
    let raw = acc;
    let acc = GreyImage::new(cw, ch, raw.clone())
        .expect("sizes match")
        .blurred(1.0);
    // Local maxima over a neighbourhood of the smallest pupil's radius.
    let reach = ((0.3 * r_min / k as f32).round() as isize).max(1);
    let a = acc.data();
    let mut peaks: Vec<(f32, usize, usize)> = Vec::new();
    for y in 0..ch {
        for x in 0..cw {
            let v = a[y * cw + x];
            if v <= 0.05 {
                continue;
            }
            let is_max = (-reach..=reach).all(|dy| {
                (-reach..=reach).all(|dx| {
                    let (xx, yy) = (x as isize + dx, y as isize + dy);
                    xx < 0
                        || yy < 0
                        || xx >= cw as isize
                        || yy >= ch as isize
                        || (dx, dy) == (0, 0)
                        || a[yy as usize * cw + xx as usize] < v
                        || (a[yy as usize * cw + xx as usize] == v && (dy, dx) > (0, 0))
                })
            });
            if is_max {
                peaks.push((v, x, y));
            }
        }
    }
    peaks.sort_by(|p, q| q.0.total_cmp(&p.0));
    // A centre's votes: the raw accumulator within 2 coarse px of the peak.
    let votes_near = |x: usize, y: usize| {
        let (x0, y0) = (x.saturating_sub(2), y.saturating_sub(2));
        (y0..(y + 3).min(ch))
            .flat_map(|yy| (x0..(x + 3).min(cw)).map(move |xx| yy * cw + xx))
            .map(|i| raw[i])
            .sum::<f32>()
    };
    peaks
        .into_iter()
        .take(cfg.candidates)
        .map(|(_, x, y)| {
            let c = |p: usize| (p as f32 + 0.5) * k as f32 - 0.5;
            (c(x), c(y), votes_near(x, y))
        })
        .collect()
}

/// Segments a window around the candidate, then one framed on the limbus found; the eye if its limbus agrees with
/// the search's radii and its quality passes the eye policy.
fn verify(frame: &GreyImage, cfg: &LocateConfig, cx: f32, cy: f32, votes: f32) -> Option<FoundEye> {
    let (r_min, r_max) = cfg.iris_radius_px;
    let first = Window::around(
        cx,
        cy,
        WINDOW_RADII.0 * r_max,
        WINDOW_RADII.1 * r_max,
        frame,
    );
    let seg = segment(&first.crop(frame), &cfg.segment).ok()?;
    let limbus = first.to_frame(seg.limbus);
    // Re-framed as the segmenter's settings expect: the limbus at the window's centre, its radius in proportion.
    let second = Window::around(
        limbus.x,
        limbus.y,
        WINDOW_RADII.0 * limbus.r,
        WINDOW_RADII.1 * limbus.r,
        frame,
    );
    let (window, mut seg) = match segment(&second.crop(frame), &cfg.segment) {
        Ok(s) => (second, s),
        Err(_) => (first, seg),
    };
    let crop = window.crop(frame);
    if window.reaches_past(frame) {
        // The usable iris and the sharpness without the repeated edge, and the segmenter's limit on them.
        window.mark_outside(frame, &mut seg);
        remeasure_texture(&crop, &mut seg, &cfg.segment).ok()?;
    }
    let (pupil, limbus) = (window.to_frame(seg.pupil), window.to_frame(seg.limbus));
    let in_range = limbus.r >= 0.8 * r_min && limbus.r <= 1.2 * r_max;
    let near = (limbus.x - cx).hypot(limbus.y - cy) <= 0.6 * r_max;
    if !(in_range && near) {
        return None;
    }
    let mut iso = iso_quality(&crop, &seg).ok()?;
    // The margins and the sharpness are the frame's: the window's repeated edge pixels are not image.
    iso.margin_adequacy_pct = margin_adequacy_pct(limbus, frame.width(), frame.height());
    if window.reaches_past(frame) {
        iso.sharpness_power = sharpness_power(&window.inside(frame).crop(frame));
        iso.sharpness_pct = sharpness_pct(iso.sharpness_power);
    }
    cfg.policy.check(&iso).is_empty().then_some(FoundEye {
        window,
        segmentation: seg,
        pupil,
        limbus,
        votes,
        iso,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_settings_and_frames_are_refused() {
        let frame = GreyImage::filled(300, 200, 0.5);
        for (lo, hi) in [(f32::NAN, 50.0), (50.0, 40.0), (4.0, 10.0), (20.0, 330.0)] {
            let e = locate_eyes(&frame, &LocateConfig::for_iris_radius_px(lo, hi)).unwrap_err();
            assert!(e.to_string().contains("iris_radius_px"), "{e}");
        }
        let cfg = LocateConfig {
            candidates: 0,
            ..LocateConfig::default()
        };
        assert!(locate_eyes(&frame, &cfg)
            .unwrap_err()
            .to_string()
            .contains("candidates"));
        // A frame too small for the smallest iris.
        let e = locate_eyes(&frame, &LocateConfig::for_iris_radius_px(120.0, 200.0)).unwrap_err();
        assert!(e.to_string().contains("cannot hold"), "{e}");
    }

    /// A pupil (r 20) of level `pupil` in an iris (r 50, level 0.4, a faint texture) on sclera, at (170, 120).
    fn disc_eye(pupil: f32) -> GreyImage {
        disc_eye_at(pupil, 170.0, 120.0)
    }

    /// The same eye centred at (`cx`, `cy`) of a 340 × 240 frame.
    fn disc_eye_at(pupil: f32, cx: f32, cy: f32) -> GreyImage {
        let (w, h) = (340, 240);
        let data = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 - cx, (i / w) as f32 - cy);
                let d = x.hypot(y);
                if d < 20.0 {
                    pupil
                } else if d < 50.0 {
                    0.4 + 0.03 * (0.9 * x).sin() * (1.1 * y).cos()
                } else {
                    0.75
                }
            })
            .collect();
        GreyImage::new(w, h, data).unwrap()
    }

    #[test]
    fn an_eye_at_the_frames_edge_is_segmented_at_its_windows_centre() {
        // The limbus 3 px from the right and then the top edge: the window reaches past the frame, which its crop
        // fills with the edge's pixels, so that the eye sits at the window's centre as the segmenter expects.
        let cfg = LocateConfig::for_iris_radius_px(40.0, 60.0);
        for (cx, cy) in [(340.0 - 1.0 - 53.0, 120.0), (170.0, 53.0)] {
            let frame = disc_eye_at(0.08, cx, cy);
            let found = locate_eyes(&frame, &cfg).unwrap();
            assert_eq!(found.len(), 1, "({cx}, {cy})");
            let (l, win) = (found[0].limbus, found[0].window);
            assert!(
                (l.x - cx).hypot(l.y - cy) < 1.5 && (l.r - 50.0).abs() < 2.0,
                "({cx}, {cy}): {l:?}"
            );
            assert!(
                win.x0 + win.width as i64 > 340 || win.y0 < 0,
                "the window reaches past the frame: {win:?}"
            );
            let lc = (l.x - win.x0 as f32, l.y - win.y0 as f32);
            assert!(
                (lc.0 - 0.5 * win.width as f32).abs() < 3.0
                    && (lc.1 - 0.5 * win.height as f32).abs() < 3.0,
                "{lc:?} in {win:?}"
            );
            // The crop repeats the frame's edge beyond it (sclera there), and the quality's margins are the
            // frame's: ≈ 3.5 px of the 30 px (0.6 R) a side needs, or of the 10 px (0.2 R) the top needs.
            let crop = win.crop(&frame);
            assert_eq!(crop.at(win.width - 1, win.height - 1), 0.75);
            assert!(
                found[0].iso.margin_adequacy_pct < 40.0,
                "{:?}",
                found[0].iso
            );
        }
    }

    #[test]
    fn no_code_bit_comes_from_past_the_frames_edge() {
        // A centred eye's segmentation, its window then taken as if it reached 60 px past the frame's top (the
        // top of the iris, which starts 17 px into the window, is then outside): those pixels are flagged, are not
        // usable iris, and give no code bit.
        let frame = disc_eye(0.08);
        let found = locate_eyes(&frame, &LocateConfig::for_iris_radius_px(40.0, 60.0)).unwrap();
        let eye = &found[0];
        let pipeline = crate::Pipeline::new(crate::IrisConfig::default()).unwrap();
        let whole = pipeline.encode_found(&frame, eye).unwrap();
        let mut cut = eye.clone();
        cut.window = Window {
            y0: -60,
            ..eye.window
        };
        cut.window.mark_outside(&frame, &mut cut.segmentation);
        let crop = eye.window.crop(&frame);
        let usable = |seg: &Segmentation| iso_quality(&crop, seg).unwrap().usable_iris_area_pct;
        let (before, after) = (usable(&eye.segmentation), usable(&cut.segmentation));
        assert!(after < before - 10.0, "usable iris {before} -> {after} %");
        let texture = |seg: &Segmentation| {
            crate::normalize(&crop, seg, &pipeline.config().normalize).valid_fraction()
        };
        let (v0, v1) = (texture(&eye.segmentation), texture(&cut.segmentation));
        assert!(v1 < v0 - 0.1, "valid code samples {v0} -> {v1}");
        assert!(whole.texture.valid_fraction() == v0);

        // An iris the frame's left edge cuts (centre 35 px right of it), where no eyelid hides the cut: its usable
        // fraction counts no pixel past the edge, so it is at most the annulus' share inside the frame.
        let cut = disc_eye_at(0.08, 35.0, 120.0);
        let found = locate_eyes(&cut, &LocateConfig::for_iris_radius_px(40.0, 60.0)).unwrap();
        assert_eq!(found.len(), 1);
        let (l, p) = (found[0].limbus, found[0].pupil);
        let (mut annulus, mut inside) = (0usize, 0usize);
        for y in (l.y - l.r) as i64 - 1..=(l.y + l.r) as i64 + 1 {
            for x in (l.x - l.r) as i64 - 1..=(l.x + l.r) as i64 + 1 {
                let (fx, fy) = (x as f32, y as f32);
                if (fx - l.x).hypot(fy - l.y) <= l.r && (fx - p.x).hypot(fy - p.y) >= p.r {
                    annulus += 1;
                    inside += usize::from(x >= 0);
                }
            }
        }
        let share = inside as f32 / annulus as f32;
        let usable = found[0].segmentation.quality.usable_iris_fraction;
        assert!(
            share < 0.9 && usable <= share,
            "usable {usable}, in the frame {share}"
        );
    }

    #[test]
    fn a_wide_range_is_searched_in_bands_that_cover_it() {
        assert_eq!(bands((40.0, 60.0)), vec![(40.0, 60.0)]);
        let b = bands((20.0, 200.0));
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].0, b[1].1), (20.0, 200.0));
        assert!((b[0].1 - b[1].0).abs() < 1e-3 && b.iter().all(|(l, h)| h / l <= 4.0 + 1e-4));
        // An eye of 50 px radius is found by a search from 20 to 200 px as by one of 40–60 px.
        let found = locate_eyes(
            &disc_eye(0.08),
            &LocateConfig::for_iris_radius_px(20.0, 200.0),
        )
        .unwrap();
        assert_eq!(
            found.len(),
            1,
            "{:?}",
            found.iter().map(|f| f.limbus).collect::<Vec<_>>()
        );
        let l = found[0].limbus;
        assert!(
            (l.x - 170.0).abs() < 3.0 && (l.y - 120.0).abs() < 3.0 && (l.r - 50.0).abs() < 2.5,
            "{l:?}"
        );
    }

    #[test]
    fn a_pupil_barely_darker_than_its_iris_is_no_eye() {
        let cfg = LocateConfig::for_iris_radius_px(40.0, 60.0);
        let found = locate_eyes(&disc_eye(0.08), &cfg).unwrap();
        assert_eq!(found.len(), 1);
        assert!(
            found[0].iso.iris_pupil_contrast_pct >= 30.0,
            "{:?}",
            found[0].iso
        );
        // 8-bit levels 102 and 76.5: Weber (102 − 76.5)/(20 + 76.5) ≈ 0.26, an ISO iris–pupil contrast of ≈ 26 %.
        let faint = disc_eye(0.30);
        assert!(locate_eyes(&faint, &cfg).unwrap().is_empty());
        // It is the policy that refuses it: with no limits the same disc is segmented and returned.
        let lax = LocateConfig {
            policy: QualityPolicy::none(),
            ..cfg.clone()
        };
        let found = locate_eyes(&faint, &lax).unwrap();
        assert_eq!(
            found.len(),
            1,
            "the segmenter refused the faint disc itself"
        );
        assert!(
            found[0].iso.iris_pupil_contrast_pct < 30.0,
            "{:?}",
            found[0].iso
        );
        // A policy that cannot be met is a settings error.
        let bad = LocateConfig {
            policy: QualityPolicy {
                min_iris_pupil_contrast_pct: Some(f32::NAN),
                ..QualityPolicy::none()
            },
            ..cfg
        };
        let e = locate_eyes(&faint, &bad).unwrap_err();
        assert!(e.to_string().contains("min_iris_pupil_contrast_pct"), "{e}");
    }

    #[test]
    fn a_dark_disc_in_a_bright_ring_votes_for_its_centre() {
        // A pupil (r 20) in an iris (r 50) on sclera, at (170.0, 120.0): the strongest candidate is there.
        let frame = disc_eye(0.08);
        let c = candidates(&frame, &LocateConfig::for_iris_radius_px(40.0, 60.0));
        let (x, y, votes) = c[0];
        assert!(
            (x - 170.0).abs() <= 3.0 && (y - 120.0).abs() <= 3.0,
            "{c:?}"
        );
        // The concentric boundaries pile their votes there: at least twice any other centre's.
        assert!(c[1..].iter().all(|&(_, _, v)| 2.0 * v < votes), "{c:?}");
    }
}
