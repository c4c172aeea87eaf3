//! The imaging volume's figures and report (`wfiris volume --report DIR`, and the demo's slice): for each camera,
//! top-view slices of the grid — object distance across, the eye's x down, one slice per height y — coloured by
//! the mean genuine score of each position and with the recognised positions ringed; and the recognised
//! cross-section against distance for every camera (the slices stacked).

use std::path::{Path, PathBuf};

use serde::Serialize;
use wfiris_experiment::volume::{VolumeCell, VolumeReport, VolumeResult};
use wfiris_figures::{HeatMap, LineChart, Series};
use wfiris_optics::units::MM_PER_IN;

use crate::error::{ReportError, Result};
use crate::templates::{render, STYLE};

/// An axis' cells as a plotting range: from half a step before the first value to half a step after the last (a
/// lone value stands for a cell of `lone` units).
fn cell_range(axis: &[f64], lone: f64) -> (f64, f64) {
    let step = if axis.len() > 1 {
        axis[1] - axis[0]
    } else {
        lone
    };
    (axis[0] - 0.5 * step, axis[axis.len() - 1] + 0.5 * step)
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-6 * a.abs().max(1.0)
}

/// The cell of `camera` at (x, y) mm and `distance_in`.
fn cell_at(camera: &VolumeResult, x_mm: f64, y_mm: f64, distance_in: f64) -> Option<&VolumeCell> {
    camera
        .cells
        .iter()
        .find(|c| same(c.x_mm, x_mm) && same(c.y_mm, y_mm) && same(c.distance_in, distance_in))
}

/// The grid's distances, in.
fn distances_in(report: &VolumeReport) -> Vec<f64> {
    report
        .grid
        .distances_mm
        .iter()
        .map(|d| (d / MM_PER_IN * 1e6).round() / 1e6)
        .collect()
}

/// One camera's slice of the grid at height `y_mm`, seen from above: object distance across, the eye's x up the
/// page; each position coloured by its mean genuine score (0–1; blank where no pixel of the iris reached the
/// sensor), the recognised positions ringed. An error when `camera` or `y_mm` is not in the report.
pub fn volume_slice(report: &VolumeReport, camera: usize, y_mm: f64) -> Result<HeatMap> {
    let result = report.cameras.get(camera).ok_or_else(|| {
        ReportError::Invalid(format!(
            "camera {camera}: the report has {} cameras",
            report.cameras.len()
        ))
    })?;
    if !report.grid.ys_mm.iter().any(|&y| same(y, y_mm)) {
        return Err(ReportError::Invalid(format!(
            "y = {y_mm} mm is not one of the grid's heights {:?}",
            report.grid.ys_mm
        )));
    }
    let (ds, xs) = (distances_in(report), &report.grid.xs_mm);
    let mut values = Vec::with_capacity(ds.len() * xs.len());
    let mut marks = Vec::new();
    for &x in xs {
        for &d in &ds {
            let cell = cell_at(result, x, y_mm, d);
            values.push(match cell {
                Some(c) if c.captured => c.genuine_mean,
                _ => f64::NAN,
            });
            if cell.is_some_and(|c| c.recognised) {
                marks.push((d, x));
            }
        }
    }
    let captured = values.iter().filter(|v| v.is_finite()).count();
    Ok(HeatMap {
        title: format!(
            "{}: y = {y_mm} mm, {} of {captured} positions recognised",
            result.optics,
            marks.len(),
        ),
        x_label: "object distance (in)".into(),
        y_label: "eye's x from the axis (mm)".into(),
        values,
        width: ds.len(),
        height: xs.len(),
        x_range: cell_range(&ds, 1.0),
        y_range: cell_range(xs, 1.0),
        value_label: "mean genuine score".into(),
        value_range: Some((0.0, 1.0)),
        marks,
        size_px: Some((760, 420)),
    })
}

