//! Evaluation over a folder of eyes: every same-folder pair genuine, every cross-folder pair impostor, each
//! unordered pair once; score distributions, d′, EER, FNMR at fixed FMRs and the DET curve.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;
use wfiris_image::{GreyImage, ImageError};

use crate::code::{IrisCode, Probe};
use crate::error::{IrisError, Result};
use crate::metrics::{d_prime, mean_std, Roc};
use crate::pipeline::Pipeline;

/// The image files of a dataset: (eye folder name, path), sorted.
pub fn list_dataset(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let io = |e: std::io::Error| {
        IrisError::Image(ImageError::File {
            path: dir.display().to_string(),
            reason: e.to_string(),
        })
    };
    let mut out = Vec::new();
    let mut eyes: Vec<_> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .collect();
    eyes.sort_by_key(|e| e.file_name());
    for eye in eyes {
        let name = eye.file_name().to_string_lossy().to_string();
        let mut files: Vec<PathBuf> = std::fs::read_dir(eye.path())
            .map_err(io)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| is_image(p))
            .collect();
        files.sort();
        out.extend(files.into_iter().map(|p| (name.clone(), p)));
    }
    if out.is_empty() {
        return Err(IrisError::Image(ImageError::File {
            path: dir.display().to_string(),
            reason: "no images found (expected one sub-folder of images per eye)".into(),
        }));
    }
    Ok(out)
}

fn is_image(p: &Path) -> bool {
    matches!(
        p.extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .as_deref(),
        Some("png" | "jpg" | "jpeg" | "bmp" | "tif" | "tiff" | "pgm" | "pnm")
    )
}

/// One image's outcome.
#[derive(Debug, Clone)]
pub struct EnrolledImage {
    pub eye: String,
    pub path: PathBuf,
    pub code: std::result::Result<IrisCode, String>,
    pub seconds: f64,
}

/// The figures of an evaluation, scores in the s = 1 − 2·HD convention.
#[derive(Debug, Clone, Serialize)]
pub struct EvaluationReport {
    pub images: usize,
    pub failed_to_enroll: usize,
    pub failures: Vec<String>,
    pub genuine_pairs: usize,
    pub impostor_pairs: usize,
    /// Genuine pairs that could not be compared because an image failed to enrol (counted as false non-matches).
    pub genuine_pairs_failed: usize,
    pub genuine_mean: f64,
    pub genuine_std: f64,
    pub impostor_mean: f64,
    pub impostor_std: f64,
    pub d_prime: f64,
    pub eer: f64,
    pub eer_threshold: f64,
    pub fnmr_at_fmr: std::collections::BTreeMap<String, f64>,
    /// FMR and FNMR at the configured decision threshold.
    pub threshold: f64,
    pub fmr_at_threshold: f64,
    pub fnmr_at_threshold: f64,
    pub seconds_per_image: f64,
    #[serde(skip)]
    pub genuine_scores: Vec<f64>,
    #[serde(skip)]
    pub impostor_scores: Vec<f64>,
}

/// Encodes every image on all cores, calling `progress` after each.
pub fn enroll_all(
    pipeline: &Pipeline,
    files: &[(String, PathBuf)],
    progress: &(dyn Fn() + Sync),
) -> Vec<EnrolledImage> {
    enroll_all_with(pipeline, files, &|p| Ok(GreyImage::open(p)?), progress)
}

/// [`enroll_all`] with the images read by `load` (a camera's frames decoded, say).
pub fn enroll_all_with(
    pipeline: &Pipeline,
    files: &[(String, PathBuf)],
    load: &(dyn Fn(&Path) -> crate::Result<GreyImage> + Sync),
    progress: &(dyn Fn() + Sync),
) -> Vec<EnrolledImage> {
    files
        .par_iter()
        .map(|(eye, path)| {
            let t = std::time::Instant::now();
            let code = load(path)
                .and_then(|img| pipeline.encode(&img))
                .map(|e| e.code)
                .map_err(|e| e.with_origin(&path.display().to_string()).to_string());
            let seconds = t.elapsed().as_secs_f64();
            progress();
            EnrolledImage {
                eye: eye.clone(),
                path: path.clone(),
                code,
                seconds,
            }
        })
        .collect()
}

