//! K-fold cross-validation over identities: an estimate of the error rates of the encoder and matching choices
//! that were not made on the eyes they are measured on.
//!
//! **Folds.** The distinct eye names (folder names) are sorted; fold f (0-based) holds the eyes with sorted index
//! ⌊f·n/K⌋ ≤ i < ⌊(f+1)·n/K⌋ — contiguous blocks whose sizes differ by at most one (60 eyes in 5 folds: 12 each).
//! Every image of an eye is in its eye's fold, so an identity is never split. K must be in 2..=n.
//!
//! **Choices.** For each held-out fold, every point of a [`Grid`] over the log-Gabor centre frequency f₀
//! (`encoder.cycles_per_revolution`), the fragile-bit fraction (`encoder.fragile_fraction`) and the rotation range
//! (`matching.max_shift`) is scored on the pairs whose two images both lie in the other K − 1 folds, and the point
//! with the lowest FNMR at FMR 10⁻³ there is chosen (ties: the lower EER, then the fewer grid steps from the
//! settings in force, then the earlier point in grid order). The decision threshold is then set on the same
//! training pairs, at the chosen point, where their FMR is 10⁻³ ([`Roc::threshold_at_fmr`]). Only then is the
//! held-out fold scored, on its own pairs (both images in the fold), with the chosen point and threshold.
//!
//! Segmentation and normalisation are not grid parameters: each image is segmented and unwrapped once
//! ([`prepare_all_with`]) and its texture re-encoded at every grid point. Their defaults were developed on
//! CASIA-IrisV1's 60 eyes and are not re-chosen per fold, so on those eyes this removes the fit of the encoder and
//! matching choices only.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;
use wfiris_image::GreyImage;

use crate::code::{IrisCode, MatchConfig, Probe};
use crate::error::{IrisError, Result};
use crate::metrics::{d_prime, mean_std, Roc};
use crate::normalize::Texture;
use crate::pipeline::{IrisConfig, Pipeline};

/// The false-match rate at which a grid point is chosen and the decision threshold is set on the training folds.
pub const SELECTION_FMR: f64 = 1e-3;

/// The false-match rates at which held-out FNMR is reported (keys as in [`crate::evaluate::EvaluationReport`]).
pub const REPORTED_FMRS: [(&str, f64); 3] = [("0.01", 1e-2), ("0.001", 1e-3), ("0.0001", 1e-4)];

/// The criterion, as stated in reports.
pub const CRITERION: &str = "lowest FNMR at FMR 1e-3 on the training folds' pairs; ties: lower training EER, \
                             then fewer grid steps from the settings in force, then earlier grid order; \
                             threshold: where the training FMR is 1e-3";

/// The folds of `eyes` (names, any order, repeats ignored): K contiguous blocks of the sorted names, fold f holding
/// sorted indices ⌊f·n/K⌋ ≤ i < ⌊(f+1)·n/K⌋. K must be in 2..=n.
pub fn partition(eyes: &[String], folds: usize) -> Result<Vec<Vec<String>>> {
    let mut names: Vec<String> = eyes.to_vec();
    names.sort();
    names.dedup();
    let n = names.len();
    if folds < 2 || folds > n {
        return Err(IrisError::param(
            "folds",
            if n < 2 {
                format!("cross-validation needs at least 2 eyes, the set has {n}")
            } else {
                format!("must be in 2..={n} (the number of eyes), got {folds}")
            },
        ));
    }
    Ok((0..folds)
        .map(|f| names[f * n / folds..(f + 1) * n / folds].to_vec())
        .collect())
}

/// One image, segmented and unwrapped (or why it could not be).
#[derive(Debug, Clone)]
pub struct PreparedImage {
    pub eye: String,
    pub path: PathBuf,
    pub texture: std::result::Result<Texture, String>,
}

/// Segments and normalises every image once, on all cores (with `pipeline`'s segmentation, normalisation and
/// `[quality]` policy), reading each with `load` and calling `progress` after each.
pub fn prepare_all_with(
    pipeline: &Pipeline,
    files: &[(String, PathBuf)],
    load: &(dyn Fn(&Path) -> Result<GreyImage> + Sync),
    progress: &(dyn Fn() + Sync),
) -> Vec<PreparedImage> {
    files
        .par_iter()
        .map(|(eye, path)| {
            let texture = load(path)
                .and_then(|img| pipeline.normalized(&img))
                .map(|(_, texture)| texture)
                .map_err(|e| e.with_origin(&path.display().to_string()).to_string());
            progress();
            PreparedImage {
                eye: eye.clone(),
                path: path.clone(),
                texture,
            }
        })
        .collect()
}

