//! A periocular scene: a face's two eyes with their brows, skin and nostrils, placed anywhere in a frame.
//!
//! A [`Face`] is a person: both [`EyeIdentity`]s and an interpupillary distance drawn from the adult distribution
//! ([`HUMAN_IPD_MM`]). [`render_face`] draws one capture of it at a [`HeadPose`] (where the point between the eyes
//! sits in the object plane, and the head's roll) into a [`FaceFrame`] of any size and scale, and returns each eye's
//! [`GroundTruth`] in the frame's pixels. Each eye is [`render`](crate::render)ed as the eye-sized images are (its texture,
//! variation, lids, lashes) and set into the skin through a soft-edged opening; the brows (dark strands) and the
//! nostrils (dark round blobs) are there to be mistaken for eyes. The subject faces the camera, so the right eye is
//! on the frame's left. [`render_face_with`] sets given images ([`GivenEye`]: real eyes, say) in place of either
//! synthetic eye ([`FaceEyes`]).
//!
//! ```
//! use wfiris_synth::periocular::{render_face, Face, FaceFrame, HeadPose};
//! use wfiris_synth::SceneConfig;
//! let face = Face::new(2005, 3);
//! let frame = FaceFrame { width: 640, height: 360, px_per_mm: 6.0 };
//! let (img, truth) = render_face(&face, 1, &HeadPose::default(), &frame, &SceneConfig::default());
//! assert_eq!((img.width(), img.height()), (640, 360));
//! // Both eyes are in the frame, IPD apart, each pupil dark.
//! assert_eq!(truth.eyes.len(), 2);
//! let (r, l) = (&truth.eyes[0], &truth.eyes[1]);
//! assert!(r.iris_inside && l.iris_inside);
//! let gap_mm = (l.truth.limbus.x - r.truth.limbus.x) as f64 / frame.px_per_mm;
//! assert!((gap_mm - face.ipd_mm).abs() < 0.01);
//! assert!(img.sample(r.truth.pupil.x, r.truth.pupil.y).unwrap() < 0.2);
//! ```

use crate::{render_window, rng_for, EyeIdentity, EyeWindow, GroundTruth, SceneConfig, Side};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use wfiris_image::{Circle, GreyImage};

/// Adults' interpupillary distance, mean and standard deviation, mm: 63.36 ± 3.83 (Dodgson, "Variation and extrema
/// of human interpupillary distance", Proc. SPIE 5291, 2004, from the 1988 ANSUR survey of 3,976 adults).
pub const HUMAN_IPD_MM: (f64, f64) = (63.36, 3.83);

/// The interpupillary distance at quantile `u` of [`HUMAN_IPD_MM`] taken as normal, truncated to its central 99 %
/// (53.5–73.2 mm; Dodgson's range of adults is 52–78 mm), mm.
pub fn human_ipd_mm(u: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    let (mean, sd) = HUMAN_IPD_MM;
    Normal::new(mean, sd)
        .expect("finite, positive sd")
        .inverse_cdf(u.clamp(0.005, 0.995))
}

/// The eye opening a rendered eye is set into the skin through: half-width and half-height about the limbus
/// centre, mm (the palpebral fissure is ≈ 30 × 10 mm in adults; the opening also takes in the lids' skin so that
/// the blend lies on skin).
const OPENING_HALF_MM: (f64, f64) = (17.0, 12.0);
/// The width of the opening's soft edge, mm.
const OPENING_FEATHER_MM: f64 = 3.0;
/// The brow's centre above the pupil, its half-length and half-thickness, mm (anthropometric averages: the brow sits
/// ≈ 15–20 mm above the pupil and is ≈ 50 mm long).
const BROW_MM: (f64, f64, f64) = (17.0, 24.0, 3.5);
/// The nostrils: below the eyes' midpoint, half their spacing, their half-width and half-height, mm.
const NOSTRIL_MM: (f64, f64, f64, f64) = (52.0, 11.0, 5.0, 3.2);
/// The face's outline about the eyes' midpoint: centre below it, half-width and half-height, mm.
const FACE_MM: (f64, f64, f64) = (20.0, 72.0, 105.0);

/// A person seen whole: both eyes and the distance between their pupils.
#[derive(Debug, Clone)]
pub struct Face {
    pub person: u32,
    pub seed: u64,
    pub ipd_mm: f64,
    pub right: EyeIdentity,
    pub left: EyeIdentity,
}

impl Face {
    /// Person `person`'s face: the same eyes as [`EyeIdentity::new`] gives them, its IPD drawn from
    /// [`HUMAN_IPD_MM`] on a stream of its own.
    pub fn new(seed: u64, person: u32) -> Self {
        Self {
            person,
            seed,
            ipd_mm: Self::ipd_mm_of(seed, person),
            right: EyeIdentity::new(seed, person, Side::Right),
            left: EyeIdentity::new(seed, person, Side::Left),
        }
    }
}

