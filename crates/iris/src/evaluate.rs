//! Evaluation over a folder of eyes: every same-folder pair genuine, every cross-folder pair impostor, each
//! unordered pair once; score distributions, d′, EER, FNMR at fixed FMRs and the DET curve.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;
use wfiris_image::ImageError;

use crate::code::{IrisCode, Probe};
use crate::error::{IrisError, Result};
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
    files
        .par_iter()
        .map(|(eye, path)| {
            let t = std::time::Instant::now();
            let code = pipeline
                .encode_file(path)
                .map(|e| e.code)
                .map_err(|e| e.to_string());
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
    let failures: Vec<String> = images
        .iter()
        .filter_map(|im| im.code.as_ref().err().map(|e| e.to_string()))
        .collect();
    let (gm, gs) = mean_std(&genuine);
    let (im, is) = mean_std(&impostor);
    let d_prime = (gm - im).abs() / ((gs * gs + is * is) / 2.0).sqrt().max(1e-12);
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

fn mean_std(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var =
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len().max(2).saturating_sub(1) as f64;
    (m, var.sqrt())
}

/// Error rates as functions of the threshold t (accept when s ≥ t). Genuine comparisons that could not be made
/// count as false non-matches at every threshold.
#[derive(Debug, Clone)]
pub struct Roc {
    genuine: Vec<f64>,
    genuine_failed: usize,
    impostor: Vec<f64>,
}

impl Roc {
    pub fn new(genuine: &[f64], genuine_failed: usize, impostor: &[f64]) -> Self {
        let mut g = genuine.to_vec();
        let mut i = impostor.to_vec();
        g.sort_by(f64::total_cmp);
        i.sort_by(f64::total_cmp);
        Self {
            genuine: g,
            genuine_failed,
            impostor: i,
        }
    }

    /// Fraction of impostor scores ≥ t.
    pub fn fmr(&self, t: f64) -> f64 {
        let below = self.impostor.partition_point(|&s| s < t);
        (self.impostor.len() - below) as f64 / self.impostor.len().max(1) as f64
    }

    /// Fraction of genuine comparisons rejected at t (scores < t, plus failed comparisons).
    pub fn fnmr(&self, t: f64) -> f64 {
        let below = self.genuine.partition_point(|&s| s < t);
        (below + self.genuine_failed) as f64
            / (self.genuine.len() + self.genuine_failed).max(1) as f64
    }

    fn thresholds(&self) -> Vec<f64> {
        let mut t: Vec<f64> = self.genuine.iter().chain(&self.impostor).copied().collect();
        t.push(f64::INFINITY);
        t.sort_by(f64::total_cmp);
        t.dedup();
        t
    }

    /// Equal error rate and its threshold: where FMR and FNMR cross (the mean of the two at the closest threshold).
    pub fn eer(&self) -> (f64, f64) {
        let mut best = (f64::INFINITY, 0.5, 0.0);
        for t in self.thresholds() {
            let (a, b) = (self.fmr(t), self.fnmr(t));
            if (a - b).abs() < best.0 {
                best = ((a - b).abs(), (a + b) / 2.0, t);
            }
        }
        (best.1, best.2)
    }

    /// FNMR at the lowest threshold whose FMR is ≤ `fmr`.
    pub fn fnmr_at_fmr(&self, fmr: f64) -> f64 {
        self.thresholds()
            .into_iter()
            .find(|&t| self.fmr(t) <= fmr)
            .map_or(1.0, |t| self.fnmr(t))
    }

    /// The DET curve: (FMR, FNMR) at every distinct threshold.
    pub fn det(&self) -> Vec<(f64, f64)> {
        self.thresholds()
            .into_iter()
            .map(|t| (self.fmr(t), self.fnmr(t)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separated_scores_have_zero_error_and_overlap_is_measured() {
        let roc = Roc::new(&[0.6, 0.7, 0.8], 0, &[0.0, 0.1, 0.2]);
        assert_eq!(roc.eer().0, 0.0);
        assert_eq!(roc.fnmr_at_fmr(1e-3), 0.0);
        // One genuine below every impostor: FNMR 1/3 until the threshold passes all impostors.
        let roc = Roc::new(&[-0.1, 0.7, 0.8], 0, &[0.0, 0.1, 0.2]);
        assert!((roc.fnmr_at_fmr(1e-3) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(roc.fmr(0.15), 1.0 / 3.0);
        // Failed genuine comparisons count against FNMR at every threshold.
        let roc = Roc::new(&[0.9], 1, &[0.0]);
        assert_eq!(roc.fnmr(-10.0), 0.5);
    }
}