/// A single-precision setting as the decimal it was written as (0.2, not 0.20000000298023224).
fn shortest(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(v as f64)
}

/// The parameters chosen per fold (the settings' single-precision values as the decimals they were written as).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Params {
    /// `encoder.cycles_per_revolution`: the centre frequency f₀, cycles per revolution of the iris.
    pub cycles_per_revolution: f64,
    /// `encoder.fragile_fraction`: the share of weakest responses whose bits are masked.
    pub fragile_fraction: f64,
    /// `matching.max_shift`: rotations tried, ± code columns.
    pub max_shift: usize,
}

impl Params {
    /// The grid parameters of a configuration.
    pub fn of(config: &IrisConfig) -> Self {
        Self {
            cycles_per_revolution: shortest(config.encoder.cycles_per_revolution),
            fragile_fraction: shortest(config.encoder.fragile_fraction),
            max_shift: config.matching.max_shift,
        }
    }

    /// `base` with these parameters.
    pub fn apply(&self, base: &IrisConfig) -> IrisConfig {
        let mut c = base.clone();
        c.encoder.cycles_per_revolution = self.cycles_per_revolution as f32;
        c.encoder.fragile_fraction = self.fragile_fraction as f32;
        c.matching.max_shift = self.max_shift;
        c
    }
}

/// The candidate values of each parameter; the grid is their Cartesian product.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Grid {
    pub cycles_per_revolution: Vec<f64>,
    pub fragile_fraction: Vec<f64>,
    pub max_shift: Vec<usize>,
}

impl Default for Grid {
    /// f₀ on a factor-√2 ladder over two octaves around the default 16 (8, 11, 16, 22, 32 cycles per revolution);
    /// fragile fraction 0.1, 0.2, 0.3; rotation range ±4, ±8, ±12, ±16 columns (±11.25° … ±45° at 128 columns):
    /// 60 points.
    fn default() -> Self {
        Self {
            cycles_per_revolution: vec![8.0, 11.0, 16.0, 22.0, 32.0],
            fragile_fraction: vec![0.1, 0.2, 0.3],
            max_shift: vec![4, 8, 12, 16],
        }
    }
}

/// Adds `v` to a candidate list, kept in order (a NaN sorts last and is refused when its point is validated).
fn insert_sorted(values: &mut Vec<f64>, v: f64) {
    if !values.contains(&v) {
        values.push(v);
    }
    values.sort_by(f64::total_cmp);
}

impl Grid {
    /// The grid with the values of `base` added where they are missing (so that the settings in force are always
    /// a candidate and the tie-break's anchor lies on the grid).
    pub fn including(mut self, base: &Params) -> Self {
        insert_sorted(&mut self.cycles_per_revolution, base.cycles_per_revolution);
        insert_sorted(&mut self.fragile_fraction, base.fragile_fraction);
        if !self.max_shift.contains(&base.max_shift) {
            self.max_shift.push(base.max_shift);
        }
        self.max_shift.sort();
        self
    }

    /// Every point, f₀ outermost, then the fragile fraction, then the rotation range.
    pub fn points(&self) -> Vec<Params> {
        let mut out = Vec::new();
        for &f in &self.cycles_per_revolution {
            for &q in &self.fragile_fraction {
                for &m in &self.max_shift {
                    out.push(Params {
                        cycles_per_revolution: f,
                        fragile_fraction: q,
                        max_shift: m,
                    });
                }
            }
        }
        out
    }