impl Face {
    /// Person `person`'s interpupillary distance, mm, without making the eyes' textures.
    pub fn ipd_mm_of(seed: u64, person: u32) -> f64 {
        human_ipd_mm(rng_for(seed, person, Side::Right, 1 << 50).gen_range(0.0..1.0))
    }
}

/// Where the head is: the point midway between the pupils in the object plane, mm from the optical axis (x to the
/// frame's right, y down, as the frame's pixels), and the head's roll, degrees (positive turns the eyes' line
/// clockwise in the frame). Yaw and pitch turn the face about a vertical and a horizontal axis through that point:
/// positive yaw turns the nose towards the frame's right (the subject's left eye moves away from the camera),
/// positive pitch tilts the chin down. The face is drawn as a plane seen from afar (orthographic): its features
/// foreshorten by cos(yaw) across and cos(pitch) down, and the eyes, which keep looking at the camera, do not
/// (each eye's iris and lids are drawn as seen from the front, at its foreshortened place). |yaw| and |pitch| must
/// be below 90°.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct HeadPose {
    pub x_mm: f64,
    pub y_mm: f64,
    pub roll_deg: f64,
    pub yaw_deg: f64,
    pub pitch_deg: f64,
}

/// The frame a face is drawn into: its size and the object-plane scale (for a camera: the sensor's pixels ×
/// the magnification / the pitch, or finer, for a scene the camera then blurs and samples).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaceFrame {
    pub width: usize,
    pub height: usize,
    pub px_per_mm: f64,
}

/// One eye of a rendered face.
#[derive(Debug, Clone, Serialize)]
pub struct PlacedEye {
    /// The eye's geometry in the frame's pixels (eyelids as the eye was drawn, before the head's roll).
    pub truth: GroundTruth,
    /// Whether the whole limbus circle lies inside the frame.
    pub iris_inside: bool,
    /// How much nearer the camera than the eyes' midpoint the head's yaw puts this eye, mm (the frame is drawn at
    /// one scale: a capture blurs it as if both eyes were at one distance).
    pub depth_mm: f64,
}

/// What a rendered face holds: its eyes (right, then left), and the pose it was drawn at.
#[derive(Debug, Clone, Serialize)]
pub struct FaceTruth {
    pub person: u32,
    pub ipd_mm: f64,
    pub pose: HeadPose,
    pub eyes: Vec<PlacedEye>,
}

/// An eye given as an image instead of drawn: a real eye photographed at best focus (an eye of CASIA-IrisV1, say),
/// its scale, and where its pupil and limbus lie in it. For a real image those circles are the segmenter's, an
/// estimate: a face's truth for such an eye is that estimate, moved and scaled.
#[derive(Debug, Clone)]
pub struct GivenEye {
    pub image: GreyImage,
    pub px_per_mm: f64,
    pub pupil: Circle,
    pub limbus: Circle,
}

/// The eyes a face is drawn with: its own synthetic ones ([`Face::right`], [`Face::left`]) where `None`, given
/// images in their place where `Some`.
#[derive(Debug, Clone, Copy, Default)]
pub struct FaceEyes<'a> {
    pub right: Option<&'a GivenEye>,
    pub left: Option<&'a GivenEye>,
}

/// The soft edge a given eye's image is blended into the skin with, outside the image's border, mm: the image is
/// mirrored across its border over this width, its weight falling from 1 to 0 (a CASIA-IrisV1 image spans ≈ 19 ×
/// 16 mm, less than the synthetic eyes' opening of 34 × 24 mm, and its iris may come within 1.5 mm of its border,
/// so the blend lies outside it; the synthetic eyes' opening has the same 3 mm).
pub const GIVEN_EYE_FEATHER_MM: f64 = 3.0;

/// Draws capture number `image` of `face` at `pose` into `frame`. `scene` gives the eyes' variation, sensor noise,
/// seed and specular spot ([`SceneConfig`]); its size and scale are replaced by the frame's.
pub fn render_face(
    face: &Face,
    image: u32,
    pose: &HeadPose,
    frame: &FaceFrame,
    scene: &SceneConfig,
) -> (GreyImage, FaceTruth) {
    render_face_with(face, FaceEyes::default(), image, pose, frame, scene)
}

/// The median of an image's outermost `ring` pixels all round: the skin a given eye's image ends on.
fn border_median(img: &GreyImage, ring: usize) -> f64 {
    let (w, h) = (img.width(), img.height());
    let mut v: Vec<f32> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| x < ring || y < ring || x + ring >= w || y + ring >= h)
        .map(|(x, y)| img.at(x, y))
        .collect();
    if v.is_empty() {
        return 0.5;
    }
    v.sort_by(f32::total_cmp);
    v[v.len() / 2] as f64
}

