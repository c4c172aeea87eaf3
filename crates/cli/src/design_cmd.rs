//! `wfiris design`: optimises a phase mask and its decoding filters for the iris task, writes a camera file every
//! other command accepts, and a report comparing it with `traditional` and `wfc-cubic`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use wfiris_capture::{capture_engine, Detector};
use wfiris_decode::{FilterBank, FilterDesign, BANK3_RANGES_IN};
use wfiris_design::config::DEFAULT_CONFIG;
use wfiris_design::{design, tolerance, DesignConfig, DesignError, Outcome, Task, TaskSummary};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

use crate::error::{write_error, CliError, CliResult};
use crate::optics_cmd::{decoded_figure, mask_figure, through_focus_figure};
use crate::output::{ensure_parent, print, to_json, Format};
use crate::simulate_cmd::{run_cameras, score_figure, synthetic_eyes};

#[derive(Args)]
pub struct DesignArgs {
    /// Design file (TOML); the shipped default otherwise (see --print-config).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The designed camera file.
    #[arg(long, default_value = "wfc-designed.toml")]
    out: PathBuf,
    /// Report folder (figures, index.html, design.json); default: beside --out, named after it.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Prints the shipped default design file and exits.
    #[arg(long)]
    print_config: bool,
    /// Skips the Monte Carlo tolerance analysis.
    #[arg(long)]
    no_tolerance: bool,
    /// The report's comparison: distances (as `wfiris simulate`).
    #[arg(
        long = "distances-in",
        default_value = "18:28:0.5",
        allow_hyphen_values = true
    )]
    distances: String,
    /// The report's comparison: captures per eye and distance.
    #[arg(long, default_value_t = 10)]
    trials: usize,
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

impl From<DesignError> for CliError {
    fn from(e: DesignError) -> Self {
        match e {
            DesignError::Simulation(_) => CliError::Failure(e.to_string()),
            _ => CliError::Input(e.to_string()),
        }
    }
}

/// The comparison the report draws: each camera through `wfiris simulate`'s default protocol.
#[derive(Serialize)]
struct Comparison {
    optics: String,
    dof_in: f64,
    dof_range_in: Option<(f64, f64)>,
    best_focus_ratio: f64,
}

#[derive(Serialize)]
struct Report<'a> {
    design: &'a Outcome,
    /// The comparison's distances and trials.
    protocol: String,
    camera_file: String,
    comparison: Vec<Comparison>,
    tolerance: Option<tolerance::Report>,
}

