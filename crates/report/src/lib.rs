//! Figures and reports of wfiris, built from the libraries' results; the command line only asks for them.
//!
//! [`charts`] turns cameras and results into [`wfiris_figures`] charts: transfer functions through focus before and
//! after decoding (the OTF phase drawn only where there is modulation, [`charts::phase_points`]), mask surfaces,
//! PSFs, score and FNMR against distance, DET curves. [`overlay`] draws a segmentation over its eye. [`demo`] and
//! [`design`] run the demo and the mask design and write their HTML reports from the templates of [`templates`]
//! (minijinja, compiled in). [`volume`] draws the imaging volume's slices and writes its report.
//!
//! ```
//! use num_complex::Complex64;
//! use wfiris_report::charts::phase_points;
//! // A phase that wraps from +3 to −3 rad is drawn as two pieces, not a vertical line across the plot; where
//! // there is no modulation there is no phase.
//! let otf = [Complex64::from_polar(0.5, 3.0), Complex64::from_polar(0.5, -3.0), Complex64::new(0.0, 0.0)];
//! let points = phase_points(&[1.0, 2.0, 3.0], &otf);
//! let drawn: Vec<bool> = points.iter().map(|p| p.1.is_finite()).collect();
//! assert_eq!(drawn, [true, false, true, false]);
//! ```

pub mod charts;
pub mod demo;
pub mod design;
pub mod error;
pub mod overlay;
pub mod templates;
pub mod volume;

pub use error::{ReportError, Result};

/// Refuses a report folder that exists as a file (before any work: the writers would fail only at the end).
pub fn check_report_dir(dir: &std::path::Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(ReportError::NotAFolder(dir.to_path_buf()));
    }
    Ok(())
}