/// A given eye resampled to `s` px/mm over `window` (px about its limbus centre, as [`render_window`] draws): the
/// image, its geometry, and its blending weight (1 inside the source image, falling to 0 over
/// [`GIVEN_EYE_FEATHER_MM`] outside its border, where the image is mirrored). Where the frame is coarser than the
/// source, each pixel averages the source over its footprint.
fn resample_given(
    given: &GivenEye,
    s: f64,
    window: EyeWindow,
    (person, side, image): (u32, Side, u32),
) -> (GreyImage, GroundTruth, GreyImage) {
    let (x0, y0) = (window.dx.0.floor(), window.dy.0.floor());
    let w = ((window.dx.1.ceil() - x0).max(0.0) as usize + 1).max(2);
    let h = ((window.dy.1.ceil() - y0).max(0.0) as usize + 1).max(2);
    let ratio = given.px_per_mm / s;
    // Samples per output pixel along each axis: enough to cover the source pixels it spans.
    let taps = ratio.ceil().max(1.0) as usize;
    let (sw, sh) = (given.image.width() as f64, given.image.height() as f64);
    let feather_px = GIVEN_EYE_FEATHER_MM * given.px_per_mm;
    let (mut data, mut alpha) = (vec![0.0f32; w * h], vec![0.0f32; w * h]);
    for j in 0..h {
        for i in 0..w {
            let (dx, dy) = (x0 + i as f64, y0 + j as f64);
            let (cx, cy) = (
                given.limbus.x as f64 + dx * ratio,
                given.limbus.y as f64 + dy * ratio,
            );
            // How far outside the image the point is, px (0 inside), and its mirror image inside.
            let outside = (-cx)
                .max(cx - (sw - 1.0))
                .max(0.0)
                .hypot((-cy).max(cy - (sh - 1.0)).max(0.0));
            let a = (1.0 - outside / feather_px).clamp(0.0, 1.0);
            if a <= 0.0 {
                continue;
            }
            let mirror = |v: f64, n: f64| {
                let v = if v < 0.0 { -v } else { v };
                if v > n - 1.0 { 2.0 * (n - 1.0) - v } else { v }.clamp(0.0, n - 1.0)
            };
            let (mut sum, mut n) = (0.0f64, 0usize);
            for ty in 0..taps {
                for tx in 0..taps {
                    let off = |t: usize| ((t as f64 + 0.5) / taps as f64 - 0.5) * ratio;
                    if let Some(v) = given.image.sample(
                        mirror(cx + off(tx), sw) as f32,
                        mirror(cy + off(ty), sh) as f32,
                    ) {
                        sum += v as f64;
                        n += 1;
                    }
                }
            }
            if n > 0 {
                data[j * w + i] = (sum / n as f64) as f32;
                alpha[j * w + i] = a as f32;
            }
        }
    }
    let to_out = |c: Circle| Circle {
        x: (-x0 + (c.x - given.limbus.x) as f64 / ratio) as f32,
        y: (-y0 + (c.y - given.limbus.y) as f64 / ratio) as f32,
        r: (c.r as f64 / ratio) as f32,
    };
    let (pupil, limbus) = (to_out(given.pupil), to_out(given.limbus));
    // A given eye's lids are not known: they are put clear of its iris.
    let clear = |sign: f32| wfiris_image::Eyelid {
        apex_x: limbus.x,
        apex_y: limbus.y + sign * 2.0 * limbus.r,
        curvature: 0.0,
    };
    let truth = GroundTruth {
        person,
        side,
        image,
        pupil,
        limbus,
        upper_lid: clear(-1.0),
        lower_lid: clear(1.0),
        rotation_deg: 0.0,
        px_per_mm: s,
        iris_diameter_mm: 2.0 * given.limbus.r as f64 / given.px_per_mm,
    };
    (
        GreyImage::new(w, h, data).expect("sizes match"),
        truth,
        GreyImage::new(w, h, alpha).expect("sizes match"),
    )
}