pub fn run(args: DesignArgs) -> CliResult {
    if args.print_config {
        return print(DEFAULT_CONFIG);
    }
    let compare_mm = crate::optics_cmd::distances_mm("--distances-in", &args.distances)?;
    if args.trials == 0 {
        return Err(CliError::input("--trials must be at least 1"));
    }
    let cfg = match &args.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
            DesignConfig::from_toml(&text, &path.display().to_string())?
        }
        None => DesignConfig::from_toml(DEFAULT_CONFIG, "default design")?,
    };
    let report_dir = args.report.clone().unwrap_or_else(|| {
        let stem = args
            .out
            .file_stem()
            .map_or("design".into(), |s| s.to_string_lossy().to_string());
        args.out.with_file_name(format!("{stem}-report"))
    });
    ensure_parent(&args.out)?;
    ensure_parent(&report_dir.join("index.html"))?;

    let bar = ProgressBar::new(cfg.optimizer.max_evaluations as u64).with_style(
        ProgressStyle::with_template("{msg:>40} {bar:30} {pos}/{len} {elapsed}")
            .expect("static template"),
    );
    let progress = |p: wfiris_design::Progress| {
        bar.set_length(p.total as u64);
        bar.set_position(p.done as u64);
        bar.set_message(if p.best_merit.is_finite() {
            format!("{}: merit {:.4}", p.stage, p.best_merit)
        } else {
            p.stage.to_string()
        });
    };
    let outcome = design(&cfg, &progress)?;
    let camera = Camera::from_spec(&outcome.spec)?;
    let text = format!(
        "# wfiris camera file: {} (written by `wfiris design`)\n{}",
        outcome.name,
        outcome.spec.to_toml()
    );
    std::fs::write(&args.out, text).map_err(|e| write_error(&args.out, e))?;

    // The report: the figures of the paper's Figs. 15, 16, 18, 20 and 21.
    bar.set_message("report: figures");
    mask_figure(&camera)?.render(&report_dir.join("mask.png"))?;
    let whole_inches: Vec<f64> = (18..=28).map(|d| d as f64 * MM_PER_IN).collect();
    through_focus_figure(&camera, &whole_inches, 120.0, false, true)?
        .render(&report_dir.join("mtf.png"))?;
    let det = Detector::default();
    let engine = capture_engine(&camera, &det).map_err(|e| CliError::failure(e.to_string()))?;
    let half_inches: Vec<f64> = (0..=20)
        .map(|i| (18.0 + 0.5 * i as f64) * MM_PER_IN)
        .collect();
    let bank = FilterBank::from_ranges(
        &camera,
        &engine,
        &half_inches,
        &BANK3_RANGES_IN,
        &det,
        &FilterDesign::default(),
    );
    for phase in [false, true] {
        let name = if phase {
            "ptf-decoded.png"
        } else {
            "mtf-decoded.png"
        };
        decoded_figure(&camera, &engine, &whole_inches, &bank, phase)?
            .render(&report_dir.join(name))?;
    }
    bar.set_message("report: score against distance");
    let pipeline = wfiris_iris::Pipeline::new(wfiris_iris::IrisConfig::default())
        .map_err(|e| CliError::failure(e.to_string()))?;
    let cameras = vec![
        Camera::preset("traditional")?,
        Camera::preset("wfc-cubic")?,
        camera.clone(),
    ];
    for c in &cameras {
        for &d in &compare_mm {
            c.check_distance(d)?;
        }
    }
    let settings = wfiris_experiment::Settings {
        distances_mm: compare_mm,
        trials: args.trials,
        decode: wfiris_decode::DecodeMode::Bank3,
        detector: det.clone(),
        filter: FilterDesign::default(),
        seed: 2005,
    };
    let (eyes, enrol) = synthetic_eyes(3, settings.seed)?;
    let results = run_cameras(&pipeline, &cameras, &settings, &eyes, enrol)?;
    score_figure(&results, pipeline.config().matching.threshold)
        .render(&report_dir.join("score.png"))?;
    let comparison: Vec<Comparison> = results
        .iter()
        .map(|r| Comparison {
            optics: r.optics.clone(),
            dof_in: r.dof_in,
            dof_range_in: r.dof_range_in,
            best_focus_ratio: r.best_focus_ratio,
        })
        .collect();
    let tol = if args.no_tolerance || cfg.tolerance.samples == 0 {
        None
    } else {
        let task = Task::new(cfg.optimizer.seed)?;
        Some(tolerance::run(
            &outcome.spec,
            &cfg.tolerance,
            &task,
            cfg.optimizer.seed,
            &progress,
        )?)
    };
    bar.finish_and_clear();

    let report = Report {
        design: &outcome,
        protocol: format!("{} trials, {} in", args.trials, args.distances),
        camera_file: args.out.display().to_string(),
        comparison,
        tolerance: tol,
    };
    let json_path = report_dir.join("design.json");
    std::fs::write(&json_path, to_json(&report)).map_err(|e| write_error(&json_path, e))?;
    write_html(&report_dir, &report)?;
    match args.format {
        Format::Json => print(&to_json(&report)),
        _ => print(&summary(&report, &report_dir)),
    }
}

fn range_text(r: Option<(f64, f64)>) -> String {
    r.map_or("—".into(), |(a, b)| format!("{a}–{b} in"))
}

fn task_text(t: &TaskSummary) -> String {
    format!(
        "DOF {:.1} in ({}), ratio {:.1}, scores ≥ {:.2}, impostor ≤ {:.2}",
        t.dof_in,
        range_text(t.dof_range_in),
        t.best_focus_ratio,
        t.min_enrolled,
        t.max_impostor
    )
}

