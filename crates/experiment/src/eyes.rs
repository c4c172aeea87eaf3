//! The eyes an experiment images: best-focus reference images of known scale, synthetic ([`synthetic_pair`],
//! [`Population::synthetic`]) or real, read from a folder in the evaluation layout ([`real_pair`],
//! [`Population::from_folder`]), their scale from the segmented iris and an assumed iris diameter.

use std::path::{Path, PathBuf};

use wfiris_capture::Scene;
use wfiris_image::GreyImage;
use wfiris_iris::{segment, SegmentConfig};
use wfiris_synth::periocular::GivenEye;
use wfiris_synth::{EyeIdentity, SceneConfig, Side};

use crate::error::ExperimentError;

/// Most source images per synthetic eye.
pub const MAX_SOURCES: u32 = 100;
/// A synthetic eye's enrolment references beyond the first are its images from this number on, clear of the
/// probes' 1..=[`MAX_SOURCES`].
pub const ENROLMENT_IMAGE_BASE: u32 = 1000;
/// Most eyes of a synthetic population.
pub const MAX_POPULATION: usize = 10_000;
/// Iris diameters an estimate may assume, mm: well beyond the human range (11.71 ± 0.42 mm; Rüfer, Schröder &
/// Erb, Cornea 24:259, 2005).
pub const IRIS_DIAMETER_RANGE_MM: (f64, f64) = (8.0, 16.0);

/// Checks a number of source images per synthetic eye.
pub fn check_sources(sources: u32) -> Result<(), ExperimentError> {
    if (1..=MAX_SOURCES).contains(&sources) {
        Ok(())
    } else {
        Err(ExperimentError::Invalid {
            field: "sources",
            reason: format!("must be in 1..={MAX_SOURCES}, got {sources}"),
        })
    }
}

/// Checks an assumed iris diameter, mm.
pub fn check_iris_diameter_mm(d: f64) -> Result<(), ExperimentError> {
    let (lo, hi) = IRIS_DIAMETER_RANGE_MM;
    if d.is_finite() && (lo..=hi).contains(&d) {
        Ok(())
    } else {
        Err(ExperimentError::Invalid {
            field: "iris_diameter_mm",
            reason: format!("must be in {lo}..={hi} mm, got {d}"),
        })
    }
}

/// An eye folder's name inside `dir`: one plain path component (no separators, not `.` or `..`), so that a name
/// cannot reach outside the folder of eyes.
fn eye_folder(dir: &Path, name: &str) -> Result<PathBuf, ExperimentError> {
    let mut parts = Path::new(name).components();
    match (parts.next(), parts.next()) {
        (Some(std::path::Component::Normal(_)), None) if !name.contains(['/', '\\']) => {
            Ok(dir.join(name))
        }
        _ => Err(ExperimentError::Eyes {
            path: dir.to_path_buf(),
            reason: format!("'{name}' is not the name of an eye folder in it"),
        }),
    }
}

/// An eye as the experiment sees it: best-focus reference images of known scale.
#[derive(Debug, Clone)]
pub struct EyeSource {
    pub name: String,
    pub scenes: Vec<Scene>,
    /// The iris diameter the distance estimate assumes, mm: for synthetic eyes the human mean
    /// ([`NOMINAL_IRIS_DIAMETER_MM`]), whatever the eye's own; for real eyes of a folder the diameter asked for
    /// (`--iris-diameter-mm`), whatever their modelled own.
    pub iris_diameter_mm: f64,
    /// The eye's own iris diameter, mm, where the simulation knows it: drawn for synthetic eyes, modelled for the real
    /// eyes of a folder ([`modelled_iris_diameter_mm`], which set their scale); ground truth for reports, never read
    /// by an estimator.
    pub true_iris_diameter_mm: Option<f64>,
}

/// The iris diameter the distance estimate assumes for an eye it knows nothing about: the adult mean, 11.71 mm
/// ([`wfiris_synth::HUMAN_IRIS_DIAMETER_MM`]). A synthetic eye's own diameter is drawn from that distribution, so
/// the estimate is wrong by the eye's deviation from the mean (SD 0.42 mm, 3.6 %).
pub const NOMINAL_IRIS_DIAMETER_MM: f64 = wfiris_synth::HUMAN_IRIS_DIAMETER_MM.0;