/// [`render_face`] with given images in place of either or both of the face's synthetic eyes ([`FaceEyes`]). The
/// skin takes the median level of the given images' borders, so that each blends into it; the face's other
/// features, its noise and the frame's geometry are those [`render_face`] draws.
pub fn render_face_with(
    face: &Face,
    given: FaceEyes<'_>,
    image: u32,
    pose: &HeadPose,
    frame: &FaceFrame,
    scene: &SceneConfig,
) -> (GreyImage, FaceTruth) {
    let s = frame.px_per_mm;
    let (w, h) = (frame.width, frame.height);
    let (cos_r, sin_r) = {
        let r = pose.roll_deg.to_radians();
        (r.cos(), r.sin())
    };
    // The face's foreshortening across and down (yaw and pitch), never quite edge-on.
    let (across, down) = (
        pose.yaw_deg.to_radians().cos().max(0.05),
        pose.pitch_deg.to_radians().cos().max(0.05),
    );
    // Object-plane mm about the eyes' midpoint (in the head's own axes, before foreshortening) → frame px.
    let mid = (
        0.5 * w as f64 + pose.x_mm * s,
        0.5 * h as f64 + pose.y_mm * s,
    );
    let to_frame = |u_mm: f64, v_mm: f64| {
        let (u, v) = (u_mm * across, v_mm * down);
        (
            mid.0 + s * (u * cos_r - v * sin_r),
            mid.1 + s * (u * sin_r + v * cos_r),
        )
    };
    let to_head = |x: f64, y: f64| {
        let (dx, dy) = ((x - mid.0) / s, (y - mid.1) / s);
        (
            (dx * cos_r + dy * sin_r) / across,
            (-dx * sin_r + dy * cos_r) / down,
        )
    };
    let mut rng = rng_for(
        scene.seed,
        face.person,
        Side::Right,
        (1 << 51) + image as u64,
    );
    let mut skin = rng.gen_range(0.6..0.74);
    let given_levels: Vec<f64> = [given.right, given.left]
        .into_iter()
        .flatten()
        .map(|g| {
            border_median(
                &g.image,
                (g.image.width().min(g.image.height()) / 20).max(1),
            )
        })
        .collect();
    if !given_levels.is_empty() {
        skin = given_levels.iter().sum::<f64>() / given_levels.len() as f64;
    }
    let background = rng.gen_range(0.08..0.2);
    let brow_level = rng.gen_range(0.22..0.35);
    // Skin shading: a few low-frequency waves (5–40 mm), ±3 % in all.
    let waves: Vec<(f64, f64, f64, f64)> = (0..12)
        .map(|_| {
            let (lambda, dir) = (
                rng.gen_range(5.0..40.0),
                rng.gen_range(0.0..std::f64::consts::TAU),
            );
            let k = std::f64::consts::TAU / lambda;
            (k * dir.cos(), k * dir.sin(), rng.gen_range(0.0..6.3), 0.01)
        })
        .collect();
    // Brow strands: short dark dashes along each brow, in head mm.
    let strands: Vec<(f64, f64, f64, f64)> = (0..260)
        .map(|_| {
            (
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-1.0..1.0),
                rng.gen_range(-0.5..0.5),
                rng.gen_range(0.5..1.0),
            )
        })
        .collect();

    // The eyes: each rendered eye-sized, its limbus centre put at its place in the head.
    // `render` jitters the eye by up to 8 % of the image's width and 6 % of its height: a quarter more than the
    // opening keeps the opening inside the rendered image.
    let eye_scene = SceneConfig {
        width: (2.5 * (OPENING_HALF_MM.0 + OPENING_FEATHER_MM) * s).ceil() as usize + 2,
        height: (2.5 * (OPENING_HALF_MM.1 + OPENING_FEATHER_MM) * s).ceil() as usize + 2,
        px_per_mm: s,
        ..scene.clone()
    };
    let half_ipd = 0.5 * face.ipd_mm;
    // The frame's extent in head mm (the box round its corners, which the roll turns).
    let corners = [
        (0.0, 0.0),
        (w as f64, 0.0),
        (0.0, h as f64),
        (w as f64, h as f64),
    ]
    .map(|(x, y)| to_head(x, y));
    let span = |pick: fn(&(f64, f64)) -> f64| {
        corners
            .iter()
            .map(pick)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    };
    let (frame_u, frame_v) = (span(|c| c.0), span(|c| c.1));
    // Each eye is drawn only where its opening (alpha > 0 within 1 + feather of the ellipse) meets the frame, with
    // two pixels for the bilinear sampling.
    let reach = 1.0 + OPENING_FEATHER_MM / OPENING_HALF_MM.1;
    // (The eye images are in the frame's mm about each eye, not foreshortened: head mm × (across, down).)
    let window_for = |u_mm: f64| {
        let side = |(lo, hi): (f64, f64), centre: f64, half: f64, f: f64| {
            (
                ((lo - centre) * f).max(-half * reach) * s - 2.0,
                ((hi - centre) * f).min(half * reach) * s + 2.0,
            )
        };
        EyeWindow {
            dx: side(frame_u, u_mm, OPENING_HALF_MM.0, across),
            dy: side(frame_v, 0.0, OPENING_HALF_MM.1, down),
        }
    };
    type PlacedImage = (f64, GreyImage, GroundTruth, Option<GreyImage>);
    let eyes: Vec<PlacedImage> = [
        (&face.right, given.right, -half_ipd),
        (&face.left, given.left, half_ipd),
    ]
    .into_iter()
    .map(|(eye, given, u_mm)| match given {
        None => {
            let (img, truth) = render_window(eye, image, &eye_scene, Some(window_for(u_mm)));
            (u_mm, img, truth, None)
        }
        Some(g) => {
            let (img, truth, alpha) =
                resample_given(g, s, window_for(u_mm), (face.person, eye.side, image));
            (u_mm, img, truth, Some(alpha))
        }
    })
    .collect();

    let noise = Normal::new(0.0, scene.noise_sigma.max(1e-9)).expect("finite sigma");
    // The shading's phase k·(u, v) + φ is linear in the frame's x and y: a·x + b·y + c. Its sine is
    // sin(a·x)·cos(b·y + c) + cos(a·x)·sin(b·y + c), from one table per column and one per row.
    let linear: Vec<(f64, f64, f64)> = waves
        .iter()
        .map(|&(kx, ky, ph, _)| {
            let (o, ex, ey) = (to_head(0.0, 0.0), to_head(1.0, 0.0), to_head(0.0, 1.0));
            let at = |p: (f64, f64)| kx * p.0 + ky * p.1;
            (at(ex) - at(o), at(ey) - at(o), at(o) + ph)
        })
        .collect();
    let columns: Vec<Vec<(f64, f64)>> = linear
        .iter()
        .map(|&(a, _, _)| (0..w).map(|x| (a * x as f64).sin_cos()).collect())
        .collect();
    let mut data = vec![0.0f32; w * h];
    for y in 0..h {
        let rows: Vec<(f64, f64)> = linear
            .iter()
            .map(|&(_, b, c)| (b * y as f64 + c).sin_cos())
            .collect();
        for x in 0..w {
            let (u, v) = to_head(x as f64, y as f64);
            // The face's outline.
            let (fu, fv) = (u / FACE_MM.1, (v - FACE_MM.0) / FACE_MM.2);
            let face_edge = (fu * fu + fv * fv).sqrt();
            let on_face = 1.0 - ((face_edge - 1.0) * 20.0 + 0.5).clamp(0.0, 1.0);
            let shade: f64 = waves
                .iter()
                .zip(&columns)
                .zip(&rows)
                .map(|((&(.., a), col), &(sin_y, cos_y))| {
                    let (sin_c, cos_c) = col[x];
                    a * (sin_c * cos_y + cos_c * sin_y)
                })
                .sum();
            let mut val = skin * (1.0 + shade);
            for side in [-1.0, 1.0] {
                // Brows: a band above each eye, arched, made of strands.
                let (bu, bv) = (
                    (u - side * half_ipd) / BROW_MM.1,
                    v + BROW_MM.0 - 4.0 * ((u - side * half_ipd) / BROW_MM.1).powi(2),
                );
                if bu.abs() < 1.0 && bv.abs() < 2.0 * BROW_MM.2 {
                    let band = (-(bv / BROW_MM.2).powi(2) * 2.0).exp() * (1.0 - bu.powi(4));
                    let hair: f64 = strands
                        .iter()
                        .map(|&(su, sv, slant, a)| {
                            let du = bu * BROW_MM.1 - su * BROW_MM.1;
                            let dv = bv - sv * BROW_MM.2 - slant * du;
                            if du.abs() < 2.0 {
                                a * (-(dv / 0.25).powi(2)).exp() * (1.0 - (du / 2.0).powi(2))
                            } else {
                                0.0
                            }
                        })
                        .sum::<f64>()
                        .min(1.0);
                    val -= (skin - brow_level) * band * (0.5 + 0.5 * hair);
                }
                // Nostrils: dark, round, eye-sized blobs below the eyes.
                let (nu, nv) = (
                    (u - side * NOSTRIL_MM.1) / NOSTRIL_MM.2,
                    (v - NOSTRIL_MM.0) / NOSTRIL_MM.3,
                );
                let dn = (nu * nu + nv * nv).sqrt();
                let nostril = 1.0 - ((dn - 1.0) * 6.0 + 0.5).clamp(0.0, 1.0);
                val = val * (1.0 - nostril) + 0.06 * nostril;
            }
            val = background * (1.0 - on_face) + val * on_face;
            val += noise.sample(&mut rng);
            // The eyes, through their openings.
            for (u_mm, img, truth, given_alpha) in &eyes {
                let (du, dv) = ((u - u_mm) * across, v * down);
                let e =
                    ((du / OPENING_HALF_MM.0).powi(2) + (dv / OPENING_HALF_MM.1).powi(2)).sqrt();
                let feather = OPENING_FEATHER_MM / OPENING_HALF_MM.1;
                let mut alpha = (1.0 - (e - 1.0) / feather).clamp(0.0, 1.0);
                if alpha <= 0.0 {
                    continue;
                }
                let px = truth.limbus.x as f64 + du * s;
                let py = truth.limbus.y as f64 + dv * s;
                if let Some(a) = given_alpha {
                    alpha *= a.sample(px as f32, py as f32).unwrap_or(0.0) as f64;
                    if alpha <= 0.0 {
                        continue;
                    }
                }
                if let Some(p) = img.sample(px as f32, py as f32) {
                    val = val * (1.0 - alpha) + p as f64 * alpha;
                }
            }
            data[y * w + x] = ((val.clamp(0.0, 1.0) * 255.0).round() / 255.0) as f32;
        }
    }
    let placed = eyes
        .into_iter()
        .map(|(u_mm, _, t, _)| {
            let (cx, cy) = to_frame(u_mm, 0.0);
            let moved = |c: Circle| {
                let (dx, dy) = ((c.x - t.limbus.x) as f64, (c.y - t.limbus.y) as f64);
                Circle {
                    x: (cx + dx * cos_r - dy * sin_r) as f32,
                    y: (cy + dx * sin_r + dy * cos_r) as f32,
                    r: c.r,
                }
            };
            let shift = |lid: wfiris_image::Eyelid| wfiris_image::Eyelid {
                apex_x: lid.apex_x + (cx as f32 - t.limbus.x),
                apex_y: lid.apex_y + (cy as f32 - t.limbus.y),
                ..lid
            };
            let truth = GroundTruth {
                pupil: moved(t.pupil),
                limbus: moved(t.limbus),
                upper_lid: shift(t.upper_lid),
                lower_lid: shift(t.lower_lid),
                rotation_deg: t.rotation_deg + pose.roll_deg,
                ..t
            };
            let l = truth.limbus;
            let iris_inside = l.x - l.r >= 0.0
                && l.y - l.r >= 0.0
                && l.x + l.r <= (w - 1) as f32
                && l.y + l.r <= (h - 1) as f32;
            PlacedEye {
                truth,
                iris_inside,
                depth_mm: -u_mm * pose.yaw_deg.to_radians().sin(),
            }
        })
        .collect();
    let img = GreyImage::new(w, h, data).expect("sizes match");
    (
        img,
        FaceTruth {
            person: face.person,
            ipd_mm: face.ipd_mm,
            pose: *pose,
            eyes: placed,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ipd_follows_dodgsons_adults() {
        let ipds: Vec<f64> = (0..400).map(|p| Face::ipd_mm_of(9, p)).collect();
        let n = ipds.len() as f64;
        let mean = ipds.iter().sum::<f64>() / n;
        let sd = (ipds.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        // 400 draws: the mean's standard error is 0.19 mm.
        assert!((mean - HUMAN_IPD_MM.0).abs() < 0.6, "{mean}");
        assert!((sd - HUMAN_IPD_MM.1).abs() < 0.5, "{sd}");
        assert!(ipds.iter().all(|v| (53.0..74.0).contains(v)));
    }

    #[test]
    fn the_eyes_are_where_the_pose_puts_them() {
        let face = Face::new(2005, 11);
        let frame = FaceFrame {
            width: 900,
            height: 700,
            px_per_mm: 8.0,
        };
        let pose = HeadPose {
            x_mm: 6.0,
            y_mm: -4.0,
            roll_deg: 20.0,
            ..HeadPose::default()
        };
        let (img, truth) = render_face(&face, 2, &pose, &frame, &SceneConfig::default());
        let (r, l) = (truth.eyes[0].truth.limbus, truth.eyes[1].truth.limbus);
        // The midpoint is the pose's, the line between the eyes turned by the roll.
        let (mx, my) = (0.5 * (r.x + l.x) as f64, 0.5 * (r.y + l.y) as f64);
        assert!((mx - (450.0 + 6.0 * 8.0)).abs() < 0.01 && (my - (350.0 - 4.0 * 8.0)).abs() < 0.01);
        let angle = ((l.y - r.y) as f64).atan2((l.x - r.x) as f64).to_degrees();
        assert!((angle - 20.0).abs() < 1e-3, "{angle}");
        // The right eye (on the frame's left) has its pupil dark and its iris brighter than the pupil.
        let p = truth.eyes[0].truth.pupil;
        let at = |x: f32, y: f32| img.sample(x, y).unwrap();
        assert!(at(p.x, p.y) < 0.2);
        assert!(at(p.x + 0.5 * (p.r + r.r), p.y) > at(p.x, p.y) + 0.1);
        // Skin away from the eyes, brow above them darker.
        let skin = at(mx as f32, my as f32 + 25.0 * 8.0);
        assert!(skin > 0.5, "{skin}");
    }

    #[test]
    fn a_turned_head_brings_its_eyes_closer_in_the_frame_and_one_of_them_nearer_the_camera() {
        let face = Face::new(2005, 11);
        let frame = FaceFrame {
            width: 900,
            height: 700,
            px_per_mm: 8.0,
        };
        let cfg = SceneConfig::default();
        let (_, front) = render_face(&face, 2, &HeadPose::default(), &frame, &cfg);
        for (yaw, pitch) in [(30.0f64, 0.0f64), (-45.0, 0.0), (0.0, 25.0), (20.0, -15.0)] {
            let pose = HeadPose {
                yaw_deg: yaw,
                pitch_deg: pitch,
                ..HeadPose::default()
            };
            let (img, truth) = render_face(&face, 2, &pose, &frame, &cfg);
            let (r, l) = (&truth.eyes[0], &truth.eyes[1]);
            // Seen from afar, the pupils' distance foreshortens by cos(yaw); pitch, about the eyes' line, leaves it.
            let gap_mm = (l.truth.limbus.x - r.truth.limbus.x) as f64 / frame.px_per_mm;
            let expected = face.ipd_mm * yaw.to_radians().cos();
            assert!(
                (gap_mm - expected).abs() < 0.01,
                "{yaw}°: {gap_mm} against {expected}"
            );
            assert!((l.truth.limbus.y - r.truth.limbus.y).abs() < 1e-3);
            // The eyes look at the camera: their irises are the frontal face's, round, pupils dark.
            for (e, f) in truth.eyes.iter().zip(&front.eyes) {
                assert_eq!(e.truth.limbus.r, f.truth.limbus.r);
                assert_eq!(e.truth.pupil.r, f.truth.pupil.r);
                assert!(img.sample(e.truth.pupil.x, e.truth.pupil.y).unwrap() < 0.2);
            }
            // Positive yaw takes the left eye (the frame's right) away from the camera by half the IPD × sin(yaw).
            let half = 0.5 * face.ipd_mm * yaw.to_radians().sin();
            assert!((l.depth_mm + half).abs() < 1e-9 && (r.depth_mm - half).abs() < 1e-9);
        }
    }

    #[test]
    fn a_given_eye_is_set_where_the_pose_puts_the_eye_at_the_frames_scale() {
        // A synthetic eye rendered at 20 px/mm stands in for a real image: its circles are known exactly.
        let source_cfg = SceneConfig {
            width: 320,
            height: 280,
            px_per_mm: 20.0,
            noise_sigma: 0.0,
            ..SceneConfig::default()
        };
        let (src, src_truth) = crate::render(&EyeIdentity::new(77, 3, Side::Left), 1, &source_cfg);
        let given = GivenEye {
            image: src.clone(),
            px_per_mm: 20.0,
            pupil: src_truth.pupil,
            limbus: src_truth.limbus,
        };
        let face = Face::new(2005, 5);
        let frame = FaceFrame {
            width: 900,
            height: 600,
            px_per_mm: 26.0,
        };
        let pose = HeadPose {
            x_mm: -0.5 * face.ipd_mm + 2.0,
            y_mm: 1.5,
            ..HeadPose::default()
        };
        let quiet = SceneConfig {
            noise_sigma: 0.0,
            ..SceneConfig::default()
        };
        let eyes = FaceEyes {
            left: Some(&given),
            right: None,
        };
        let (img, truth) = render_face_with(&face, eyes, 1, &pose, &frame, &quiet);
        let left = &truth.eyes[1].truth;
        assert_eq!(left.side, Side::Left);
        // Its limbus centre is the left eye's place (2, 1.5) mm from the frame's centre, its radii scaled 26/20.
        let (ex, ey) = (450.0 + 2.0 * 26.0, 300.0 + 1.5 * 26.0);
        assert!((left.limbus.x - ex).abs() < 1e-3 && (left.limbus.y - ey).abs() < 1e-3);
        assert!((left.limbus.r / src_truth.limbus.r - 1.3).abs() < 1e-5);
        assert!((left.pupil.r / src_truth.pupil.r - 1.3).abs() < 1e-5);
        let (pdx, pdy) = (
            left.pupil.x - left.limbus.x,
            src_truth.pupil.y - src_truth.limbus.y,
        );
        assert!((pdx - 1.3 * (src_truth.pupil.x - src_truth.limbus.x)).abs() < 1e-3);
        assert!((left.pupil.y - left.limbus.y - 1.3 * pdy).abs() < 1e-3);
        assert!((left.iris_diameter_mm - 2.0 * src_truth.limbus.r as f64 / 20.0).abs() < 1e-9);
        // The frame's pixels over the iris are the source's, resampled: close to the source at the same place, and
        // far from it one iris-texture scale away.
        let diff = |shift: f32| {
            let (mut sum, mut n) = (0.0f64, 0);
            for y in
                (left.limbus.y - left.limbus.r) as usize..(left.limbus.y + left.limbus.r) as usize
            {
                for x in (left.limbus.x - left.limbus.r) as usize
                    ..(left.limbus.x + left.limbus.r) as usize
                {
                    let (dx, dy) = (x as f32 - left.limbus.x, y as f32 - left.limbus.y);
                    if dx.hypot(dy) > 0.9 * left.limbus.r {
                        continue;
                    }
                    let (sx, sy) = (
                        src_truth.limbus.x + dx / 1.3 + shift,
                        src_truth.limbus.y + dy / 1.3,
                    );
                    if let Some(v) = src.sample(sx, sy) {
                        sum += (img.at(x, y) - v).abs() as f64;
                        n += 1;
                    }
                }
            }
            sum / n as f64
        };
        let (here, moved) = (diff(0.0), diff(4.0));
        assert!(here < 0.01 && moved > 3.0 * here, "{here} {moved}");
        // The skin round it takes the source's border level; past the source's edge the frame is skin, not eye.
        let border = border_median(&src, 14);
        let right_of_src = left.limbus.x + 1.3 * (320.0 - src_truth.limbus.x) + 4.0 * 26.0;
        let skin = img.at(right_of_src as usize, left.limbus.y as usize) as f64;
        assert!((skin - border).abs() < 0.05, "{skin} against {border}");
        // The right eye (outside this frame) is the face's own synthetic eye, where render_face puts it.
        let (_, own_truth) = render_face(&face, 1, &pose, &frame, &quiet);
        assert_eq!(own_truth.eyes[0].truth.limbus, truth.eyes[0].truth.limbus);
        assert_eq!(
            own_truth.eyes[0].truth.iris_diameter_mm,
            truth.eyes[0].truth.iris_diameter_mm
        );
    }

    #[test]
    fn an_eye_past_the_edge_is_not_inside() {
        let face = Face::new(2005, 4);
        let frame = FaceFrame {
            width: 400,
            height: 300,
            px_per_mm: 8.0,
        };
        // The midpoint at the frame's centre: at 8 px/mm the eyes (±31.7 mm) sit at x ≈ 200 ± 253 px, outside.
        let (_, truth) = render_face(
            &face,
            1,
            &HeadPose::default(),
            &frame,
            &SceneConfig::default(),
        );
        assert!(truth.eyes.iter().all(|e| !e.iris_inside));
        // Moved so that the right eye is at the centre, it alone is inside.
        let pose = HeadPose {
            x_mm: 0.5 * face.ipd_mm,
            ..HeadPose::default()
        };
        let (_, truth) = render_face(&face, 1, &pose, &frame, &SceneConfig::default());
        assert!(truth.eyes[0].iris_inside && !truth.eyes[1].iris_inside);
    }

    #[test]
    fn a_window_draws_the_pixels_the_whole_render_draws() {
        let eye = EyeIdentity::new(2005, 6, Side::Left);
        let scene = SceneConfig::default();
        let (whole, truth) = crate::render(&eye, 2, &scene);
        let window = EyeWindow {
            dx: (-40.0, 25.0),
            dy: (-10.0, 60.0),
        };
        let (part, part_truth) = render_window(&eye, 2, &scene, Some(window));
        assert_eq!(part_truth.limbus, truth.limbus);
        let (cx, cy) = (truth.limbus.x as f64, truth.limbus.y as f64);
        let mut drawn = 0;
        for y in 0..whole.height() {
            for x in 0..whole.width() {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                let (a, b) = (
                    whole.data()[y * whole.width() + x],
                    part.data()[y * part.width() + x],
                );
                if (-40.0..=25.0).contains(&dx) && (-10.0..=60.0).contains(&dy) {
                    // The same value, noise included.
                    assert_eq!(a, b, "({x}, {y})");
                    drawn += 1;
                } else {
                    assert_eq!(b, 0.0, "({x}, {y})");
                }
            }
        }
        assert!(drawn > 60 * 60, "{drawn}");
    }

    #[test]
    fn a_frame_is_the_same_face_whichever_part_of_it_is_drawn() {
        // The right half of a frame, drawn as a frame of its own (the head moved by half the frame), is that half:
        // each eye is drawn only where its opening meets the frame, and the skin's shading is the same.
        let face = Face::new(2005, 8);
        let quiet = SceneConfig {
            noise_sigma: 0.0,
            ..SceneConfig::default()
        };
        let (s, w, h) = (7.0, 1000, 400);
        let pose = HeadPose {
            x_mm: 4.0,
            y_mm: 3.0,
            roll_deg: 6.0,
            ..HeadPose::default()
        };
        let whole = render_face(
            &face,
            1,
            &pose,
            &FaceFrame {
                width: w,
                height: h,
                px_per_mm: s,
            },
            &quiet,
        )
        .0;
        let half = w / 2;
        let right = HeadPose {
            // mid' = half/2 + x'·s must be mid − half = w/2 + x·s − half.
            x_mm: (0.5 * w as f64 + pose.x_mm * s - half as f64 - 0.5 * half as f64) / s,
            ..pose
        };
        let (part, truth) = render_face(
            &face,
            1,
            &right,
            &FaceFrame {
                width: half,
                height: h,
                px_per_mm: s,
            },
            &quiet,
        );
        // The left eye (the frame's right) is in the half, the right eye is not.
        assert!(truth.eyes[1].iris_inside && !truth.eyes[0].iris_inside);
        let mut worst = 0.0f32;
        for y in 0..h {
            for x in 0..half {
                let d = (whole.data()[y * w + half + x] - part.data()[y * half + x]).abs();
                worst = worst.max(d);
            }
        }
        // Equal up to a rounding to the 8-bit level (the sines are summed in another order).
        assert!(worst <= 1.0 / 255.0 + 1e-6, "{worst}");
    }
}
