//! A probe against the gallery: 1:1 verification against one identity and 1:N identification over all of them.
//! Only templates made by the probe's encoder are comparable (an error otherwise, never a silent skip); an
//! identity's score is the best over its templates.

use serde::Serialize;
use wfiris_iris::{MatchConfig, MatchScore, Probe};

use crate::{Eye, GalleryError, Result, StoredTemplate};

/// The outcome of a 1:1 comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Verdict {
    pub id: String,
    /// The eye whose template scored best.
    pub eye: Eye,
    pub score: f64,
    pub hamming_distance: f64,
    pub threshold: f64,
    pub accepted: bool,
    pub templates_compared: usize,
}

/// One identity of a 1:N ranking.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    pub id: String,
    pub eye: Eye,
    pub score: f64,
    pub accepted: bool,
}

/// `probe` (made by the encoder `encoder`, its descriptor) against one stored template.
pub fn score(
    probe: &Probe,
    encoder: &str,
    template: &StoredTemplate,
    cfg: &MatchConfig,
) -> Result<MatchScore> {
    if template.template.encoder != encoder {
        return Err(GalleryError::Incompatible {
            row: template.row,
            reason: format!(
                "made by another encoder ({}); this run uses {encoder}",
                template.template.encoder
            ),
        });
    }
    probe
        .compare(&template.template.code, cfg)
        .map_err(|e| GalleryError::Incompatible {
            row: template.row,
            reason: e.to_string(),
        })
}

/// 1:1: the best score of `probe` over `templates` (one identity's), accepted at the configured threshold.
pub fn verify(
    id: &str,
    templates: &[StoredTemplate],
    probe: &Probe,
    encoder: &str,
    cfg: &MatchConfig,
) -> Result<Verdict> {
    let mut best: Option<(MatchScore, Eye)> = None;
    for t in templates {
        let s = score(probe, encoder, t, cfg)?;
        if best.is_none_or(|(b, _)| s.score > b.score) {
            best = Some((s, t.eye));
        }
    }
    let (s, eye) = best.ok_or_else(|| GalleryError::NotFound(id.to_string()))?;
    Ok(Verdict {
        id: id.to_string(),
        eye,
        score: s.score,
        hamming_distance: s.hamming_distance,
        threshold: cfg.threshold,
        accepted: s.accepted(cfg),
        templates_compared: templates.len(),
    })
}

/// 1:N: every enrolled eye of `templates` ranked by its best score against `probe`, best first, the `top` first.
pub fn identify(
    templates: &[StoredTemplate],
    probe: &Probe,
    encoder: &str,
    cfg: &MatchConfig,
    top: usize,
) -> Result<Vec<Candidate>> {
    use rayon::prelude::*;
    let scores = templates
        .par_iter()
        .map(|t| score(probe, encoder, t, cfg).map(|s| (t, s.score)))
        .collect::<Result<Vec<_>>>()?;
    let mut best: std::collections::BTreeMap<(&str, &'static str), (Eye, f64)> = Default::default();
    for (t, s) in scores {
        let e = best
            .entry((t.subject.as_str(), t.eye.as_str()))
            .or_insert((t.eye, f64::NEG_INFINITY));
        e.1 = e.1.max(s);
    }
    let mut list: Vec<Candidate> = best
        .into_iter()
        .map(|((id, _), (eye, score))| Candidate {
            id: id.to_string(),
            eye,
            score,
            accepted: score >= cfg.threshold,
        })
        .collect();
    list.sort_by(|a, b| b.score.total_cmp(&a.score));
    list.truncate(top.max(1));
    Ok(list)
}
