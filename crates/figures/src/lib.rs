//! Figures for wfiris: [`LineChart`]s (MTF and PTF through focus, iris score against distance, DET curves) and
//! [`HeatMap`]s (mask surfaces, PSFs), rendered to PNG or SVG by the file's extension with [`LineChart::render`]
//! and [`HeatMap::render`]; grey images written with [`write_grey_png`].
//!
//! The crate knows nothing of optics or irises: callers hand it numbers and labels.
//!
//! ```
//! use wfiris_figures::{FigureError, LineChart, Series};
//! let chart = LineChart {
//!     title: "score".into(),
//!     x_label: "distance (in)".into(),
//!     y_label: "s".into(),
//!     // A NaN breaks the line into two pieces.
//!     series: vec![Series::line("enrolled", vec![(18.0, 0.1), (20.0, 0.8), (22.0, f64::NAN), (24.0, 0.5)])],
//!     hlines: vec![(0.3, "threshold".into())],
//!     ..Default::default()
//! };
//! let dir = std::env::temp_dir().join(format!("wfiris-figures-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! chart.render(&dir.join("score.svg")).unwrap();
//! assert!(std::fs::read_to_string(dir.join("score.svg")).unwrap().contains("threshold"));
//! assert!(matches!(chart.render(&dir.join("score.gif")), Err(FigureError::Format { .. })));
//! std::fs::remove_dir_all(&dir).ok();
//! ```

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    #[error("{path}: unsupported figure format (use .png or .svg)")]
    Format { path: String },
    #[error("{path}: {reason}")]
    Draw { path: String, reason: String },
    #[error("figure has no data: {0}")]
    Empty(String),
}

pub type Result<T> = std::result::Result<T, FigureError>;

/// One curve of a line chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Draw markers at the points as well as the line.
    pub markers: bool,
    /// RGB colour; `None` takes the palette colour of the series' position.
    pub color: Option<[u8; 3]>,
    pub dashed: bool,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            markers: false,
            color: None,
            dashed: false,
        }
    }

    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }

    pub fn with_color(mut self, rgb: [u8; 3]) -> Self {
        self.color = Some(rgb);
        self
    }

    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// A line chart: several series, optional horizontal reference lines, linear or log axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Horizontal lines (y, label), drawn dashed: a decision threshold, say.
    pub hlines: Vec<(f64, String)>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub log_x: bool,
    pub log_y: bool,
    pub size_px: Option<(u32, u32)>,
}

/// A colour-mapped 2-D field with a colour bar.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Row-major, `width`×`height`, first row at the bottom (y = y_range.0).
    pub values: Vec<f64>,
    pub width: usize,
    pub height: usize,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub value_label: String,
    /// The values the colour bar spans; the data's own range when `None` (values outside are clamped).
    pub value_range: Option<(f64, f64)>,
    /// Points marked with a ring (in the axes' units), e.g. the cells that pass a test.
    pub marks: Vec<(f64, f64)>,
    pub size_px: Option<(u32, u32)>,
}

/// The palette series are drawn in (colour-blind safe, after Okabe & Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

enum Kind {
    Png,
    Svg,
}

/// A figure that can draw itself on any plotters backend.
trait Draw {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()>;
}

/// Draws `figure` into a PNG or SVG file, chosen by the extension of `path`.
fn render_to<F: Draw>(figure: &F, path: &Path, size: (u32, u32)) -> Result<()> {
    match kind_of(path)? {
        // Drawn in memory, then written whole (`wfiris_image::write_atomic`): a figure that cannot be written
        // leaves nothing behind, and the error is the file system's, in words.
        Kind::Png => {
            let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
                figure.draw(&root, path)?;
                root.present().map_err(|e| draw_err(path, e))?;
            }
            let mut png = std::io::Cursor::new(Vec::new());
            image::RgbImage::from_raw(size.0, size.1, rgb)
                .expect("the buffer has the figure's size")
                .write_to(&mut png, image::ImageFormat::Png)
                .map_err(|e| draw_err(path, e))?;
            write_file(path, png.get_ref())
        }
        Kind::Svg => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                figure.draw(&root, path)?;
                root.present().map_err(|e| draw_err(path, e))?;
            }
            write_file(path, svg.as_bytes())
        }
    }
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    wfiris_image::write_atomic(path, bytes).map_err(|e| draw_err(path, e))
}

