//! Phase-mask design from Python (`wfiris design`): the shipped design file ([`design_config`]), the optimisation
//! alone ([`design`]: the designed camera and the outcome), and the whole run with its camera file and report
//! ([`design_report`]: `design.json`'s data).

use std::path::PathBuf;

use pyo3::exceptions::{PyOSError, PyRuntimeError};
use pyo3::prelude::*;

use wfiris_design::config::DEFAULT_CONFIG;
use wfiris_design::{DesignConfig, DesignError};
use wfiris_report::design::{run as run_design, DesignRequest};
use wfiris_report::ReportError;

use crate::{distances_mm, experiment_error, optics_error, to_python, value_error, PyCamera};

/// The report's comparison distances unless told otherwise (`wfiris design --distances-in`'s default), inches.
const DEFAULT_COMPARE_DISTANCES_IN: &str = "18:28:0.5";

fn design_error(e: DesignError) -> PyErr {
    match e {
        DesignError::Simulation(x) => experiment_error(x),
        DesignError::Recognition(_) => PyRuntimeError::new_err(e.to_string()),
        other => value_error(other),
    }
}

/// The CLI's classification of a design run's errors (crates/cli/src/error.rs): files are OSError, the design file
/// and the cameras ValueError, the rest RuntimeError.
pub(crate) fn report_error(e: ReportError) -> PyErr {
    match e {
        ReportError::Io { .. } | ReportError::Image(_) => PyOSError::new_err(e.to_string()),
        ReportError::Optics(o) => optics_error(o),
        ReportError::NoMask(_) | ReportError::NotAFolder(_) => value_error(e),
        ReportError::Design(d) => design_error(d),
        ReportError::Experiment(x) => experiment_error(x),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// A design file: TOML text (a `str`), a file (a `pathlib.Path` or other path-like), or the shipped default.
fn config(py: Python<'_>, config: Option<&Bound<'_, PyAny>>) -> PyResult<DesignConfig> {
    let Some(c) = config else {
        return DesignConfig::from_toml(DEFAULT_CONFIG, "default design").map_err(design_error);
    };
    if let Ok(text) = c.extract::<String>() {
        return DesignConfig::from_toml(&text, "design config").map_err(design_error);
    }
    let path: PathBuf = c.extract().map_err(|_| {
        value_error("config: TOML text (str), a design file's path (pathlib.Path) or None")
    })?;
    let text = py
        .detach(|| wfiris_config::read_settings_file(&path))
        .map_err(|e| PyOSError::new_err(format!("{}: {e}", path.display())))?;
    DesignConfig::from_toml(&text, &path.display().to_string()).map_err(design_error)
}

/// The shipped default design file (`wfiris design --print-config`): TOML text to edit and pass back as `config`.
#[pyfunction]
pub(crate) fn design_config() -> &'static str {
    DEFAULT_CONFIG
}

/// Optimises a phase mask for the iris task (the optimisation of `wfiris design`, without its report): `config` is
/// TOML text, a design file's path (`pathlib.Path`) or None for the shipped default. Returns (camera, outcome): the
/// designed `Camera`, and a dict as `design.json`'s `design` (coefficients in waves at the lens wavelength, the merit
/// and its terms at the start and at the end, evaluations, seconds, each restart's candidate).
#[pyfunction]
#[pyo3(signature = (config = None))]
pub(crate) fn design<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
) -> PyResult<(PyCamera, Bound<'py, PyAny>)> {
    let cfg = self::config(py, config)?;
    let outcome = py
        .detach(|| wfiris_design::design(&cfg, &|_| {}))
        .map_err(design_error)?;
    let camera = wfiris_optics::Camera::from_spec(&outcome.spec).map_err(optics_error)?;
    Ok((PyCamera { inner: camera }, to_python(py, &outcome)?))
}

/// The whole design run (`wfiris design`): the optimisation, the camera file written to `out`, and the report in
/// `report_dir` (default beside `out`, named after it): figures, index.html and design.json, comparing the design
/// with `traditional` and `wfc-cubic` over `distances_in` (18–28 in by 0.5) with `trials` captures per eye and
/// distance, and the tolerance analysis when the design file asks for samples and `tolerance` is true. Returns
/// `design.json`'s data (`wfiris design --format json`).
#[pyfunction]
#[pyo3(signature = (config = None, *, out, report_dir = None, distances_in = None, trials = 10, tolerance = true))]
pub(crate) fn design_report<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    out: PathBuf,
    report_dir: Option<PathBuf>,
    distances_in: Option<Vec<f64>>,
    trials: usize,
    tolerance: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let cfg = self::config(py, config)?;
    if trials == 0 {
        return Err(value_error("trials: must be at least 1"));
    }
    let (compare_distances_mm, compare_label) = match distances_in {
        Some(d) => {
            let label = d
                .iter()
                .map(|v| format!("{v}"))
                .collect::<Vec<_>>()
                .join(",");
            (distances_mm("distances_in", &d)?, label)
        }
        None => (
            wfiris_optics::range::parse_distances_mm(
                "distances_in",
                DEFAULT_COMPARE_DISTANCES_IN,
                wfiris_optics::units::LengthUnit::Inch,
            )
            .map_err(optics_error)?,
            DEFAULT_COMPARE_DISTANCES_IN.to_string(),
        ),
    };
    let req = DesignRequest {
        config: cfg,
        report_dir: report_dir.unwrap_or_else(|| DesignRequest::report_dir_beside(&out)),
        camera_file: out,
        compare_distances_mm,
        compare_label,
        trials,
        tolerance,
    };
    let report = py
        .detach(|| run_design(&req, &|_| {}))
        .map_err(report_error)?;
    to_python(py, &report)
}
