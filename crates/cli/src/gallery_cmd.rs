//! `wfiris enroll | verify | identify | gallery`: the enrolment database.

use std::path::PathBuf;

use clap::{Args, Subcommand};
use rayon::prelude::*;
use serde::Serialize;
use wfiris_gallery::{Eye, Gallery, GalleryError, StoredTemplate};
use wfiris_iris::template::Template;
use wfiris_iris::{MatchScore, Pipeline, Probe};

use crate::error::{CliError, CliResult};
use crate::iris_cmd::RecognitionArgs;
use crate::output::{print, to_json};

fn gallery_error(e: GalleryError) -> CliError {
    match e {
        GalleryError::Database { .. } => CliError::failure(e.to_string()),
        _ => CliError::input(e.to_string()),
    }
}

fn open(db: &std::path::Path) -> CliResult<Gallery> {
    Gallery::open(db).map_err(gallery_error)
}

fn parse_eye(text: &str) -> CliResult<Eye> {
    Eye::parse(text).map_err(gallery_error)
}

#[derive(Args)]
pub struct EnrollArgs {
    #[arg(long)]
    db: PathBuf,
    #[arg(long)]
    id: String,
    /// left or right.
    #[arg(long)]
    eye: String,
    #[arg(required = true)]
    images: Vec<PathBuf>,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

pub fn enroll(args: EnrollArgs) -> CliResult {
    let eye = parse_eye(&args.eye)?;
    let pipeline = args.recognition.pipeline()?;
    // Encode everything first: one bad image refuses the whole enrolment, before the database is touched.
    let templates = args
        .images
        .par_iter()
        .map(|p| {
            let enc = pipeline
                .encode_file(p)
                .map_err(|e| CliError::input(e.to_string()))?;
            Ok((
                p.display().to_string(),
                Template {
                    encoder: pipeline.encoder().descriptor(),
                    code: enc.code,
                },
            ))
        })
        .collect::<CliResult<Vec<_>>>()?;
    let mut g = open(&args.db)?;
    let ids = g.enroll(&args.id, eye, &templates).map_err(gallery_error)?;
    eprintln!(
        "enrolled {} template(s) of {} ({})",
        ids.len(),
        args.id,
        eye.as_str()
    );
    Ok(())
}

#[derive(Args)]
pub struct VerifyArgs {
    #[arg(long)]
    db: PathBuf,
    #[arg(long)]
    id: String,
    /// Only this eye's templates (default: both).
    #[arg(long)]
    eye: Option<String>,
    image: PathBuf,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

#[derive(Serialize)]
struct Verdict<'a> {
    id: &'a str,
    eye: Eye,
    score: f64,
    hamming_distance: f64,
    threshold: f64,
    decision: &'static str,
    templates_compared: usize,
}

fn probe_for(pipeline: &Pipeline, image: &std::path::Path) -> CliResult<Probe> {
    let enc = pipeline
        .encode_file(image)
        .map_err(|e| CliError::input(e.to_string()))?;
    Ok(Probe::new(&enc.code, pipeline.config().matching.max_shift))
}

fn score(pipeline: &Pipeline, probe: &Probe, t: &StoredTemplate) -> CliResult<MatchScore> {
    if t.template.encoder != pipeline.encoder().descriptor() {
        return Err(CliError::input(format!(
            "template {} was made by another encoder ({}); this run uses {}",
            t.row,
            t.template.encoder,
            pipeline.encoder().descriptor()
        )));
    }
    probe
        .compare(&t.template.code, &pipeline.config().matching)
        .map_err(|e| CliError::input(format!("template {}: {e}", t.row)))
}

pub fn verify(args: VerifyArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    let eye = args.eye.as_deref().map(parse_eye).transpose()?;
    let g = open(&args.db)?;
    let templates = g.templates(Some(&args.id), eye).map_err(gallery_error)?;
    if templates.is_empty() {
        return Err(CliError::input(format!(
            "no enrolment for '{}' in {}",
            args.id,
            args.db.display()
        )));
    }
    let probe = probe_for(&pipeline, &args.image)?;
    let mut best: Option<(MatchScore, Eye)> = None;
    for t in &templates {
        let s = score(&pipeline, &probe, t)?;
        if best.is_none_or(|(b, _)| s.score > b.score) {
            best = Some((s, t.eye));
        }
    }
    let (s, eye) = best.expect("at least one template");
    let cfg = &pipeline.config().matching;
    print(&to_json(&Verdict {
        id: &args.id,
        eye,
        score: s.score,
        hamming_distance: s.hamming_distance,
        threshold: cfg.threshold,
        decision: if s.accepted(cfg) { "accept" } else { "reject" },
        templates_compared: templates.len(),
    }))
}

#[derive(Args)]
pub struct IdentifyArgs {
    #[arg(long)]
    db: PathBuf,
    image: PathBuf,
    /// How many candidates to list.
    #[arg(long, default_value_t = 5)]
    top: usize,
    #[command(flatten)]
    recognition: RecognitionArgs,
}

#[derive(Serialize)]
struct Candidate {
    id: String,
    eye: Eye,
    score: f64,
    accepted: bool,
}

pub fn identify(args: IdentifyArgs) -> CliResult {
    let pipeline = args.recognition.pipeline()?;
    let g = open(&args.db)?;
    let templates = g.templates(None, None).map_err(gallery_error)?;
    if templates.is_empty() {
        return Err(CliError::input(format!(
            "{} has no enrolments",
            args.db.display()
        )));
    }
    let probe = probe_for(&pipeline, &args.image)?;
    let scores = templates
        .par_iter()
        .map(|t| score(&pipeline, &probe, t).map(|s| (t, s)))
        .collect::<CliResult<Vec<_>>>()?;
    // Best score per enrolled eye, best first.
    let mut best: std::collections::BTreeMap<(String, &'static str), (Eye, f64)> =
        Default::default();
    for (t, s) in scores {
        let e = best
            .entry((t.subject.clone(), t.eye.as_str()))
            .or_insert((t.eye, f64::NEG_INFINITY));
        e.1 = e.1.max(s.score);
    }
    let mut list: Vec<Candidate> = best
        .into_iter()
        .map(|((id, _), (eye, score))| Candidate {
            id,
            eye,
            score,
            accepted: score >= pipeline.config().matching.threshold,
        })
        .collect();
    list.sort_by(|a, b| b.score.total_cmp(&a.score));
    list.truncate(args.top.max(1));
    print(&to_json(&list))
}

#[derive(Subcommand)]
pub enum GalleryCommand {
    /// Enrolled eyes and their template counts.
    List {
        #[arg(long)]
        db: PathBuf,
    },
    /// Removes a subject (one eye, or both).
    Remove {
        #[arg(long)]
        db: PathBuf,
        #[arg(long)]
        id: String,
        #[arg(long)]
        eye: Option<String>,
    },
}

pub fn gallery(cmd: GalleryCommand) -> CliResult {
    match cmd {
        GalleryCommand::List { db } => {
            if !db.exists() {
                return Err(CliError::input(format!(
                    "{}: no such gallery",
                    db.display()
                )));
            }
            print(&to_json(&open(&db)?.list().map_err(gallery_error)?))
        }
        GalleryCommand::Remove { db, id, eye } => {
            let eye = eye.as_deref().map(parse_eye).transpose()?;
            let n = open(&db)?.remove(&id, eye).map_err(gallery_error)?;
            eprintln!("removed {n} template(s) of {id}");
            Ok(())
        }
    }
}