/// The recognised cross-section against distance, every camera: at each distance the recognised positions × the
/// x and y steps, in² (the grid's slices stacked along z; its integral over z is the volume).
pub fn volume_depth_chart(report: &VolumeReport) -> LineChart {
    let ds = distances_in(report);
    let area_in2 = report.cell_in3
        / if report.grid.distances_mm.len() > 1 {
            (report.grid.distances_mm[1] - report.grid.distances_mm[0]) / MM_PER_IN
        } else {
            1.0 / MM_PER_IN
        };
    let series = report
        .cameras
        .iter()
        .map(|c| {
            Series::line(
                format!("{} ({:.1} in³)", c.optics, c.volume_in3),
                ds.iter()
                    .zip(&c.recognised_per_distance)
                    .map(|(&d, &n)| (d, n as f64 * area_in2))
                    .collect(),
            )
            .with_markers()
        })
        .collect();
    LineChart {
        title: "recognised cross-section against distance".into(),
        x_label: "object distance (in)".into(),
        y_label: "recognised area of the x-y slice (in²)".into(),
        series,
        ..Default::default()
    }
}

#[derive(Serialize)]
struct CameraPage<'a> {
    r: &'a VolumeResult,
    slices: Vec<String>,
}

#[derive(Serialize)]
struct Page<'a> {
    style: &'a str,
    report: &'a VolumeReport,
    ys_mm: &'a [f64],
    cameras: Vec<CameraPage<'a>>,
    distances_in: Vec<f64>,
}

/// The slices' file name of camera `i` at height index `j` (camera names may be paths: they are not used).
pub fn slice_file(i: usize, j: usize) -> String {
    format!("volume-camera{i}-y{j}.png")
}