fn kind_of(path: &Path) -> Result<Kind> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("png") => Ok(Kind::Png),
        Some("svg") => Ok(Kind::Svg),
        _ => Err(FigureError::Format {
            path: path.display().to_string(),
        }),
    }
}

fn draw_err(path: &Path, e: impl std::fmt::Display) -> FigureError {
    FigureError::Draw {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() {
        Some(if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        })
    } else {
        None
    }
}

impl LineChart {
    /// Renders to `path` (PNG or SVG by extension).
    pub fn render(&self, path: &Path) -> Result<()> {
        render_to(self, path, self.size_px.unwrap_or((900, 600)))
    }

    fn ranges(&self) -> Result<((f64, f64), (f64, f64))> {
        let pts = || self.series.iter().flat_map(|s| s.points.iter());
        let keep = |v: &f64, log: bool| !log || *v > 0.0;
        let x = match self.x_range {
            Some(r) => r,
            None => finite_range(pts().map(|p| p.0).filter(|v| keep(v, self.log_x)))
                .ok_or_else(|| FigureError::Empty(self.title.clone()))?,
        };
        let y = match self.y_range {
            Some(r) => r,
            None => {
                let r = finite_range(
                    pts()
                        .map(|p| p.1)
                        .chain(self.hlines.iter().map(|h| h.0))
                        .filter(|v| keep(v, self.log_y)),
                )
                .ok_or_else(|| FigureError::Empty(self.title.clone()))?;
                if self.log_y {
                    r
                } else {
                    let pad = 0.05 * (r.1 - r.0);
                    (r.0 - pad, r.1 + pad)
                }
            }
        };
        Ok((x, y))
    }
}

impl Draw for LineChart {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| draw_err(path, e);
        root.fill(&WHITE).map_err(err)?;
        let (xr, yr) = self.ranges()?;
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .label_style(("sans-serif", 14))
                    .axis_desc_style(("sans-serif", 16))
                    .x_desc(&self.x_label)
                    .y_desc(&self.y_label)
                    .light_line_style(RGBColor(235, 235, 235))
                    .draw()
                    .map_err(err)?;
                for (i, s) in self.series.iter().enumerate() {
                    let color = s
                        .color
                        .map_or(PALETTE[i % PALETTE.len()], |[r, g, b]| RGBColor(r, g, b));
                    // A non-finite point breaks the line: each finite run is drawn on its own.
                    let visible = |p: &(f64, f64)| {
                        p.0.is_finite()
                            && p.1.is_finite()
                            && (!self.log_x || p.0 > 0.0)
                            && (!self.log_y || p.1 > 0.0)
                    };
                    let runs = finite_runs(&s.points, visible);
                    let pts: Vec<(f64, f64)> = runs.iter().flatten().copied().collect();
                    let style = color.stroke_width(2);
                    for (k, run) in runs.into_iter().enumerate() {
                        let anno = if s.dashed {
                            chart
                                .draw_series(DashedLineSeries::new(run, 6, 4, style))
                                .map_err(err)?
                        } else {
                            chart
                                .draw_series(LineSeries::new(run, style))
                                .map_err(err)?
                        };
                        if k == 0 && !s.label.is_empty() {
                            anno.label(s.label.clone()).legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                            });
                        }
                    }
                    if s.markers {
                        chart
                            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                            .map_err(err)?;
                    }
                }
                for (y, label) in &self.hlines {
                    let line = vec![(xr.0, *y), (xr.1, *y)];
                    let anno = chart
                        .draw_series(DashedLineSeries::new(line, 8, 6, BLACK.stroke_width(1)))
                        .map_err(err)?;
                    if !label.is_empty() {
                        anno.label(label.clone()).legend(|(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(1))
                        });
                    }
                }
                if self.series.iter().any(|s| !s.label.is_empty()) || !self.hlines.is_empty() {
                    chart
                        .configure_series_labels()
                        .label_font(("sans-serif", 14))
                        .background_style(WHITE.mix(0.85))
                        .border_style(RGBColor(180, 180, 180))
                        .position(SeriesLabelPosition::UpperRight)
                        .draw()
                        .map_err(err)?;
                }
            }};
        }
        match (self.log_x, self.log_y) {
            (false, false) => body!(builder
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(err)?),
            (true, false) => body!(builder
                .build_cartesian_2d((xr.0..xr.1).log_scale(), yr.0..yr.1)
                .map_err(err)?),
            (false, true) => body!(builder
                .build_cartesian_2d(xr.0..xr.1, (yr.0..yr.1).log_scale())
                .map_err(err)?),
            (true, true) => body!(builder
                .build_cartesian_2d((xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())
                .map_err(err)?),
        }
        Ok(())
    }
}

