//! `wfiris enroll | verify | identify | gallery`: the enrolment database.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use wfiris_gallery::{
    matching, EnrolPolicy, Eye, Gallery, Provenance, RECOMMENDED_TEMPLATES_PER_EYE,
};
use wfiris_iris::{Pipeline, Probe};

use crate::error::{CliError, CliResult};
use crate::frames_cmd::{load_image, FrameArgs};
use crate::iris_cmd::RecognitionArgs;
use crate::output::{print, to_json};
use crate::Decision;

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
    /// Add these templates to an eye enrolled already.
    #[arg(long, conflicts_with = "replace")]
    append: bool,
    /// Replace an eye's enrolment with these templates.
    #[arg(long)]
    replace: bool,
    #[command(flatten)]
    recognition: RecognitionArgs,
    #[command(flatten)]
    camera: FrameArgs,
}

pub fn enroll(args: EnrollArgs) -> CliResult {
    let eye = Eye::parse(&args.eye)?;
    let pipeline = args.recognition.pipeline()?;
    let policy = match (args.append, args.replace) {
        (true, _) => EnrolPolicy::Append,
        (_, true) => EnrolPolicy::Replace,
        _ => EnrolPolicy::New,
    };
    let decoder = args.camera.decoder(&pipeline)?;
    let load = |p: &Path| load_image(p, decoder.as_ref());
    let provenance = Provenance {
        optics: decoder.as_ref().map(|d| d.camera_name().to_string()),
        decoding: decoder.as_ref().map(|d| d.decoder().describe()),
    };
    let ids = Gallery::open(&args.db)?.enroll_images_with(
        &args.id,
        eye,
        &pipeline,
        &args.images,
        policy,
        &load,
        &provenance,
    )?;
    let held = Gallery::open_read_only(&args.db)?
        .templates(Some(&args.id), Some(eye))?
        .len();
    let advice = if held < RECOMMENDED_TEMPLATES_PER_EYE {
        format!(
            "; it holds {held}: enrol at least {RECOMMENDED_TEMPLATES_PER_EYE} images of an eye \
             (--append adds them; docs/recognition.md)"
        )
    } else {
        String::new()
    };
    eprintln!(
        "enrolled {} template(s) of {} ({}){advice}",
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
    #[command(flatten)]
    camera: FrameArgs,
}

fn probe_for(pipeline: &Pipeline, camera: &FrameArgs, image: &Path) -> CliResult<Probe> {
    let decoder = camera.decoder(pipeline)?;
    let img = load_image(image, decoder.as_ref())?;
    let code = pipeline
        .encode(&img)
        .map_err(|e| e.with_origin(&image.display().to_string()))?
        .code;
    Ok(Probe::new(&code, pipeline.config().matching.max_shift))
}

pub fn verify(args: VerifyArgs) -> CliResult<Decision> {
    let pipeline = args.recognition.pipeline()?;
    let eye = args.eye.as_deref().map(Eye::parse).transpose()?;
    let templates = Gallery::open_read_only(&args.db)?.templates(Some(&args.id), eye)?;
    if templates.is_empty() {
        return Err(CliError::input(format!(
            "no enrolment for '{}' in {}",
            args.id,
            args.db.display()
        )));
    }
    let probe = probe_for(&pipeline, &args.camera, &args.image)?;
    let encoder = pipeline.descriptor();
    let v = matching::verify(
        &args.id,
        &templates,
        &probe,
        &encoder,
        &pipeline.config().matching,
    )?;
    #[derive(serde::Serialize)]
    struct Out<'a> {
        #[serde(flatten)]
        verdict: &'a matching::Verdict,
        decision: &'static str,
    }
    let decision = if v.accepted { "accept" } else { "reject" };
    print(&to_json(&Out {
        verdict: &v,
        decision,
    }))?;
    Ok(if v.accepted {
        Decision::Accept
    } else {
        Decision::Reject
    })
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
    #[command(flatten)]
    camera: FrameArgs,
}

pub fn identify(args: IdentifyArgs) -> CliResult<Decision> {
    if args.top == 0 {
        return Err(CliError::input("--top: at least 1"));
    }
    let pipeline = args.recognition.pipeline()?;
    let templates = Gallery::open_read_only(&args.db)?.templates(None, None)?;
    if templates.is_empty() {
        return Err(CliError::input(format!(
            "{} has no enrolments",
            args.db.display()
        )));
    }
    let probe = probe_for(&pipeline, &args.camera, &args.image)?;
    let encoder = pipeline.descriptor();
    let cfg = &pipeline.config().matching;
    let list = matching::identify(&templates, &probe, &encoder, cfg, args.top)?;
    print(&to_json(&list))?;
    Ok(if list.iter().any(|c| c.accepted) {
        Decision::Accept
    } else {
        Decision::Reject
    })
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
        GalleryCommand::List { db } => print(&to_json(&Gallery::open_read_only(&db)?.list()?)),
        GalleryCommand::Remove { db, id, eye } => {
            let eye = eye.as_deref().map(Eye::parse).transpose()?;
            let n = Gallery::open(&db)?.remove(&id, eye)?;
            eprintln!("removed {n} template(s) of {id}");
            Ok(())
        }
    }
}