/// Writes every camera's slices (one per height of the grid), the cross-section chart and `volume.html` into `dir`
/// (created if needed); returns the page's path.
pub fn write_volume_report(dir: &Path, report: &VolumeReport) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    let mut cameras = Vec::new();
    for (i, r) in report.cameras.iter().enumerate() {
        let mut slices = Vec::new();
        for (j, &y) in report.grid.ys_mm.iter().enumerate() {
            let file = slice_file(i, j);
            volume_slice(report, i, y)?.render(&dir.join(&file))?;
            slices.push(file);
        }
        cameras.push(CameraPage { r, slices });
    }
    volume_depth_chart(report).render(&dir.join("volume-depth.png"))?;
    let html = render(
        "volume.html",
        Page {
            style: STYLE,
            report,
            ys_mm: &report.grid.ys_mm,
            cameras,
            distances_in: distances_in(report),
        },
    )?;
    let page = dir.join("volume.html");
    wfiris_image::write_atomic(&page, html.as_bytes()).map_err(|e| ReportError::io(&page, e))?;
    Ok(page)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wfiris_decode::DecodeMode;
    use wfiris_experiment::volume::VolumeGrid;

    /// Two x, one y, three distances; the cell at x = 10 mm, 21.5 in recognised, x = −10 mm at 24.5 in not captured.
    fn report() -> VolumeReport {
        let grid = VolumeGrid {
            xs_mm: vec![-10.0, 10.0],
            ys_mm: vec![0.0],
            distances_mm: [18.5, 21.5, 24.5].map(|d| d * MM_PER_IN).to_vec(),
        };
        let mut cells = Vec::new();
        for d in [18.5, 21.5, 24.5] {
            for x in [-10.0, 10.0] {
                let captured = !(x < 0.0 && d > 24.0);
                let recognised = x > 0.0 && d == 21.5;
                let g = if recognised { 0.6 } else { 0.1 };
                cells.push(VolumeCell {
                    x_mm: x,
                    y_mm: 0.0,
                    distance_in: d,
                    captured,
                    iris_inside: captured,
                    genuine: if captured { vec![g] } else { vec![] },
                    impostor_max: if captured { vec![0.1] } else { vec![] },
                    fnmr_at_fmr: None,
                    fnmr_ci95: None,
                    no_eye: 0,
                    located: 0,
                    located_unshifted: 0,
                    system_shift_px: vec![[0.0, 0.0]; captured as usize],
                    found_offset_px: vec![None; captured as usize],
                    wrong_filter: 0,
                    genuine_mean: if captured { g } else { 0.0 },
                    recognised,
                });
            }
        }
        let cell_in3 = grid.cell_in3();
        VolumeReport {
            eyes: "synthetic faces".into(),
            trials: 1,
            impostors: 1,
            people: 1,
            criteria: None,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            field_decoding: Default::default(),
            enrol_captures: 1,
            threshold: 0.3,
            cell_in3,
            cameras: vec![VolumeResult {
                optics: "traditional".into(),
                sensor: "1024 × 768 px of 4.65 µm".into(),
                decode: DecodeMode::None,
                cells,
                volume_in3: cell_in3,
                volume_cm3: cell_in3 * 2.54f64.powi(3),
                volume_interval_in3: None,
                field_volume_in3: 5.0 * cell_in3,
                touches_grid_edge: false,
                recognised_per_distance: vec![0, 1, 0],
                frames_iris_inside: 5,
                no_eye_iris_inside: 0,
                located_iris_inside: 0,
                located_unshifted_iris_inside: 0,
                threshold_at_fmr_per_distance: Vec::new(),
                wrong_filter: 0,
                patch_grid_per_distance: vec![[1, 1]; 3],
                patch_interpolation_error: 0.0,
            }],
            grid,
        }
    }

    #[test]
    fn a_slice_puts_each_position_where_its_axes_say_and_rings_the_recognised() {
        let r = report();
        let map = volume_slice(&r, 0, 0.0).unwrap();
        assert_eq!((map.width, map.height), (3, 2));
        // Row j is x (bottom row −10 mm), column i the distance.
        assert!((map.values[3 + 1] - 0.6).abs() < 1e-12);
        assert!(map.values[2].is_nan(), "not captured: blank");
        assert!((map.values[0] - 0.1).abs() < 1e-12);
        assert_eq!(map.marks, vec![(21.5, 10.0)]);
        assert!((map.x_range.0 - 17.0).abs() < 1e-9 && (map.x_range.1 - 26.0).abs() < 1e-9);
        assert_eq!(map.y_range, (-20.0, 20.0));
        assert!(volume_slice(&r, 0, 5.0)
            .unwrap_err()
            .to_string()
            .contains("heights"));
        assert!(volume_slice(&r, 1, 0.0)
            .unwrap_err()
            .to_string()
            .contains("1 cameras"));
    }

    #[test]
    fn the_cross_section_is_the_recognised_cells_times_the_x_and_y_steps() {
        let chart = volume_depth_chart(&report());
        // One cell of 20 mm × 1 mm (a lone y stands for 1 mm) = 0.031 in² at 21.5 in, none elsewhere.
        let p = &chart.series[0].points;
        assert_eq!(p.len(), 3);
        assert!((p[1].0 - 21.5).abs() < 1e-9);
        assert!(
            (p[1].1 - 20.0 / MM_PER_IN.powi(2)).abs() < 1e-9,
            "{}",
            p[1].1
        );
        assert_eq!((p[0].1, p[2].1), (0.0, 0.0));
    }

    #[test]
    fn the_report_holds_every_slice_and_the_table() {
        let dir = std::env::temp_dir().join(format!("wfiris-volume-report-{}", std::process::id()));
        let page = write_volume_report(&dir, &report()).unwrap();
        let html = std::fs::read_to_string(&page).unwrap();
        assert!(
            html.contains("traditional") && html.contains(&slice_file(0, 0)),
            "{html}"
        );
        for f in [slice_file(0, 0), "volume-depth.png".into()] {
            assert!(std::fs::metadata(dir.join(&f)).unwrap().len() > 1000, "{f}");
        }
        assert!(html.contains("One enrolled eye"), "{html}");
        // A population's page states its criterion instead of one eye's.
        let population = VolumeReport {
            people: 20,
            criteria: Some(wfiris_experiment::population::Criteria::default()),
            ..report()
        };
        let html =
            std::fs::read_to_string(write_volume_report(&dir, &population).unwrap()).unwrap();
        assert!(
            html.contains("A population: 20 people") && html.contains("0.001"),
            "{html}"
        );
        assert!(!html.contains("One enrolled eye"), "{html}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