/// [`colormap`] as plain RGB, for [`Series::with_color`].
pub fn colormap_rgb(t: f64) -> [u8; 3] {
    let c = colormap(t);
    [c.0, c.1, c.2]
}

/// Viridis-like colour map on [0, 1] (piecewise linear through five anchor colours of matplotlib's viridis).
pub fn colormap(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (ANCHORS.len() - 1) as f64;
    let i = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (ANCHORS[i], ANCHORS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl HeatMap {
    /// Renders to `path` (PNG or SVG by extension).
    pub fn render(&self, path: &Path) -> Result<()> {
        if self.values.len() != self.width * self.height || self.values.is_empty() {
            return Err(FigureError::Empty(self.title.clone()));
        }
        render_to(self, path, self.size_px.unwrap_or((820, 700)))
    }
}

impl Draw for HeatMap {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>, path: &Path) -> Result<()> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| draw_err(path, e);
        root.fill(&WHITE).map_err(err)?;
        let (lo, hi) = match self.value_range {
            Some((lo, hi)) if lo.is_finite() && hi.is_finite() && hi > lo => (lo, hi),
            _ => finite_range(self.values.iter().cloned())
                .ok_or_else(|| FigureError::Empty(self.title.clone()))?,
        };
        let (main, bar) = root.split_horizontally(root.dim_in_pixel().0.saturating_sub(130));
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(
                self.x_range.0..self.x_range.1,
                self.y_range.0..self.y_range.1,
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 16))
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .draw()
            .map_err(err)?;
        let dx = (self.x_range.1 - self.x_range.0) / self.width as f64;
        let dy = (self.y_range.1 - self.y_range.0) / self.height as f64;
        let span = hi - lo;
        chart
            .draw_series((0..self.height).flat_map(|j| {
                (0..self.width).filter_map(move |i| {
                    let v = self.values[j * self.width + i];
                    if !v.is_finite() {
                        return None;
                    }
                    let x0 = self.x_range.0 + dx * i as f64;
                    let y0 = self.y_range.0 + dy * j as f64;
                    Some(Rectangle::new(
                        [(x0, y0), (x0 + dx, y0 + dy)],
                        colormap(((v - lo) / span).clamp(0.0, 1.0)).filled(),
                    ))
                })
            }))
            .map_err(err)?;
        let ring =
            (main.dim_in_pixel().0 as f64 / self.width.max(1) as f64 / 5.0).clamp(3.0, 12.0) as i32;
        chart
            .draw_series(
                self.marks
                    .iter()
                    .map(|&p| Circle::new(p, ring, WHITE.stroke_width(3))),
            )
            .map_err(err)?;
        chart
            .draw_series(
                self.marks
                    .iter()
                    .map(|&p| Circle::new(p, ring, BLACK.stroke_width(1))),
            )
            .map_err(err)?;
        let mut bar_chart = ChartBuilder::on(&bar)
            .margin_top(50)
            .margin_bottom(57)
            .margin_right(10)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(err)?;
        bar_chart
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(8)
            .y_label_style(("sans-serif", 14))
            .axis_desc_style(("sans-serif", 15))
            .y_desc(&self.value_label)
            .draw()
            .map_err(err)?;
        let steps = 100;
        bar_chart
            .draw_series((0..steps).map(|k| {
                let a = lo + span * k as f64 / steps as f64;
                let b = lo + span * (k + 1) as f64 / steps as f64;
                Rectangle::new(
                    [(0.0, a), (1.0, b)],
                    colormap(k as f64 / steps as f64).filled(),
                )
            }))
            .map_err(err)?;
        Ok(())
    }
}

