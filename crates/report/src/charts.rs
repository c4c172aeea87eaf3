//! The figures of wfiris built from its results: transfer functions through focus before and after decoding (paper
//! Figs. 14, 16, 18, 19, 20), the mask surface (Fig. 15), PSFs, iris score against distance (Fig. 21), FNMR against
//! distance, and an evaluation's DET curve and score histograms.

use std::path::Path;

use num_complex::Complex64;
use wfiris_decode::{decoded_otf_x, FilterBank};
use wfiris_experiment::{CameraResult, PopulationResult};
use wfiris_figures::{colormap_rgb, HeatMap, LineChart, Series, PALETTE};
use wfiris_iris::evaluate::EvaluationReport;
use wfiris_iris::metrics::Roc;
use wfiris_iris::segment::SHARPNESS_C;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{through_focus, Camera, Psf, PsfEngine};

use crate::error::{ReportError, Result};

/// Below this modulation the OTF phase is not drawn: there it carries no signal a 10-bit capture could recover,
/// and a real OTF's sign flips at its zeros would read as ±π jumps (the paper's Fig. 19 likewise shows the phase
/// only where there is modulation).
pub const PHASE_MTF_FLOOR: f64 = 0.01;

fn palette_rgb(i: usize) -> [u8; 3] {
    let c = PALETTE[i % PALETTE.len()];
    [c.0, c.1, c.2]
}

/// MTF (or OTF phase) along fx through focus: one curve per distance, coloured from near (dark) to far (bright),
/// optics alone or × the pixel aperture (MTF only).
pub fn through_focus_chart(
    camera: &Camera,
    distances_mm: &[f64],
    max_freq_lpmm: f64,
    phase: bool,
    pixel: bool,
) -> Result<LineChart> {
    let planes = through_focus(camera, distances_mm, false)?;
    let freqs: Vec<f64> = (0..=240)
        .map(|i| max_freq_lpmm * i as f64 / 240.0)
        .collect();
    let curves = planes
        .iter()
        .map(|p| {
            let mut otf = p.psf.otf_x(&freqs);
            if pixel && !phase {
                for (c, &f) in otf.iter_mut().zip(&freqs) {
                    *c *= camera.pixel_mtf(f);
                }
            }
            (p.distance_mm, otf)
        })
        .collect();
    let title = format!(
        "{}: {} through focus (focus {:.1} in)",
        camera.name(),
        if phase { "OTF phase" } else { "MTF" },
        camera.focus_distance_mm() / MM_PER_IN
    );
    let mut chart = transfer_chart(title, &freqs, curves, phase, 1.0, Vec::new());
    chart.x_range = Some((0.0, max_freq_lpmm));
    Ok(chart)
}

/// The points of one phase curve: the OTF's argument where its modulation is at least [`PHASE_MTF_FLOOR`], the
/// line broken (a NaN point) where there is none and where the phase wraps by more than π between samples.
pub fn phase_points(freqs: &[f64], otf: &[Complex64]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(freqs.len());
    let mut last: Option<f64> = None;
    for (&f, c) in freqs.iter().zip(otf) {
        if c.norm() < PHASE_MTF_FLOOR {
            out.push((f, f64::NAN));
            last = None;
            continue;
        }
        // A real OTF's negative lobes read as ±π by rounding; show them as +π.
        let p = if c.arg() < -std::f64::consts::PI + 1e-3 {
            std::f64::consts::PI
        } else {
            c.arg()
        };
        if last.is_some_and(|q| (p - q).abs() > std::f64::consts::PI) {
            out.push((f, f64::NAN));
        }
        out.push((f, p));
        last = Some(p);
    }
    out
}

/// MTF (or OTF phase) against frequency, one curve per distance coloured along the range.
fn transfer_chart(
    title: String,
    freqs: &[f64],
    curves: Vec<(f64, Vec<Complex64>)>,
    phase: bool,
    mtf_max: f64,
    hlines: Vec<(f64, String)>,
) -> LineChart {
    let n = curves.len().max(2) - 1;
    let series = curves
        .iter()
        .enumerate()
        .map(|(i, (d_mm, otf))| {
            let points = if phase {
                phase_points(freqs, otf)
            } else {
                freqs.iter().zip(otf).map(|(&f, c)| (f, c.norm())).collect()
            };
            Series::line(format!("{:.1} in", d_mm / MM_PER_IN), points)
                .with_color(colormap_rgb(0.9 * i as f64 / n as f64))
        })
        .collect();
    LineChart {
        title,
        x_label: "spatial frequency at the sensor (cycles/mm)".into(),
        y_label: if phase {
            "phase (rad)".into()
        } else {
            "MTF".into()
        },
        series,
        hlines,
        y_range: Some(if phase {
            (-std::f64::consts::PI, std::f64::consts::PI)
        } else {
            (0.0, mtf_max)
        }),
        ..Default::default()
    }
}