    /// Grid steps between two points: the sum over parameters of the difference of their indices in each list
    /// (a value not on the list counts from the list's nearest value).
    pub fn steps(&self, a: &Params, b: &Params) -> usize {
        fn index(list: &[f64], v: f64) -> usize {
            (0..list.len())
                .min_by(|&i, &j| (list[i] - v).abs().total_cmp(&(list[j] - v).abs()))
                .unwrap_or(0)
        }
        let d = |i: usize, j: usize| i.abs_diff(j);
        let shifts: Vec<f64> = self.max_shift.iter().map(|&m| m as f64).collect();
        d(
            index(&self.cycles_per_revolution, a.cycles_per_revolution),
            index(&self.cycles_per_revolution, b.cycles_per_revolution),
        ) + d(
            index(&self.fragile_fraction, a.fragile_fraction),
            index(&self.fragile_fraction, b.fragile_fraction),
        ) + d(
            index(&shifts, a.max_shift as f64),
            index(&shifts, b.max_shift as f64),
        )
    }
}

/// One grid point's figures on one fold's training pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GridScore {
    pub params: Params,
    /// FNMR at FMR 10⁻³ over the training pairs (the selection criterion).
    pub fnmr_at_selection_fmr: f64,
    pub eer: f64,
}

/// The training folds of one held-out fold, at the chosen point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Training {
    pub eyes: usize,
    pub genuine_pairs: usize,
    pub impostor_pairs: usize,
    pub fnmr_at_selection_fmr: f64,
    pub eer: f64,
    /// The decision threshold: s at which the training FMR is 10⁻³ (accept when s ≥ threshold).
    pub threshold: f64,
}

/// Error rates on held-out pairs. Figures that need both genuine and impostor comparisons (or either) are `None`
/// when the pairs lack them (a fold of one eye has no impostor pairs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldOut {
    pub eyes: usize,
    pub images: usize,
    pub failed_to_enroll: usize,
    /// Failure-to-enrol rate: images that could not be segmented or unwrapped, over images.
    pub fte: f64,
    pub genuine_pairs: usize,
    /// Genuine pairs that could not be compared because an image failed to enrol (counted as false non-matches).
    pub genuine_pairs_failed: usize,
    /// Impostor pairs compared (pairs with a failed image are not comparisons).
    pub impostor_pairs: usize,
    /// The smallest non-zero FMR these pairs can measure, 1 / impostor pairs: FNMR at an FMR below it is FNMR
    /// with no impostor accepted.
    pub fmr_resolution: Option<f64>,
    pub genuine_mean: Option<f64>,
    pub genuine_std: Option<f64>,
    pub impostor_mean: Option<f64>,
    pub impostor_std: Option<f64>,
    pub d_prime: Option<f64>,
    pub eer: Option<f64>,
    /// FNMR where these pairs' own FMR is 10⁻², 10⁻³, 10⁻⁴ (thresholds set on the held-out impostors).
    pub fnmr_at_fmr: BTreeMap<String, Option<f64>>,
    /// FMR and FNMR at the threshold chosen on the training folds: the operating point as deployed.
    pub fmr_at_threshold: Option<f64>,
    pub fnmr_at_threshold: Option<f64>,
}

/// One held-out fold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FoldReport {
    /// 1-based.
    pub fold: usize,
    pub eyes: Vec<String>,
    pub chosen: Params,
    pub training: Training,
    pub held_out: HeldOut,
    /// Every grid point's figures on this fold's training pairs (what the choice was made from).
    #[serde(skip)]
    pub grid_scores: Vec<GridScore>,
    /// The held-out pairs' scores (genuine, impostor).
    #[serde(skip)]
    pub held_out_scores: (Vec<f64>, Vec<f64>),
}

/// Mean and sample standard deviation of a figure over the folds that have it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeanSd {
    pub mean: f64,
    pub sd: f64,
    pub folds: usize,
}

fn mean_sd(values: impl Iterator<Item = Option<f64>>) -> Option<MeanSd> {
    let v: Vec<f64> = values.flatten().collect();
    if v.is_empty() {
        return None;
    }
    let (mean, sd) = mean_std(&v);
    Some(MeanSd {
        mean,
        sd,
        folds: v.len(),
    })
}

/// Mean ± sd over the folds of each held-out figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub eer: Option<MeanSd>,
    pub fnmr_at_fmr: BTreeMap<String, Option<MeanSd>>,
    pub fte: Option<MeanSd>,
    pub d_prime: Option<MeanSd>,
    pub genuine_mean: Option<MeanSd>,
    pub impostor_mean: Option<MeanSd>,
    pub fmr_at_threshold: Option<MeanSd>,
    pub fnmr_at_threshold: Option<MeanSd>,
}

