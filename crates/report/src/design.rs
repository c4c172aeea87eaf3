//! The design report (`wfiris design`): the optimised mask's camera file, its figures (paper Figs. 15, 16, 18, 20,
//! 21), the comparison with `traditional` and `wfc-cubic` through the simulated experiment, the tolerance analysis,
//! `design.json`, an HTML page and a text summary.

use std::path::{Path, PathBuf};

use serde::Serialize;
use wfiris_design::config::DesignConfig;
use wfiris_design::{design, tolerance, Outcome, Progress, Task};
use wfiris_experiment::{run_synthetic, Rig, Settings};
use wfiris_iris::{IrisConfig, Pipeline};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

use crate::charts::{decoded_chart, mask_map, score_chart, through_focus_chart};
use crate::error::{ReportError, Result};
use crate::templates::{render, STYLE};

/// What to design and how to report it.
#[derive(Debug, Clone)]
pub struct DesignRequest {
    pub config: DesignConfig,
    /// Where the designed camera file is written.
    pub camera_file: PathBuf,
    /// The report's folder (figures, index.html, design.json).
    pub report_dir: PathBuf,
    /// The comparison's distances, mm, and how they were given (for the report's text).
    pub compare_distances_mm: Vec<f64>,
    pub compare_label: String,
    /// The comparison's captures per eye and distance.
    pub trials: usize,
    /// Run the Monte Carlo tolerance analysis (when the design file asks for samples).
    pub tolerance: bool,
}

/// The comparison the report draws: each camera through `wfiris simulate`'s protocol.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub optics: String,
    pub dof_in: f64,
    pub dof_range_in: Option<(f64, f64)>,
    pub best_focus_ratio: f64,
}

/// What a design run produced, as `design.json` holds it.
#[derive(Debug, Clone, Serialize)]
pub struct DesignReport {
    pub design: Outcome,
    /// The comparison's distances and trials.
    pub protocol: String,
    pub camera_file: String,
    pub comparison: Vec<Comparison>,
    pub tolerance: Option<tolerance::Report>,
}

#[derive(Serialize)]
struct Page<'a> {
    style: &'a str,
    d: &'a Outcome,
    r: &'a DesignReport,
    coefficients: String,
    index: String,
}

fn page<'a>(r: &'a DesignReport, report_dir: &Path) -> Page<'a> {
    Page {
        style: STYLE,
        d: &r.design,
        r,
        coefficients: r
            .design
            .params_waves
            .iter()
            .map(|c| format!("{c:.3}"))
            .collect::<Vec<_>>()
            .join(", "),
        index: report_dir.join("index.html").display().to_string(),
    }
}

impl DesignRequest {
    /// The report folder `wfiris design` uses unless told: beside the camera file, named after it
    /// (`wfc-designed.toml` → `wfc-designed-report`).
    pub fn report_dir_beside(camera_file: &Path) -> PathBuf {
        let stem = camera_file
            .file_stem()
            .map_or("design".into(), |s| s.to_string_lossy().to_string());
        camera_file.with_file_name(format!("{stem}-report"))
    }
}