/// Scores every unordered pair and summarises.
pub fn evaluate(pipeline: &Pipeline, images: &[EnrolledImage]) -> Result<EvaluationReport> {
    let cfg = &pipeline.config().matching;
    // An evaluation needs codes to compare: without them its rates would be numbers of nothing (NaN means, a 50 %
    // "EER").
    let encoded = images.iter().filter(|im| im.code.is_ok()).count();
    if encoded < 2 {
        let first = images.iter().find_map(|im| im.code.as_ref().err());
        return Err(IrisError::Evaluation(format!(
            "{encoded} of {} images could be encoded, too few to compare{}",
            images.len(),
            first.map_or(String::new(), |e| format!(" (first failure: {e})"))
        )));
    }
    let probes: Vec<Option<Probe>> = images
        .iter()
        .map(|im| im.code.as_ref().ok().map(|c| Probe::new(c, cfg.max_shift)))
        .collect();
    let pairs: Vec<(usize, usize)> = (0..images.len())
        .flat_map(|i| (i + 1..images.len()).map(move |j| (i, j)))
        .collect();
    let scored: Vec<(bool, Option<f64>)> = pairs
        .par_iter()
        .map(|&(i, j)| {
            let genuine = images[i].eye == images[j].eye;
            let score = match (&probes[i], &images[j].code) {
                (Some(p), Ok(c)) => p.compare(c, cfg).ok().map(|s| s.score),
                _ => None,
            };
            (genuine, score)
        })
        .collect();
    let mut genuine = Vec::new();
    let mut impostor = Vec::new();
    let (mut genuine_pairs, mut impostor_pairs, mut genuine_failed) = (0, 0, 0);
    for (g, s) in scored {
        if g {
            genuine_pairs += 1;
            match s {
                Some(s) => genuine.push(s),
                None => genuine_failed += 1,
            }
        } else {
            impostor_pairs += 1;
            if let Some(s) = s {
                impostor.push(s);
            }
        }
    }
    // Both kinds of comparison are needed for error rates: one eye has no impostors, one image per eye no
    // genuine pairs.
    if genuine.is_empty() || impostor.is_empty() {
        return Err(IrisError::Evaluation(format!(
            "{} genuine and {} impostor comparisons: an evaluation needs both (at least two eyes, one with two \
             encoded images)",
            genuine.len(),
            impostor.len()
        )));
    }
    let failures: Vec<String> = images
        .iter()
        .filter_map(|im| im.code.as_ref().err().map(|e| e.to_string()))
        .collect();
    let (gm, gs) = mean_std(&genuine);
    let (im, is) = mean_std(&impostor);
    let d_prime = d_prime(&genuine, &impostor);
    let roc = Roc::new(&genuine, genuine_failed, &impostor);
    let (eer, eer_threshold) = roc.eer();
    let mut fnmr_at_fmr = std::collections::BTreeMap::new();
    for (key, fmr) in [("0.01", 1e-2), ("0.001", 1e-3), ("0.0001", 1e-4)] {
        fnmr_at_fmr.insert(key.to_string(), roc.fnmr_at_fmr(fmr));
    }
    let t = cfg.threshold;
    Ok(EvaluationReport {
        images: images.len(),
        failed_to_enroll: failures.len(),
        failures,
        genuine_pairs,
        impostor_pairs,
        genuine_pairs_failed: genuine_failed,
        genuine_mean: gm,
        genuine_std: gs,
        impostor_mean: im,
        impostor_std: is,
        d_prime,
        eer,
        eer_threshold,
        fnmr_at_fmr,
        threshold: t,
        fmr_at_threshold: roc.fmr(t),
        fnmr_at_threshold: roc.fnmr(t),
        seconds_per_image: images.iter().map(|i| i.seconds).sum::<f64>()
            / images.len().max(1) as f64,
        genuine_scores: genuine,
        impostor_scores: impostor,
    })
}