/// The whole cross-validation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CrossValidation {
    pub folds: usize,
    pub eyes: usize,
    pub images: usize,
    /// The settings in force: every parameter not on the grid, and the tie-break's anchor on it.
    pub base: Params,
    pub grid: Grid,
    pub grid_points: usize,
    pub criterion: String,
    pub per_fold: Vec<FoldReport>,
    pub mean: Summary,
    /// The figures of all folds' held-out scores together (each scored with its own fold's choice; FMR and FNMR at
    /// the threshold count each comparison at its own fold's threshold).
    pub pooled: HeldOut,
    /// What the per-fold figures can resolve.
    pub note: String,
}

/// Where a cross-validation is, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress<'a> {
    pub stage: &'a str,
    pub done: usize,
    pub total: usize,
}

/// Which fold each image is in, and the pairs.
struct Layout {
    fold_of: Vec<usize>,
    /// Every unordered pair (i < j) and whether it is genuine.
    pairs: Vec<(u32, u32, bool)>,
}

impl Layout {
    /// Does pair p belong to the training pairs of held-out fold f (both images outside f)?
    fn training(&self, p: &(u32, u32, bool), f: usize) -> bool {
        self.fold_of[p.0 as usize] != f && self.fold_of[p.1 as usize] != f
    }

    /// Does pair p belong to fold f's held-out pairs (both images in f)?
    fn held_out(&self, p: &(u32, u32, bool), f: usize) -> bool {
        self.fold_of[p.0 as usize] == f && self.fold_of[p.1 as usize] == f
    }
}

/// A set of pair scores split by kind: `None` where an image failed.
struct Split {
    genuine: Vec<f64>,
    genuine_failed: usize,
    impostor: Vec<f64>,
}

fn split(
    layout: &Layout,
    scores: &[Option<f64>],
    keep: impl Fn(&(u32, u32, bool)) -> bool,
) -> Split {
    let mut s = Split {
        genuine: Vec::new(),
        genuine_failed: 0,
        impostor: Vec::new(),
    };
    for (p, score) in layout.pairs.iter().zip(scores) {
        if !keep(p) {
            continue;
        }
        match (p.2, score) {
            (true, Some(v)) => s.genuine.push(*v),
            (true, None) => s.genuine_failed += 1,
            (false, Some(v)) => s.impostor.push(*v),
            (false, None) => {}
        }
    }
    s
}

/// Codes of every image at one encoder setting (`None` where the image has no texture).
fn encode_all(config: &IrisConfig, images: &[PreparedImage]) -> Result<Vec<Option<IrisCode>>> {
    let angular = config.normalize.angular;
    let encoder = config.encoder.build(angular)?;
    Ok(images
        .par_iter()
        .map(|im| im.texture.as_ref().ok().map(|t| encoder.encode(t)))
        .collect())
}

/// Every pair's score at one matching setting.
fn score_all(
    codes: &[Option<IrisCode>],
    layout: &Layout,
    matching: &MatchConfig,
) -> Vec<Option<f64>> {
    let probes: Vec<Option<Probe>> = codes
        .par_iter()
        .map(|c| c.as_ref().map(|c| Probe::new(c, matching.max_shift)))
        .collect();
    layout
        .pairs
        .par_iter()
        .map(
            |&(i, j, _)| match (&probes[i as usize], &codes[j as usize]) {
                (Some(p), Some(c)) => p.compare(c, matching).ok().map(|s| s.score),
                _ => None,
            },
        )
        .collect()
}

/// FNMR at [`SELECTION_FMR`] and EER of a training split; `None` without both kinds of comparison.
fn training_figures(s: &Split) -> Option<(Roc, f64, f64)> {
    if s.impostor.is_empty() || s.genuine.len() + s.genuine_failed == 0 {
        return None;
    }
    let roc = Roc::new(&s.genuine, s.genuine_failed, &s.impostor);
    let fnmr = roc.fnmr_at_fmr(SELECTION_FMR);
    let eer = roc.eer().0;
    Some((roc, fnmr, eer))
}