fn summary(r: &Report, report_dir: &Path) -> String {
    let d = r.design;
    let t = &d.evaluation.terms;
    let mut s = String::new();
    writeln!(
        s,
        "{} ({}, terms {:?}): {}",
        d.name, d.family, d.terms, r.camera_file
    )
    .unwrap();
    writeln!(
        s,
        "  coefficients (waves at the lens wavelength): {}",
        d.params_waves
            .iter()
            .map(|c| format!("{c:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
    .unwrap();
    writeln!(
        s,
        "  merit {:.4} (start {:.4}) after {} evaluations in {:.0} s, stopped by {}",
        d.evaluation.merit, d.start.merit, d.evaluations, d.seconds, d.stopped_by
    )
    .unwrap();
    writeln!(
        s,
        "  min MTF {:.3} over the band and range; decoded phase ≤ {:.2} rad ({:.2} less its shift); RMS spot ≤ {:.0} \
         µm; noise gain {:.2}; sag {:.1} µm PV, slope {:.1} mrad",
        t.min_mtf,
        t.max_phase_rad,
        t.max_residual_phase_rad,
        t.max_rms_spot_um,
        t.noise_gain,
        t.pv_sag_um,
        t.max_slope_mrad
    )
    .unwrap();
    for c in &d.candidates {
        if let Some(task) = &c.task {
            writeln!(
                s,
                "  run: merit {:.4}, {}",
                c.evaluation.merit,
                task_text(task)
            )
            .unwrap();
        }
    }
    writeln!(s, "simulate (synthetic default, bank3; {}):", r.protocol).unwrap();
    for c in &r.comparison {
        writeln!(
            s,
            "  {:<15} DOF {:.1} in ({}), best-focus ratio {:.1}",
            c.optics,
            c.dof_in,
            range_text(c.dof_range_in),
            c.best_focus_ratio
        )
        .unwrap();
    }
    if let Some(tol) = &r.tolerance {
        writeln!(
            s,
            "tolerance ({} samples): nominal DOF {:.1} in; median {:.1} in, worst {:.1} in; {:.0} % keep ≥ 90 % of it",
            tol.samples.len(),
            tol.nominal.dof_in,
            tol.dof_median_in,
            tol.dof_min_in,
            100.0 * tol.yield_90
        )
        .unwrap();
    }
    writeln!(s, "report: {}", report_dir.join("index.html").display()).unwrap();
    s
}

fn write_html(dir: &Path, r: &Report) -> CliResult {
    let d = r.design;
    let mut rows = String::new();
    for c in &r.comparison {
        writeln!(
            rows,
            "<tr><td>{}</td><td>{:.1} in</td><td>{}</td><td>{:.1}</td></tr>",
            c.optics,
            c.dof_in,
            range_text(c.dof_range_in),
            c.best_focus_ratio
        )
        .unwrap();
    }
    let mut tol_html = String::new();
    if let Some(t) = &r.tolerance {
        write!(
            tol_html,
            "<h2>Tolerances</h2><p>{} Monte Carlo samples (sag scale, decentre, focus): nominal DOF {:.1} in, median \
             {:.1} in, worst {:.1} in; {:.0} % keep at least 90 % of the nominal DOF.</p><table><tr><th>sag scale</th>\
             <th>decentre (µm)</th><th>focus error (in)</th><th>DOF</th><th>ratio</th></tr>",
            t.samples.len(),
            t.nominal.dof_in,
            t.dof_median_in,
            t.dof_min_in,
            100.0 * t.yield_90
        )
        .unwrap();
        for s in &t.samples {
            writeln!(
                tol_html,
                "<tr><td>{:.3}</td><td>{:.0}, {:.0}</td><td>{:+.2}</td><td>{:.1} in</td><td>{:.1}</td></tr>",
                s.sag_scale, s.decenter_um.0, s.decenter_um.1, s.focus_error_in, s.result.dof_in, s.result.best_focus_ratio
            )
            .unwrap();
        }
        tol_html.push_str("</table>");
    }
    let t = &d.evaluation.terms;
    let html = format!(
        "<!doctype html><meta charset=utf-8><title>wfiris design: {name}</title>\
         <style>body{{font-family:sans-serif;max-width:1900px;margin:2em}}img{{max-width:900px;margin:4px}}\
         .row{{display:flex;flex-wrap:wrap}}td,th{{padding:4px 10px;border-bottom:1px solid #ddd}}</style>\
         <h1>{name}</h1><p>{family}, terms {terms:?}, coefficients {coef} waves; merit {merit:.4}; min MTF {mtf:.3}; \
         sag {pv:.1} µm PV. Camera file: <code>{file}</code>.</p>\
         <h2>Iris score against distance (paper Fig. 21)</h2><p>Synthetic default eyes, {protocol}, masked \
         cameras decoded with the three filters.</p><table><tr><th>camera</th><th>DOF</th><th>range</th>\
         <th>best-focus ratio</th></tr>{rows}</table><div class=row><img src='score.png'></div>\
         <h2>Mask (Fig. 15), MTF through focus before (Fig. 16) and after decoding (Fig. 18), OTF phase after \
         decoding (Fig. 20)</h2><div class=row><img src='mask.png'><img src='mtf.png'></div>\
         <div class=row><img src='mtf-decoded.png'><img src='ptf-decoded.png'></div>{tol_html}",
        name = d.name,
        family = d.family,
        terms = d.terms,
        coef = d.params_waves.iter().map(|c| format!("{c:.3}")).collect::<Vec<_>>().join(", "),
        merit = d.evaluation.merit,
        mtf = t.min_mtf,
        pv = t.pv_sag_um,
        file = r.camera_file,
        protocol = r.protocol,
    );
    let index = dir.join("index.html");
    std::fs::write(&index, html).map_err(|e| write_error(&index, e))
}