/// A real eye's own iris diameter as the simulation models it, mm: `assumed_mm` × the adult distribution's
/// relative spread ([`wfiris_synth::HUMAN_IRIS_DIAMETER_MM`]: 11.71 ± 0.42 mm, 3.6 %, held within its central
/// 99 %), at a quantile fixed by the eye's name. A real image does not say how large its iris is: its scale is set
/// from this diameter, while the distance estimate assumes `assumed_mm`, so the estimate errs by the eye's deviation
/// as it would for a person of that iris size (the synthetic eyes draw theirs from the same distribution).
pub fn modelled_iris_diameter_mm(assumed_mm: f64, name: &str) -> f64 {
    // FNV-1a of the name, mixed by SplitMix64's finaliser (FNV alone leaves similar short names' high bits close) →
    // a quantile in (0, 1).
    let fnv = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let mut h = fnv.wrapping_add(0x9E37_79B9_7F4A_7C15);
    h = (h ^ (h >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^= h >> 31;
    let u = ((h >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    assumed_mm * wfiris_synth::human_iris_diameter_mm(u) / wfiris_synth::HUMAN_IRIS_DIAMETER_MM.0
}

/// The synthetic scenes: 700×620 at 40 px/mm, finer than the sensor's sampling at every distance.
pub fn synthetic_scene(seed: u64) -> SceneConfig {
    SceneConfig {
        width: 700,
        height: 620,
        px_per_mm: 40.0,
        seed,
        // The camera adds the corneal reflection at its true radiance (at the pupil's centre).
        specular_spot: false,
        ..SceneConfig::default()
    }
}

/// Image `k` of a synthetic eye as a scene: its scale, and its corneal apex at the pupil's centre (the eye looks at
/// the lens).
pub fn synthetic_eye_scene(eye: &EyeIdentity, k: u32, cfg: &SceneConfig) -> Scene {
    let (image, truth) = wfiris_synth::render(eye, k, cfg);
    Scene {
        image,
        mm_per_px: 1.0 / cfg.px_per_mm,
        corneal_apex_px: None,
    }
    .with_corneal_apex(truth.pupil.x as f64, truth.pupil.y as f64)
}

/// A synthetic eye: probes are its images 1..=sources, the enrolment reference its image 0.
pub fn synthetic_eye(eye: &EyeIdentity, sources: u32, cfg: &SceneConfig) -> (EyeSource, Scene) {
    let scene = |k| synthetic_eye_scene(eye, k, cfg);
    (
        EyeSource {
            name: format!("{:03}{}", eye.person, eye.side.letter()),
            scenes: (1..=sources.max(1)).map(scene).collect(),
            iris_diameter_mm: NOMINAL_IRIS_DIAMETER_MM,
            true_iris_diameter_mm: Some(2.0 * eye.iris_radius_mm),
        },
        scene(0),
    )
}

/// The synthetic default (paper Sec. 4): person 1's left eye, enrolled from its image 0, and the same person's
/// right eye as the impostor; probes cycle through images 1..=sources of each. Returns (enrolled, impostor,
/// enrolment reference).
pub fn synthetic_pair(sources: u32, seed: u64) -> (EyeSource, EyeSource, Scene) {
    let cfg = synthetic_scene(seed);
    let (left, enrol) = synthetic_eye(&EyeIdentity::new(seed, 1, Side::Left), sources, &cfg);
    let (right, _) = synthetic_eye(&EyeIdentity::new(seed, 1, Side::Right), sources, &cfg);
    (left, right, enrol)
}

/// An eye's other images split by session: those of `first`'s session (all of them where names carry no session),
/// then the others, each in order.
fn by_session<T>(first: &Path, images: Vec<(PathBuf, T)>) -> (Vec<T>, Vec<T>) {
    let session = session_of(first);
    let (same, other): (Vec<_>, Vec<_>) = images
        .into_iter()
        .partition(|(p, _)| session.is_none() || session_of(p) == session);
    (
        same.into_iter().map(|(_, t)| t).collect(),
        other.into_iter().map(|(_, t)| t).collect(),
    )
}

/// CASIA-style names NNN_S_K.ext: the session S, if the name has that shape.
fn session_of(path: &Path) -> Option<String> {
    let stem = path.file_stem()?.to_str()?;
    let parts: Vec<&str> = stem.split('_').collect();
    (parts.len() == 3).then(|| parts[1].to_string())
}

/// The files (or, with `dirs`, the sub-folders) of `dir`, sorted by name.
pub fn sorted_entries(dir: &Path, dirs: bool) -> std::io::Result<Vec<PathBuf>> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| if dirs { p.is_dir() } else { p.is_file() })
        .collect();
    out.sort();
    Ok(out)
}

/// The readable, segmentable images of one eye's folder with their scale (iris diameter taken as `iris_mm`),
/// sorted by name, and how many images could be read but not segmented.
pub fn load_eye(
    segment_cfg: &SegmentConfig,
    folder: &Path,
    iris_mm: f64,
) -> Result<(Vec<(PathBuf, Scene)>, usize), ExperimentError> {
    let eyes_err = |reason: String| ExperimentError::Eyes {
        path: folder.to_path_buf(),
        reason,
    };
    let files = sorted_entries(folder, false).map_err(|e| eyes_err(e.to_string()))?;
    let (mut out, mut skipped) = (Vec::new(), 0);
    for f in files {
        let Ok(img) = GreyImage::open(&f) else {
            continue;
        };
        let Ok(seg) = segment(&img, segment_cfg) else {
            skipped += 1;
            continue;
        };
        out.push((
            f,
            Scene::from_iris(img, 2.0 * seg.limbus.r as f64, iris_mm)?
                .with_corneal_apex(seg.pupil.x as f64, seg.pupil.y as f64),
        ));
    }
    if out.is_empty() {
        return Err(eyes_err("no readable, segmentable eye images".into()));
    }
    Ok((out, skipped))
}

/// One eye image as an eye to capture: its scale from the segmented iris (diameter taken as `iris_mm`), named by
/// the file's stem; it is both the enrolment reference and the only probe source.
pub fn image_eye(
    segment_cfg: &SegmentConfig,
    path: &Path,
    iris_mm: f64,
) -> Result<(EyeSource, Scene), ExperimentError> {
    check_iris_diameter_mm(iris_mm)?;
    let origin = path.display().to_string();
    let img = GreyImage::open(path).map_err(|e| {
        ExperimentError::EyeImage(wfiris_iris::IrisError::from(e).with_origin(&origin))
    })?;
    let name = path
        .file_stem()
        .map_or("eye".into(), |s| s.to_string_lossy().to_string());
    eye_of_image(segment_cfg, img, &name, iris_mm).map_err(|e| match e {
        ExperimentError::EyeImage(e) => ExperimentError::EyeImage(e.with_origin(&origin)),
        other => other,
    })
}

/// [`image_eye`] of an image held in memory, named `name`.
pub fn eye_of_image(
    segment_cfg: &SegmentConfig,
    img: GreyImage,
    name: &str,
    iris_mm: f64,
) -> Result<(EyeSource, Scene), ExperimentError> {
    check_iris_diameter_mm(iris_mm)?;
    let seg = segment(&img, segment_cfg).map_err(ExperimentError::EyeImage)?;
    let scene = Scene::from_iris(img, 2.0 * seg.limbus.r as f64, iris_mm)?
        .with_corneal_apex(seg.pupil.x as f64, seg.pupil.y as f64);
    Ok((
        EyeSource {
            name: name.to_string(),
            scenes: vec![scene.clone()],
            iris_diameter_mm: iris_mm,
            true_iris_diameter_mm: None,
        },
        scene,
    ))
}

/// One real eye: its first image is the enrolment reference and the probes cycle through the other images of its
/// session (the paper's rig took its probes in one sitting), or the first image again if it has no others.
pub fn real_eye(images: Vec<(PathBuf, Scene)>, name: &str, iris_mm: f64) -> (EyeSource, Scene) {
    let (eye, mut references) = real_eye_references(images, name, iris_mm);
    (eye, references.swap_remove(0))
}

/// [`real_eye`] with every enrolment reference it has: the first image, then the images of its other sessions
/// (never probes), in name order — a multi-capture enrolment draws on them in turn.
pub fn real_eye_references(
    images: Vec<(PathBuf, Scene)>,
    name: &str,
    iris_mm: f64,
) -> (EyeSource, Vec<Scene>) {
    let mut own = images;
    let (first_path, first) = own.remove(0);
    let (same, other) = by_session(&first_path, own);
    let mut references = vec![first.clone()];
    references.extend(other);
    let probes = if same.is_empty() {
        vec![first.clone()]
    } else {
        same
    };
    (
        EyeSource {
            name: name.to_string(),
            scenes: probes,
            iris_diameter_mm: iris_mm,
            true_iris_diameter_mm: None,
        },
        references,
    )
}

/// Two real eyes of `dir`: `enrolled` as [`real_eye`] (with its enrolment reference), and `impostor`, whose probes
/// are its first session. Returns (enrolled, impostor, enrolment reference).
pub fn real_pair(
    segment_cfg: &SegmentConfig,
    dir: &Path,
    enrolled: &str,
    impostor: &str,
    iris_mm: f64,
) -> Result<(EyeSource, EyeSource, Scene), ExperimentError> {
    check_iris_diameter_mm(iris_mm)?;
    if enrolled == impostor {
        return Err(ExperimentError::Invalid {
            field: "impostor",
            reason: format!("'{impostor}' is the enrolled eye: an eye cannot be its own impostor"),
        });
    }
    let (own_mm, other_mm) = (
        modelled_iris_diameter_mm(iris_mm, enrolled),
        modelled_iris_diameter_mm(iris_mm, impostor),
    );
    let (own, _) = load_eye(segment_cfg, &eye_folder(dir, enrolled)?, own_mm)?;
    let (mut eye, first) = real_eye(own, enrolled, iris_mm);
    eye.true_iris_diameter_mm = Some(own_mm);
    let (other, _) = load_eye(segment_cfg, &eye_folder(dir, impostor)?, other_mm)?;
    let other_session = session_of(&other[0].0);
    let other_scenes: Vec<Scene> = other
        .into_iter()
        .filter(|(p, _)| other_session.is_none() || session_of(p) == other_session)
        .map(|(_, s)| s)
        .collect();
    Ok((
        eye,
        EyeSource {
            name: impostor.to_string(),
            scenes: other_scenes,
            iris_diameter_mm: iris_mm,
            true_iris_diameter_mm: Some(other_mm),
        },
        first,
    ))
}

/// A real eye to set into a face ([`wfiris_synth::periocular::render_face_with`]): its enrolment reference and its
/// probe images with the circles the segmenter found in them (estimates, not truth: a real image holds no truth).
#[derive(Debug, Clone)]
pub struct RealFaceEye {
    pub name: String,
    /// Its enrolment references, as the sweep's for a real eye ([`real_eye_references`]): its first image (the
    /// single-capture enrolment), then the images of its other sessions.
    pub references: Vec<Scene>,
    /// The other images of its first session (the first image if it has none), each with its scale and segmented
    /// pupil and limbus.
    pub probes: Vec<GivenEye>,
    /// Its iris radius as modelled ([`modelled_iris_diameter_mm`] / 2), mm.
    pub iris_radius_mm: f64,
}

/// The first `count` eye folders of `dir` (the evaluation layout, sorted by name) that have a segmentable image, as
/// eyes to set into faces, each scaled as [`Population::from_folder`] scales it (its iris diameter modelled about
/// `iris_mm`). Fewer than `count` such folders is an error that says how many there are.
pub fn real_face_eyes(
    segment_cfg: &SegmentConfig,
    dir: &Path,
    iris_mm: f64,
    count: usize,
) -> Result<Vec<RealFaceEye>, ExperimentError> {
    check_iris_diameter_mm(iris_mm)?;
    let err = |reason: String| ExperimentError::Eyes {
        path: dir.to_path_buf(),
        reason,
    };
    let folders = sorted_entries(dir, true).map_err(|e| err(e.to_string()))?;
    let mut out = Vec::with_capacity(count);
    for folder in &folders {
        if out.len() == count {
            break;
        }
        let name = folder
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().to_string());
        let own_mm = modelled_iris_diameter_mm(iris_mm, &name);
        let Ok(files) = sorted_entries(folder, false) else {
            continue;
        };
        // Each image's scale is its own: its segmented limbus spans the eye's modelled diameter.
        let mut images: Vec<(PathBuf, GivenEye)> = Vec::new();
        for f in files {
            let Ok(img) = GreyImage::open(&f) else {
                continue;
            };
            let Ok(seg) = segment(&img, segment_cfg) else {
                continue;
            };
            let given = GivenEye {
                px_per_mm: 2.0 * seg.limbus.r as f64 / own_mm,
                image: img,
                pupil: seg.pupil,
                limbus: seg.limbus,
            };
            images.push((f, given));
        }
        if images.is_empty() {
            continue;
        }
        let (first_path, first_given) = images.remove(0);
        let scene_of = |g: &GivenEye| -> Result<Scene, ExperimentError> {
            Ok(
                Scene::from_iris(g.image.clone(), 2.0 * g.limbus.r as f64, own_mm)?
                    .with_corneal_apex(g.pupil.x as f64, g.pupil.y as f64),
            )
        };
        let (mut probes, other) = by_session(&first_path, images);
        let mut references = vec![scene_of(&first_given)?];
        for g in &other {
            references.push(scene_of(g)?);
        }
        if probes.is_empty() {
            probes.push(first_given);
        }
        out.push(RealFaceEye {
            name,
            references,
            probes,
            iris_radius_mm: 0.5 * own_mm,
        });
    }
    if out.len() < count {
        return Err(err(format!(
            "needs {count} eye folders with segmentable images, has {}",
            out.len()
        )));
    }
    Ok(out)
}

/// A population: each eye with its enrolment reference, a description, and the images that could not be used.
#[derive(Debug, Clone)]
pub struct Population {
    /// Each eye and its enrolment references (at least one; the first is the single-capture enrolment's).
    pub eyes: Vec<(EyeSource, Vec<Scene>)>,
    pub description: String,
    pub skipped: usize,
}

impl Population {
    /// `n` synthetic eyes: persons 1, 2, … both sides, each with `references` enrolment references (its image 0,
    /// then images [`ENROLMENT_IMAGE_BASE`] + 1, + 2, …, never probes).
    pub fn synthetic(
        n: usize,
        sources: u32,
        seed: u64,
        references: u32,
    ) -> Result<Self, ExperimentError> {
        if !(2..=MAX_POPULATION).contains(&n) {
            return Err(ExperimentError::Invalid {
                field: "population",
                reason: format!("at least 2 eyes and at most {MAX_POPULATION}, got {n}"),
            });
        }
        check_sources(sources)?;
        let cfg = synthetic_scene(seed);
        let eyes = (0..n)
            .map(|i| {
                let side = if i % 2 == 0 { Side::Left } else { Side::Right };
                let id = EyeIdentity::new(seed, (i / 2 + 1) as u32, side);
                let (eye, first) = synthetic_eye(&id, sources, &cfg);
                let mut refs = vec![first];
                refs.extend(
                    (1..references.max(1))
                        .map(|k| synthetic_eye_scene(&id, ENROLMENT_IMAGE_BASE + k, &cfg)),
                );
                (eye, refs)
            })
            .collect();
        Ok(Self {
            eyes,
            description: format!("{n} synthetic eyes"),
            skipped: 0,
        })
    }

    /// Every eye folder of `dir` (the evaluation layout) with at least one segmentable image; folders without one
    /// count as skipped.
    pub fn from_folder(
        segment_cfg: &SegmentConfig,
        dir: &Path,
        iris_mm: f64,
    ) -> Result<Self, ExperimentError> {
        check_iris_diameter_mm(iris_mm)?;
        let folders = sorted_entries(dir, true).map_err(|e| ExperimentError::Eyes {
            path: dir.to_path_buf(),
            reason: e.to_string(),
        })?;
        let (mut eyes, mut skipped) = (Vec::new(), 0);
        for folder in &folders {
            let name = folder
                .file_name()
                .map_or(String::new(), |n| n.to_string_lossy().to_string());
            let own_mm = modelled_iris_diameter_mm(iris_mm, &name);
            match load_eye(segment_cfg, folder, own_mm) {
                Ok((images, s)) => {
                    skipped += s;
                    let (mut eye, references) = real_eye_references(images, &name, iris_mm);
                    eye.true_iris_diameter_mm = Some(own_mm);
                    eyes.push((eye, references));
                }
                Err(_) => skipped += 1,
            }
        }
        if eyes.len() < 2 {
            return Err(ExperimentError::Eyes {
                path: dir.to_path_buf(),
                reason: "needs at least 2 eye folders with segmentable images".into(),
            });
        }
        Ok(Self {
            description: format!("{} eyes from {}", eyes.len(), dir.display()),
            eyes,
            skipped,
        })
    }
}

/// `wfiris evaluate` on synthetic eyes rendered in memory: `persons` people × both eyes × images 1..=`images_per_eye`
/// of `scene` (what `wfiris synth` writes), encoded on all cores and every pair scored — the synthetic eyes'
/// calibration against a real database's figures.
pub fn evaluate_synthetic(
    pipeline: &wfiris_iris::Pipeline,
    scene: &SceneConfig,
    persons: u32,
    images_per_eye: u32,
) -> Result<wfiris_iris::evaluate::EvaluationReport, ExperimentError> {
    use wfiris_iris::evaluate::{enroll_all_with, evaluate};
    let ids: Vec<EyeIdentity> = (1..=persons)
        .flat_map(|p| [Side::Left, Side::Right].map(|s| EyeIdentity::new(scene.seed, p, s)))
        .collect();
    // Each "file" names its eye and image: `<eye index>/<image>`.
    let files: Vec<(String, PathBuf)> = (0..ids.len())
        .flat_map(|i| {
            (1..=images_per_eye).map(move |k| {
                (
                    wfiris_synth::eye_folder(
                        1 + i as u32 / 2,
                        if i % 2 == 0 { Side::Left } else { Side::Right },
                    ),
                    PathBuf::from(format!("{i}/{k}")),
                )
            })
        })
        .collect();
    let load = |p: &Path| -> wfiris_iris::Result<GreyImage> {
        let mut parts = p.iter().filter_map(|c| c.to_str()?.parse::<usize>().ok());
        let (i, k) = (parts.next().unwrap_or(0), parts.next().unwrap_or(1));
        Ok(wfiris_synth::render(&ids[i], k as u32, scene).0)
    };
    evaluate(pipeline, &enroll_all_with(pipeline, &files, &load, &|| {}))
        .map_err(ExperimentError::EyeImage)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_eyes_modelled_diameters_follow_the_adult_spread_around_the_assumed_one() {
        let names: Vec<String> = (1..=2000).map(|i| format!("{i:03}")).collect();
        let d: Vec<f64> = names
            .iter()
            .map(|n| modelled_iris_diameter_mm(11.0, n))
            .collect();
        // Fixed by the name: the same eye gets the same diameter in every run.
        assert_eq!(d[6], modelled_iris_diameter_mm(11.0, "007"));
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let sd = (d.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt();
        // Rüfer et al. 2005: SD 0.42 of 11.71 mm (3.59 %); the outer 1 % held at the central 99 %'s bounds (SD ×0.995).
        assert!((mean / 11.0 - 1.0).abs() < 0.003, "mean {mean}");
        assert!((sd / 11.0 - 0.0359 * 0.995).abs() < 0.002, "sd {sd}");
        // The central 99 %: 11.71 ± 2.576 × 0.42 mm, scaled to the assumed 11 mm.
        let (lo, hi) = (
            (11.71 - 2.5758 * 0.42) / 11.71 * 11.0,
            (11.71 + 2.5758 * 0.42) / 11.71 * 11.0,
        );
        assert!(d.iter().all(|&v| v >= lo - 1e-4 && v <= hi + 1e-4));
    }
}