/// The grid point chosen from one fold's training figures: lowest FNMR at FMR 10⁻³, then lowest EER, then fewest
/// grid steps from `base`, then the earliest in `scores` (grid order, as [`cross_validate`] gives them).
pub fn choose(grid: &Grid, base: &Params, scores: &[GridScore]) -> Option<Params> {
    scores
        .iter()
        .enumerate()
        .min_by(|(i, a), (j, b)| {
            a.fnmr_at_selection_fmr
                .total_cmp(&b.fnmr_at_selection_fmr)
                .then(a.eer.total_cmp(&b.eer))
                .then(
                    grid.steps(&a.params, base)
                        .cmp(&grid.steps(&b.params, base)),
                )
                .then(i.cmp(j))
        })
        .map(|(_, s)| s.params)
}

fn held_out_figures(
    s: &Split,
    eyes: usize,
    images: usize,
    failed: usize,
    false_matches: usize,
    false_non_matches: usize,
) -> HeldOut {
    let has_genuine = s.genuine.len() + s.genuine_failed > 0;
    let has_impostor = !s.impostor.is_empty();
    let both = has_genuine && has_impostor;
    let roc = Roc::new(&s.genuine, s.genuine_failed, &s.impostor);
    let (gm, gs) = mean_std(&s.genuine);
    let (im, is) = mean_std(&s.impostor);
    let finite = |v: f64| Some(v).filter(|v| v.is_finite());
    HeldOut {
        eyes,
        images,
        failed_to_enroll: failed,
        fte: failed as f64 / images.max(1) as f64,
        genuine_pairs: s.genuine.len() + s.genuine_failed,
        genuine_pairs_failed: s.genuine_failed,
        impostor_pairs: s.impostor.len(),
        fmr_resolution: has_impostor.then(|| 1.0 / s.impostor.len() as f64),
        genuine_mean: finite(gm),
        genuine_std: finite(gs),
        impostor_mean: finite(im),
        impostor_std: finite(is),
        d_prime: (s.genuine.len() >= 2 && s.impostor.len() >= 2)
            .then(|| d_prime(&s.genuine, &s.impostor)),
        eer: both.then(|| roc.eer().0),
        fnmr_at_fmr: REPORTED_FMRS
            .iter()
            .map(|&(k, fmr)| (k.to_string(), both.then(|| roc.fnmr_at_fmr(fmr))))
            .collect(),
        fmr_at_threshold: has_impostor.then(|| false_matches as f64 / s.impostor.len() as f64),
        fnmr_at_threshold: has_genuine
            .then(|| false_non_matches as f64 / (s.genuine.len() + s.genuine_failed) as f64),
    }
}