/// Refuses, before any work, a file that could not be written: a folder or a device in its place, or a folder this
/// process cannot write in (made if missing, as the CLI makes it).
fn check_writable(path: &Path) -> Result<()> {
    let refuse = |reason: &str| ReportError::io(path, std::io::Error::other(reason.to_string()));
    if path.is_dir() {
        return Err(refuse("is a folder, not a file"));
    }
    if path.exists() && !path.is_file() {
        return Err(refuse(
            "not a regular file (a device or pipe is not written over)",
        ));
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    // A new file of a name no other run or thread uses (never through a link planted under that name).
    static PROBES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = PROBES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let probe = dir.join(format!(
        ".wfiris-write-check-{}-{n}-{nanos}",
        std::process::id()
    ));
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(|e| ReportError::io(path, e))
}

/// Runs the design, writes the camera file and the report, and returns the report. The camera file's and the
/// report's places are checked before the optimisation starts.
pub fn run(req: &DesignRequest, progress: &(dyn Fn(Progress) + Sync)) -> Result<DesignReport> {
    check_writable(&req.camera_file)?;
    let dir = &req.report_dir;
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    check_writable(&dir.join("design.json"))?;
    let outcome = design(&req.config, progress)?;
    let camera = Camera::from_spec(&outcome.spec)?;
    let text = format!(
        "# wfiris camera file: {} (written by `wfiris design`)\n{}",
        outcome.name,
        outcome.spec.to_toml()
    );
    wfiris_image::write_atomic(&req.camera_file, text.as_bytes())
        .map_err(|e| ReportError::io(&req.camera_file, e))?;

    let stage = |stage: &str| {
        progress(Progress {
            stage,
            done: 0,
            total: 1,
            best_merit: f64::NAN,
        })
    };
    stage("report: figures");
    mask_map(&camera)?.render(&dir.join("mask.png"))?;
    let whole_inches: Vec<f64> = (18..=28).map(|d| d as f64 * MM_PER_IN).collect();
    through_focus_chart(&camera, &whole_inches, 120.0, false, true)?
        .render(&dir.join("mtf.png"))?;
    let pipeline = Pipeline::new(IrisConfig::default())?;
    let paper = Settings::paper();
    let rig = Rig::new(&pipeline, &camera, &paper)?;
    let bank = rig
        .decoder()
        .bank()
        .expect("a designed camera has a mask, so bank3 filters");
    for (phase, name) in [(false, "mtf-decoded.png"), (true, "ptf-decoded.png")] {
        decoded_chart(&camera, rig.engine(), &whole_inches, &bank, phase)?
            .render(&dir.join(name))?;
    }

    stage("report: score against distance");
    // The comparison cameras on the designed camera's sensor (its array: size, pitch, fill factor), so that all
    // three see the same pixels.
    let on_sensor = |name: &str| -> Result<Camera> {
        let preset = Camera::preset(name)?;
        Ok(Camera::from_spec(
            &preset.spec().clone().with_sensor(&outcome.spec.sensor),
        )?)
    };
    let cameras = vec![
        on_sensor("traditional")?,
        on_sensor("wfc-cubic")?,
        camera.clone(),
    ];
    for c in &cameras {
        for &d in &req.compare_distances_mm {
            c.check_distance(d)?;
        }
    }
    let settings = Settings::paper_with(req.compare_distances_mm.clone(), req.trials);
    let results = run_synthetic(&pipeline, &cameras, &settings, 3, &|p| {
        progress(Progress {
            stage: p.stage,
            done: p.done,
            total: p.total,
            best_merit: f64::NAN,
        })
    })?;
    score_chart(&results, pipeline.config().matching.threshold).render(&dir.join("score.png"))?;
    let comparison = results
        .iter()
        .map(|r| Comparison {
            optics: r.optics.clone(),
            dof_in: r.dof_in,
            dof_range_in: r.dof_range_in,
            best_focus_ratio: r.best_focus_ratio,
        })
        .collect();
    let cfg = &req.config;
    let tolerance = if req.tolerance && cfg.tolerance.samples > 0 {
        let task = Task::new(cfg.optimizer.seed)?;
        Some(tolerance::run(
            &outcome.spec,
            &cfg.tolerance,
            &task,
            cfg.optimizer.seed,
            progress,
        )?)
    } else {
        None
    };
    let report = DesignReport {
        design: outcome,
        protocol: format!("{} trials, {} in", req.trials, req.compare_label),
        camera_file: req.camera_file.display().to_string(),
        comparison,
        tolerance,
    };
    let json_path = dir.join("design.json");
    let json = serde_json::to_string_pretty(&report).expect("plain data serialises") + "\n";
    wfiris_image::write_atomic(&json_path, json.as_bytes())
        .map_err(|e| ReportError::io(&json_path, e))?;
    let index = dir.join("index.html");
    wfiris_image::write_atomic(
        &index,
        render("design.html", page(&report, dir))?.as_bytes(),
    )
    .map_err(|e| ReportError::io(&index, e))?;
    Ok(report)
}

/// The report as text, for the terminal.
pub fn summary(report: &DesignReport, report_dir: &Path) -> Result<String> {
    render("design.txt", page(report, report_dir))
}
