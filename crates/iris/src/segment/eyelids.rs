//! Eyelids: the parabolas above and below the pupil across which the intensity steps most (Daugman's operator
//! along parabolas instead of circles).

use super::working::Working;
use wfiris_image::GreyImage;
use wfiris_image::{Circle, Eyelid};

/// Finds the upper and lower eyelids (full-resolution px), searching at half the working resolution.
pub(super) fn find(
    work: &Working,
    pupil: Circle,
    limbus: Circle,
    texture_step: f32,
) -> (Option<Eyelid>, Option<Eyelid>) {
    let hs = work.half_scale;
    let lid = |upper: bool| {
        find_eyelid(
            &work.half,
            pupil.scaled(1.0 / hs),
            limbus.scaled(1.0 / hs),
            upper,
            texture_step,
        )
        .map(|l| l.scaled(hs))
    };
    (lid(true), lid(false))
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
            let Some(score) = mean_step(img, lid, &xs, pupil, limbus) else {
                continue;
            };
            if best.is_none_or(|(b, _)| score > b) {
                best = Some((score, lid));
            }
        }
        d += 0.75;
    }
    best.filter(|(score, _)| *score > 2.5 * texture_step)
        .map(|(_, lid)| lid)
}

/// The mean |I(x, y − 2) − I(x, y + 2)| across `lid` at the columns `xs`, over its points inside the limbus and
/// clear of the pupil; `None` with fewer than 12 such points.
fn mean_step(
    img: &GreyImage,
    lid: Eyelid,
    xs: &[f32],
    pupil: Circle,
    limbus: Circle,
) -> Option<f32> {
    let band = 2.0f32;
    let (mut s, mut n) = (0.0f32, 0u32);
    for &x in xs {
        let y = lid.y_at(x);
        let inside = (x - limbus.x).powi(2) + (y - limbus.y).powi(2) < (limbus.r * limbus.r);
        let in_pupil = (x - pupil.x).powi(2) + (y - pupil.y).powi(2) < (pupil.r + 2.0).powi(2);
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
        return None;
    }
    Some(s / n as f32)
}