/// Runs K-fold cross-validation of `grid` (with the settings of `base` for everything else) over `images`
/// (prepared with [`prepare_all_with`] under `base`'s segmentation and normalisation).
pub fn cross_validate(
    base: &IrisConfig,
    images: &[PreparedImage],
    folds: usize,
    grid: &Grid,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<CrossValidation> {
    let eye_names: Vec<String> = images.iter().map(|im| im.eye.clone()).collect();
    let blocks = partition(&eye_names, folds)?;
    let fold_of_eye: BTreeMap<&str, usize> = blocks
        .iter()
        .enumerate()
        .flat_map(|(f, b)| b.iter().map(move |e| (e.as_str(), f)))
        .collect();
    let fold_of: Vec<usize> = images
        .iter()
        .map(|im| fold_of_eye[im.eye.as_str()])
        .collect();
    let n = images.len();
    let pairs: Vec<(u32, u32, bool)> = (0..n)
        .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
        .map(|(i, j)| (i as u32, j as u32, images[i].eye == images[j].eye))
        .collect();
    let layout = Layout { fold_of, pairs };

    let base_params = Params::of(base);
    let grid = grid.clone().including(&base_params);
    let points = grid.points();
    for p in &points {
        let c = p.apply(base);
        c.validate()
            .and_then(|()| c.encoder.build(c.normalize.angular).map(|_| ()))
            .map_err(|e| IrisError::Evaluation(format!("grid point {p:?}: {e}")))?;
    }
    let total = points.len() + folds;

    // The training figures of every grid point for every held-out fold. Each encoder setting is encoded once and
    // scored at every rotation range.
    let mut table: Vec<Vec<GridScore>> = vec![Vec::with_capacity(points.len()); folds];
    let mut done = 0;
    for &f0 in &grid.cycles_per_revolution {
        for &q in &grid.fragile_fraction {
            let config = Params {
                cycles_per_revolution: f0,
                fragile_fraction: q,
                max_shift: base_params.max_shift,
            }
            .apply(base);
            let codes = encode_all(&config, images)?;
            for &m in &grid.max_shift {
                progress(Progress {
                    stage: "grid on training folds",
                    done,
                    total,
                });
                let params = Params {
                    cycles_per_revolution: f0,
                    fragile_fraction: q,
                    max_shift: m,
                };
                let matching = params.apply(base).matching;
                let scores = score_all(&codes, &layout, &matching);
                let per_fold: Vec<Result<GridScore>> = (0..folds)
                    .into_par_iter()
                    .map(|f| {
                        let s = split(&layout, &scores, |p| layout.training(p, f));
                        let (_, fnmr, eer) =
                            training_figures(&s).ok_or_else(|| no_training_pairs(f, &s))?;
                        Ok(GridScore {
                            params,
                            fnmr_at_selection_fmr: fnmr,
                            eer,
                        })
                    })
                    .collect();
                for (f, r) in per_fold.into_iter().enumerate() {
                    table[f].push(r?);
                }
                done += 1;
            }
        }
    }

    // Each held-out fold, scored with the choice made without it.
    let mut per_fold = Vec::with_capacity(folds);
    let mut pooled = Split {
        genuine: Vec::new(),
        genuine_failed: 0,
        impostor: Vec::new(),
    };
    let (mut pooled_fm, mut pooled_fnm) = (0, 0);
    let mut scored: Vec<(Params, Vec<Option<f64>>)> = Vec::new();
    for (f, grid_scores) in table.into_iter().enumerate() {
        progress(Progress {
            stage: "held-out folds",
            done,
            total,
        });
        let chosen = choose(&grid, &base_params, &grid_scores).expect("the grid has points");
        let config = chosen.apply(base);
        // Folds that chose the same point share its scores.
        if !scored.iter().any(|(p, _)| *p == chosen) {
            let codes = encode_all(&config, images)?;
            scored.push((chosen, score_all(&codes, &layout, &config.matching)));
        }
        let scores = &scored
            .iter()
            .find(|(p, _)| *p == chosen)
            .expect("just scored")
            .1;
        let train = split(&layout, scores, |p| layout.training(p, f));
        let (roc, fnmr, eer) =
            training_figures(&train).ok_or_else(|| no_training_pairs(f, &train))?;
        let threshold = roc.threshold_at_fmr(SELECTION_FMR);
        let held = split(&layout, scores, |p| layout.held_out(p, f));
        let fm = held.impostor.iter().filter(|&&s| s >= threshold).count();
        let fnm = held.genuine.iter().filter(|&&s| s < threshold).count() + held.genuine_failed;
        let in_fold: Vec<&PreparedImage> = images
            .iter()
            .zip(&layout.fold_of)
            .filter(|(_, &g)| g == f)
            .map(|(im, _)| im)
            .collect();
        let failed = in_fold.iter().filter(|im| im.texture.is_err()).count();
        let held_out = held_out_figures(&held, blocks[f].len(), in_fold.len(), failed, fm, fnm);
        let training_eyes = blocks
            .iter()
            .enumerate()
            .filter(|(g, _)| *g != f)
            .map(|(_, b)| b.len())
            .sum();
        pooled.genuine.extend(&held.genuine);
        pooled.genuine_failed += held.genuine_failed;
        pooled.impostor.extend(&held.impostor);
        pooled_fm += fm;
        pooled_fnm += fnm;
        per_fold.push(FoldReport {
            fold: f + 1,
            eyes: blocks[f].clone(),
            chosen,
            training: Training {
                eyes: training_eyes,
                genuine_pairs: train.genuine.len() + train.genuine_failed,
                impostor_pairs: train.impostor.len(),
                fnmr_at_selection_fmr: fnmr,
                eer,
                threshold,
            },
            held_out,
            grid_scores,
            held_out_scores: (held.genuine, held.impostor),
        });
        done += 1;
    }
    progress(Progress {
        stage: "held-out folds",
        done,
        total,
    });

    let failed = images.iter().filter(|im| im.texture.is_err()).count();
    let pooled = held_out_figures(
        &pooled,
        blocks.iter().map(Vec::len).sum(),
        n,
        failed,
        pooled_fm,
        pooled_fnm,
    );
    let h =
        |get: &dyn Fn(&HeldOut) -> Option<f64>| mean_sd(per_fold.iter().map(|r| get(&r.held_out)));
    let mean = Summary {
        eer: h(&|x| x.eer),
        fnmr_at_fmr: REPORTED_FMRS
            .iter()
            .map(|&(k, _)| (k.to_string(), h(&|x| x.fnmr_at_fmr[k])))
            .collect(),
        fte: h(&|x| Some(x.fte)),
        d_prime: h(&|x| x.d_prime),
        genuine_mean: h(&|x| x.genuine_mean),
        impostor_mean: h(&|x| x.impostor_mean),
        fmr_at_threshold: h(&|x| x.fmr_at_threshold),
        fnmr_at_threshold: h(&|x| x.fnmr_at_threshold),
    };
    let note = resolution_note(&per_fold, &pooled);
    Ok(CrossValidation {
        folds,
        eyes: blocks.iter().map(Vec::len).sum(),
        images: n,
        base: base_params,
        grid_points: points.len(),
        grid,
        criterion: CRITERION.to_string(),
        per_fold,
        mean,
        pooled,
        note,
    })
}

fn no_training_pairs(f: usize, s: &Split) -> IrisError {
    IrisError::Evaluation(format!(
        "fold {}: its training folds have {} genuine and {} impostor comparisons; a choice needs both",
        f + 1,
        s.genuine.len() + s.genuine_failed,
        s.impostor.len()
    ))
}

/// What the held-out figures can resolve: with N impostor pairs, the threshold at FMR x admits ⌊x·N⌋ impostors, so
/// below FMR 1/N it sits above the highest one.
fn resolution_note(per_fold: &[FoldReport], pooled: &HeldOut) -> String {
    let counts: Vec<usize> = per_fold.iter().map(|r| r.held_out.impostor_pairs).collect();
    let (lo, hi) = (
        counts.iter().min().copied().unwrap_or(0),
        counts.iter().max().copied().unwrap_or(0),
    );
    let range = if lo == hi {
        format!("{lo}")
    } else {
        format!("{lo}–{hi}")
    };
    let admitted = |fmr: f64, n: usize| (fmr * n as f64).floor() as usize;
    format!(
        "each held-out fold has {range} impostor pairs: FMR 1e-3 there admits {} false matches and FMR 1e-4 {} \
         (FNMR @ 1e-4 per fold is FNMR with no impostor accepted: the resolution limit); the pooled {} impostor \
         pairs admit {} at 1e-4",
        admitted(1e-3, lo),
        admitted(1e-4, hi),
        pooled.impostor_pairs,
        admitted(1e-4, pooled.impostor_pairs)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (1..=n).map(|i| format!("{i:03}")).collect()
    }

    #[test]
    fn sixty_eyes_in_five_folds_are_five_contiguous_blocks_of_twelve() {
        let folds = partition(&names(60), 5).unwrap();
        assert_eq!(folds.len(), 5);
        for (f, block) in folds.iter().enumerate() {
            assert_eq!(block.len(), 12);
            assert_eq!(block[0], format!("{:03}", 12 * f + 1));
            assert_eq!(block[11], format!("{:03}", 12 * f + 12));
        }
    }

    #[test]
    fn folds_are_disjoint_cover_every_eye_and_differ_in_size_by_at_most_one() {
        for n in 2..=23 {
            // Names given shuffled and repeated (one per image) are the same set of eyes.
            let mut eyes: Vec<String> = names(n).into_iter().rev().collect();
            eyes.extend(names(n));
            for k in 2..=n {
                let folds = partition(&eyes, k).unwrap();
                assert_eq!(folds.len(), k);
                let mut all: Vec<String> = folds.iter().flatten().cloned().collect();
                assert_eq!(all.len(), n, "n {n} k {k}: an eye in two folds");
                all.sort();
                assert_eq!(all, names(n), "n {n} k {k}: not covering");
                let sizes: Vec<usize> = folds.iter().map(Vec::len).collect();
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(*lo >= 1 && hi - lo <= 1, "n {n} k {k}: {sizes:?}");
                // Contiguous: each fold's eyes follow the previous fold's in sorted order.
                let flat: Vec<String> = folds.concat();
                assert_eq!(flat, names(n));
            }
        }
    }

    #[test]
    fn a_number_of_folds_outside_two_to_the_number_of_eyes_is_refused() {
        for k in [0, 1, 61, 1000] {
            match partition(&names(60), k) {
                Err(IrisError::InvalidParameter { field, reason }) => {
                    assert_eq!(field, "folds");
                    assert!(reason.contains("2..=60"), "{reason}");
                }
                other => panic!("{k} folds: {other:?}"),
            }
        }
        assert!(partition(&names(1), 2).is_err());
        assert!(partition(&[], 2).is_err());
    }

    #[test]
    fn the_choice_prefers_the_criterion_then_eer_then_the_settings_in_force() {
        let grid = Grid::default();
        let base = Params {
            cycles_per_revolution: 16.0,
            fragile_fraction: 0.2,
            max_shift: 8,
        };
        let at = |f: f64, q: f64, m: usize, fnmr: f64, eer: f64| GridScore {
            params: Params {
                cycles_per_revolution: f,
                fragile_fraction: q,
                max_shift: m,
            },
            fnmr_at_selection_fmr: fnmr,
            eer,
        };
        let scores = [
            at(8.0, 0.1, 4, 0.02, 0.001),
            at(32.0, 0.3, 16, 0.01, 0.009),
            at(11.0, 0.2, 12, 0.01, 0.005),
            at(22.0, 0.2, 8, 0.01, 0.005),
            at(11.0, 0.2, 8, 0.01, 0.005),
            at(16.0, 0.2, 8, 0.01, 0.006),
        ];
        // The lowest FNMR ties between the last five; the lowest EER between 11/12, 22/8 and 11/8; 22/8 and 11/8
        // are one step from the settings in force (11/12 two), and 22/8 comes first.
        assert_eq!(choose(&grid, &base, &scores).unwrap(), scores[3].params);
        assert_eq!(grid.steps(&scores[2].params, &base), 2);
        assert_eq!(grid.steps(&scores[4].params, &base), 1);
        assert_eq!(grid.steps(&base, &base), 0);
        assert_eq!(
            choose(&grid, &base, &scores[..3]).unwrap(),
            scores[2].params
        );
        assert_eq!(
            choose(&grid, &base, &scores[..1]).unwrap(),
            scores[0].params
        );
        assert_eq!(choose(&grid, &base, &[]), None);
    }

    #[test]
    fn the_grid_holds_the_settings_in_force() {
        let g = Grid::default().including(&Params {
            cycles_per_revolution: 14.0,
            fragile_fraction: 0.2,
            max_shift: 10,
        });
        assert_eq!(
            g.cycles_per_revolution,
            vec![8.0, 11.0, 14.0, 16.0, 22.0, 32.0]
        );
        assert_eq!(g.max_shift, vec![4, 8, 10, 12, 16]);
        assert_eq!(g.points().len(), 6 * 3 * 5);
        assert_eq!(Grid::default().points().len(), 60);
    }

    #[test]
    fn a_grid_value_out_of_range_is_an_error_naming_the_setting() {
        let images: Vec<PreparedImage> = ["a", "b"]
            .iter()
            .map(|e| PreparedImage {
                eye: e.to_string(),
                path: PathBuf::from(e),
                texture: Err("not read".into()),
            })
            .collect();
        for (grid, field) in [
            (
                Grid {
                    cycles_per_revolution: vec![f64::NAN],
                    ..Grid::default()
                },
                "encoder.cycles_per_revolution",
            ),
            (
                Grid {
                    fragile_fraction: vec![0.95],
                    ..Grid::default()
                },
                "encoder.fragile_fraction",
            ),
            (
                Grid {
                    max_shift: vec![400],
                    ..Grid::default()
                },
                "matching.max_shift",
            ),
        ] {
            match cross_validate(&IrisConfig::default(), &images, 2, &grid, &|_| {}) {
                Err(IrisError::Evaluation(m)) => assert!(m.contains(field), "{m}"),
                other => panic!("{field}: {other:?}"),
            }
        }
    }
}