/// MTF (or OTF phase) along x after decoding — optics × pixel × the bank's filter for each distance — through
/// focus, up to the pixel Nyquist frequency (paper Figs. 18 and 20).
pub fn decoded_chart(
    camera: &Camera,
    engine: &PsfEngine,
    distances_mm: &[f64],
    bank: &FilterBank,
    phase: bool,
) -> Result<LineChart> {
    let nyquist = camera.sensor().nyquist_lpmm();
    let freqs: Vec<f64> = (0..=120).map(|i| nyquist * i as f64 / 120.0).collect();
    let curves = distances_mm
        .iter()
        .map(|&d| {
            let psf = engine.psf(&camera.pupil_phase(d)?);
            Ok((d, decoded_otf_x(camera, &psf, Some(bank.select(d)), &freqs)))
        })
        .collect::<Result<Vec<_>>>()?;
    let title = format!(
        "{}: {} after decoding (three filters)",
        camera.name(),
        if phase { "OTF phase" } else { "MTF" }
    );
    let third = std::f64::consts::FRAC_PI_3;
    let hlines = if phase {
        vec![(third, "+π/3".into()), (-third, "−π/3".into())]
    } else {
        Vec::new()
    };
    Ok(transfer_chart(title, &freqs, curves, phase, 1.1, hlines))
}

/// The mask surface sag over the pupil, µm (Fig. 15).
pub fn mask_map(camera: &Camera) -> Result<HeatMap> {
    let Some(stats) = camera.mask_stats() else {
        return Err(ReportError::NoMask(camera.name().to_string()));
    };
    let n = 161;
    let r_mm = camera.epd_mm() / 2.0;
    let mut values = Vec::with_capacity(n * n);
    for j in 0..n {
        let y = -1.0 + 2.0 * (j as f64 + 0.5) / n as f64;
        for i in 0..n {
            let x = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
            values.push(if x * x + y * y <= 1.0 {
                camera.mask_sag_um(x, y)
            } else {
                f64::NAN
            });
        }
    }
    Ok(HeatMap {
        title: format!(
            "{}: mask sag, {:.1} um PV, max slope {:.1} mrad",
            camera.name(),
            stats.pv_sag_um,
            stats.max_slope_mrad
        ),
        x_label: "x (mm)".into(),
        y_label: "y (mm)".into(),
        values,
        width: n,
        height: n,
        x_range: (-r_mm, r_mm),
        y_range: (-r_mm, r_mm),
        value_label: "sag (um)".into(),
        value_range: None,
        marks: Vec::new(),
        size_px: None,
    })
}

/// Writes a PSF as a grey PNG, peak white, y up, enlarged to at least 400 px; on a log scale (4 decades) if `log`.
pub fn write_psf_png(psf: &Psf, path: &Path, log: bool) -> Result<()> {
    let n = psf.size();
    let peak = psf
        .data()
        .iter()
        .cloned()
        .fold(0.0f32, f32::max)
        .max(f32::MIN_POSITIVE);
    let scale = 400usize.div_ceil(n).max(1);
    let side = n * scale;
    let mut values = vec![0.0f32; side * side];
    for (y, row) in values.chunks_mut(side).enumerate() {
        let iy = n - 1 - y / scale;
        for (x, v) in row.iter_mut().enumerate() {
            let s = psf.data()[iy * n + x / scale] / peak;
            *v = if log {
                (1.0 + s.max(1e-4).log10() / 4.0).max(0.0)
            } else {
                s
            };
        }
    }
    wfiris_figures::write_grey_png(path, side as u32, side as u32, &values, 0.0, 1.0)?;
    Ok(())
}

/// Score against distance, enrolled and impostor eye per camera, with the threshold line (paper Fig. 21).
pub fn score_chart(results: &[CameraResult], threshold: f64) -> LineChart {
    let mut series = Vec::new();
    for (i, r) in results.iter().enumerate() {
        let rgb = palette_rgb(i);
        let curve = |f: fn(&wfiris_experiment::Row) -> f64| {
            r.rows.iter().map(|row| (row.distance_in, f(row))).collect()
        };
        series.push(
            Series::line(
                format!("{} enrolled", r.optics),
                curve(|row| row.enrolled_mean),
            )
            .with_markers()
            .with_color(rgb),
        );
        series.push(
            Series::line(
                format!("{} other eye", r.optics),
                curve(|row| row.impostor_mean),
            )
            .dashed()
            .with_color(rgb),
        );
    }
    LineChart {
        title: "iris score against object distance".into(),
        x_label: "object distance (in)".into(),
        y_label: "score s = 1 − 2·HD".into(),
        series,
        hlines: vec![(threshold, format!("threshold {threshold}"))],
        y_range: Some((0.0, 1.0)),
        ..Default::default()
    }
}