/// The runs of consecutive points that pass `visible`: a point that does not (NaN, say) ends a run.
fn finite_runs(
    points: &[(f64, f64)],
    visible: impl Fn(&(f64, f64)) -> bool,
) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current = Vec::new();
    for p in points {
        if visible(p) {
            current.push(*p);
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

/// Writes `values` (row-major, `width`×`height`, first row at the top) as an 8-bit grey PNG, mapping `lo..hi` to
/// 0..255 (clamped).
pub fn write_grey_png(
    path: &Path,
    width: u32,
    height: u32,
    values: &[f32],
    lo: f32,
    hi: f32,
) -> Result<()> {
    if values.len() != (width as usize) * (height as usize) || values.is_empty() {
        return Err(FigureError::Empty(path.display().to_string()));
    }
    let span = if hi > lo { hi - lo } else { 1.0 };
    let bytes: Vec<u8> = values
        .iter()
        .map(|&v| (((v - lo) / span).clamp(0.0, 1.0) * 255.0).round() as u8)
        .collect();
    let mut png = std::io::Cursor::new(Vec::new());
    image::GrayImage::from_raw(width, height, bytes)
        .expect("size checked above")
        .write_to(&mut png, image::ImageFormat::Png)
        .map_err(|e| draw_err(path, e))?;
    write_file(path, png.get_ref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_png_and_svg_and_refuses_other_formats() {
        let dir = std::env::temp_dir().join(format!("wfiris-figures-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let chart = LineChart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series::line("a", vec![(0.0, 0.0), (1.0, 1.0)]).with_markers()],
            hlines: vec![(0.3, "threshold".into())],
            ..Default::default()
        };
        for name in ["c.png", "c.svg"] {
            chart.render(&dir.join(name)).unwrap();
            assert!(std::fs::metadata(dir.join(name)).unwrap().len() > 100);
        }
        assert!(matches!(
            chart.render(&dir.join("c.gif")),
            Err(FigureError::Format { .. })
        ));
        let map = HeatMap {
            title: "m".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            values: (0..100).map(|v| v as f64).collect(),
            width: 10,
            height: 10,
            x_range: (-1.0, 1.0),
            y_range: (-1.0, 1.0),
            value_label: "v".into(),
            value_range: None,
            marks: Vec::new(),
            size_px: None,
        };
        map.render(&dir.join("m.svg")).unwrap();
        map.render(&dir.join("m.png")).unwrap();
        // A fixed colour range (values outside it clamped) and marked cells.
        let marked = HeatMap {
            value_range: Some((0.0, 50.0)),
            marks: vec![(0.1, 0.1), (-0.5, 0.5)],
            ..map.clone()
        };
        marked.render(&dir.join("marked.svg")).unwrap();
        let svg = std::fs::read_to_string(dir.join("marked.svg")).unwrap();
        assert_eq!(
            svg.matches("<circle").count(),
            4,
            "two rings, each drawn twice"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_nan_point_breaks_the_line() {
        let pts = [
            (0.0, 1.0),
            (1.0, f64::NAN),
            (2.0, 2.0),
            (3.0, 3.0),
            (4.0, f64::INFINITY),
        ];
        let runs = finite_runs(&pts, |p| p.1.is_finite());
        assert_eq!(runs, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
        assert!(finite_runs(&[(0.0, f64::NAN)], |p| p.1.is_finite()).is_empty());
    }

    #[test]
    fn colormap_spans_dark_to_bright() {
        let (a, b) = (colormap(0.0), colormap(1.0));
        assert_eq!((a.0, a.1, a.2), (68, 1, 84));
        assert_eq!((b.0, b.1, b.2), (253, 231, 37));
        assert_eq!(colormap(f64::NAN), colormap(0.0));
    }
}