/// ISO/IEC 29794-6 sharpness through focus of the frames recognition saw (docs/quality.md): each camera's median
/// sharpness-kernel power p over the standard's constant c (the standard's sharpness is 100·p²/(p² + c²): 50 % at
/// p/c = 1), on a log scale, against distance. Distances where no frame segmented have no point.
pub fn quality_chart(results: &[CameraResult]) -> LineChart {
    let series = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            Series::line(
                r.optics.clone(),
                r.rows
                    .iter()
                    .filter_map(|row| {
                        row.quality
                            .as_ref()
                            .map(|q| (row.distance_in, q.sharpness_power / SHARPNESS_C))
                    })
                    .collect(),
            )
            .with_markers()
            .with_color(palette_rgb(i))
        })
        .collect();
    LineChart {
        title: "ISO/IEC 29794-6 sharpness against object distance (medians)".into(),
        x_label: "object distance (in)".into(),
        y_label: "sharpness kernel power p / c".into(),
        series,
        hlines: vec![(1.0, "sharpness 50 %".into())],
        log_y: true,
        ..Default::default()
    }
}

/// FNMR at the target FMR against distance, one colour per camera, with the FNMR bound: the imaging volume as a
/// statistic.
pub fn population_chart(results: &[PopulationResult]) -> LineChart {
    let series = results
        .iter()
        .enumerate()
        .map(|(i, r)| {
            Series::line(
                format!("{} ({} eyes)", r.optics, r.eyes),
                r.rows
                    .iter()
                    .map(|row| (row.distance_in, 100.0 * row.fnmr_at_fmr))
                    .collect(),
            )
            .with_markers()
            .with_color(palette_rgb(i))
        })
        .collect();
    LineChart {
        title: format!(
            "false non-match rate at FMR {} against object distance",
            results.first().map_or(1e-3, |r| r.fmr)
        ),
        x_label: "object distance (in)".into(),
        y_label: "FNMR (%)".into(),
        series,
        hlines: results
            .first()
            .map(|r| vec![(100.0 * r.max_fnmr, format!("{} %", 100.0 * r.max_fnmr))])
            .unwrap_or_default(),
        y_range: Some((0.0, 100.0)),
        ..Default::default()
    }
}

/// The DET curve of an evaluation (FMR against FNMR, log axes).
pub fn det_chart(report: &EvaluationReport) -> LineChart {
    let roc = Roc::new(
        &report.genuine_scores,
        report.genuine_pairs_failed,
        &report.impostor_scores,
    );
    let det: Vec<(f64, f64)> = roc
        .det()
        .into_iter()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .collect();
    LineChart {
        title: "DET curve".into(),
        x_label: "false match rate".into(),
        y_label: "false non-match rate".into(),
        series: vec![Series::line("", det)],
        log_x: true,
        log_y: true,
        x_range: Some((1e-5, 1.0)),
        y_range: Some((1e-4, 1.0)),
        ..Default::default()
    }
}

/// Fraction of scores per bin of width 0.02 over [−0.2, 1.0].
fn histogram(scores: &[f64]) -> Vec<(f64, f64)> {
    let bins = 60;
    let mut counts = vec![0usize; bins];
    for &s in scores {
        let b = (((s + 0.2) / 1.2) * bins as f64)
            .floor()
            .clamp(0.0, (bins - 1) as f64) as usize;
        counts[b] += 1;
    }
    counts
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            (
                -0.2 + 1.2 * (i as f64 + 0.5) / bins as f64,
                c as f64 / scores.len().max(1) as f64,
            )
        })
        .collect()
}

/// The genuine and impostor score distributions of an evaluation.
pub fn histogram_chart(report: &EvaluationReport) -> LineChart {
    LineChart {
        title: "score distributions (s = 1 − 2·HD)".into(),
        x_label: "score".into(),
        y_label: "fraction of pairs".into(),
        series: vec![
            Series::line("genuine", histogram(&report.genuine_scores)),
            Series::line("impostor", histogram(&report.impostor_scores)),
        ],
        ..Default::default()
    }
}

/// Writes an evaluation's `det.png` and `histograms.png` into `dir` (created if needed).
pub fn write_evaluation_plots(dir: &Path, report: &EvaluationReport) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    det_chart(report).render(&dir.join("det.png"))?;
    histogram_chart(report).render(&dir.join("histograms.png"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_phase_is_left_out_without_modulation_and_broken_at_wraps() {
        let freqs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let otf = [
            Complex64::from_polar(1.0, 0.0),
            Complex64::from_polar(0.5, 3.0),
            Complex64::from_polar(0.5, -3.0), // wrapped: 3.0 → −3.0 is a jump of 6 rad
            Complex64::from_polar(0.001, 0.0), // no modulation
            Complex64::from_polar(0.2, 0.1),
        ];
        let p = phase_points(&freqs, &otf);
        let ys: Vec<f64> = p.iter().map(|q| q.1).collect();
        assert_eq!(ys[0], 0.0);
        assert!((ys[1] - 3.0).abs() < 1e-12);
        assert!(ys[2].is_nan(), "a break before the wrapped point: {ys:?}");
        assert!((ys[3] + 3.0).abs() < 1e-12);
        assert!(ys[4].is_nan());
        assert!((ys[5] - 0.1).abs() < 1e-12);
    }
}
