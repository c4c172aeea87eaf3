//! `wfiris._wfiris`: the Python bindings of wfiris (PyO3), the native half of the `wfiris` Python package.
//!
//! Each class wraps one library type and adds nothing of its own: a [`PyCamera`] is a [`Camera`] (presets, camera
//! files, TOML text or a spec dict) with its PSF, OTF, MTF and PTF through focus as numpy arrays, and its simulated
//! raw frames of an eye (`Camera.capture`, `wfiris capture`); a [`frames::PyDecoder`] decodes a camera's frames
//! (`wfiris decode`); a [`PyRecognizer`] is a [`Pipeline`] that segments, normalises and encodes numpy images into
//! [`PyTemplate`]s and compares them; a [`PyGallery`] is the SQLite enrolment [`Gallery`]; [`simulate`] and
//! [`simulate_population`] run the imaging-volume experiment and return the same data as `wfiris simulate --format
//! json`; [`design`] optimises a phase mask (`wfiris design`). Distances are in inches, frequencies in cycles/mm at
//! the sensor, as on the CLI. Long calls release the GIL. Errors are the CLI's one-line messages, raised as
//! `ValueError` (bad input), `OSError` (files and the gallery's storage) or `RuntimeError` (a failure of the work).

mod design;
mod frames;

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use serde::Serialize;

use wfiris_decode::DecodeMode;
use wfiris_experiment::{
    run_cameras, run_population_cameras, synthetic_pair, Criteria, ExperimentError,
    PopulationReport, PopulationSpec, Settings, SweepReport,
};
use wfiris_gallery::{matching, EnrolPolicy, Eye, Gallery, GalleryError};
use wfiris_image::{GreyImage, ImageError};
use wfiris_iris::template::Template;
use wfiris_iris::{IrisConfig, IrisError, Pipeline, Probe};
use wfiris_optics::range::parse_distances_mm;
use wfiris_optics::spec::{Falloff, PhotometryOverrides, PRESETS};
use wfiris_optics::units::{LengthUnit, MM_PER_IN};
use wfiris_optics::{mtf_table, Camera, CameraSpec, OpticsError};

/// Two arrays returned together (values and their axis, or values and their mask).
type Pair<'py, A, B> = (Bound<'py, A>, Bound<'py, B>);

/// The cameras `simulate` compares unless told otherwise (as `wfiris simulate`).
const DEFAULT_OPTICS: [&str; 3] = ["traditional", "commercial-f8", "wfc-cubic"];
/// `wfiris simulate`'s default distances, inches.
const DEFAULT_DISTANCES_IN: &str = "12:40:0.5";

// ---------------------------------------------------------------------------------------------------------------
// Errors: the CLI's classification (crates/cli/src/error.rs), as Python exceptions.

fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string().replace(['\n', '\r'], " "))
}

fn optics_error(e: OpticsError) -> PyErr {
    value_error(e)
}

fn image_error(e: ImageError) -> PyErr {
    match &e {
        // A file that cannot be opened at all (missing, a folder, no permission): an OSError, as Python's own open();
        // one that opens but does not decode is bad input.
        ImageError::File { path, .. } if !readable_file(Path::new(path)) => {
            PyOSError::new_err(e.to_string())
        }
        _ => value_error(e),
    }
}

/// Whether `path` is a regular file this process can open.
fn readable_file(path: &Path) -> bool {
    path.is_file() && std::fs::File::open(path).is_ok()
}

fn iris_error(e: IrisError) -> PyErr {
    match e {
        IrisError::Image(e) => image_error(e),
        other => value_error(other),
    }
}

fn gallery_error(e: GalleryError) -> PyErr {
    match e {
        // The gallery file itself: locked, unwritable, damaged, or another program's (the CLI's exit code 3).
        GalleryError::Locked(_)
        | GalleryError::Database { .. }
        | GalleryError::Damaged { .. }
        | GalleryError::BadTemplate { .. } => PyOSError::new_err(e.to_string()),
        GalleryError::Recognition(e) => iris_error(e),
        other => value_error(other),
    }
}

fn experiment_error(e: ExperimentError) -> PyErr {
    if e.is_bad_input() {
        value_error(e)
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

/// Plain data (serde) as Python objects, through JSON: the same values the CLI prints with `--format json`.
fn to_python<'py, T: Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Distances given in inches, read as the CLI reads `--distances-in` (the same checks, the same millimetres).
fn distances_mm(field: &str, distances_in: &[f64]) -> PyResult<Vec<f64>> {
    if distances_in.is_empty() {
        return Err(value_error(format!("{field}: give at least one distance")));
    }
    if let Some(d) = distances_in.iter().find(|d| !d.is_finite()) {
        return Err(value_error(format!(
            "{field}: distances must be finite, got {d}"
        )));
    }
    // Rust's and Python's float formatting both round-trip, so the text parses back to the same values.
    let text: Vec<String> = distances_in.iter().map(|d| format!("{d}")).collect();
    parse_distances_mm(field, &text.join(","), LengthUnit::Inch).map_err(optics_error)
}

fn check_freqs(freqs_lpmm: &[f64]) -> PyResult<()> {
    match freqs_lpmm.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
        Some(f) => Err(value_error(format!(
            "freqs_lpmm: frequencies must be finite and ≥ 0, got {f}"
        ))),
        None => Ok(()),
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Cameras and their optics.

/// A camera: lens, optional phase mask, sensor and photometry (a preset, a camera file, or TOML text).
#[pyclass(module = "wfiris._wfiris", name = "Camera", frozen)]
struct PyCamera {
    inner: Camera,
}

#[pymethods]
impl PyCamera {
    /// A built-in camera by name (`Camera.presets()` lists them).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Camera::preset(name).map_err(optics_error)?,
        })
    }

    /// The names of the built-in cameras.
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        PRESETS.to_vec()
    }

    /// A camera file (TOML, docs/formats.md).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        if !path.is_file() {
            return Err(PyOSError::new_err(format!(
                "{}: no such camera file",
                path.display()
            )));
        }
        Ok(Self {
            inner: Camera::from_spec(&CameraSpec::from_file(&path).map_err(optics_error)?)
                .map_err(optics_error)?,
        })
    }

    /// A camera from the text of a camera file.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<toml>"))]
    fn from_toml(text: &str, origin: &str) -> PyResult<Self> {
        let spec = CameraSpec::from_toml(text, origin).map_err(optics_error)?;
        Ok(Self {
            inner: Camera::from_spec(&spec).map_err(optics_error)?,
        })
    }

    /// A camera from a spec dict (as `spec()` returns, edited), checked as a camera file is.
    #[staticmethod]
    fn from_spec(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text: String = py
            .import("json")?
            .call_method1("dumps", (spec,))?
            .extract()?;
        let spec: CameraSpec =
            serde_json::from_str(&text).map_err(|e| value_error(format!("camera spec: {e}")))?;
        // Through the file format, so that a dict passes the same checks as a camera file.
        Self::from_toml(&spec.to_toml(), "<spec>")
    }

    /// The camera as the text of a camera file (`wfiris optics show`).
    fn to_toml(&self) -> String {
        self.inner.spec().to_toml()
    }

    /// The camera's fields as nested dicts (edit them and pass them to `Camera.from_spec`).
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, self.inner.spec())
    }

    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    #[getter]
    fn efl_mm(&self) -> f64 {
        self.inner.efl_mm()
    }

    #[getter]
    fn f_number(&self) -> f64 {
        self.inner.f_number()
    }

    /// The working F-number at the focus distance (the PSF's scale).
    #[getter]
    fn working_f_number(&self) -> f64 {
        self.inner.working_f_number()
    }

    #[getter]
    fn wavelength_nm(&self) -> f64 {
        self.inner.wavelength_nm()
    }

    #[getter]
    fn focus_distance_in(&self) -> f64 {
        self.inner.focus_distance_mm() / MM_PER_IN
    }

    /// The diffraction cutoff at the sensor, cycles/mm.
    #[getter]
    fn cutoff_lpmm(&self) -> f64 {
        self.inner.cutoff_lpmm()
    }

    /// The sensor's Nyquist frequency, cycles/mm.
    #[getter]
    fn nyquist_lpmm(&self) -> f64 {
        self.inner.sensor().nyquist_lpmm()
    }

    /// Defocus W020 at each distance, waves.
    fn w020_waves<'py>(
        &self,
        py: Python<'py>,
        distances_in: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mm = distances_mm("distances_in", &distances_in)?;
        let w: Vec<f64> = mm
            .iter()
            .map(|&d| self.inner.w020_waves(d))
            .collect::<Result<_, _>>()
            .map_err(optics_error)?;
        Ok(Array1::from(w).into_pyarray(py))
    }

    /// MTF along fx (fy = 0), normalised to 1 at zero frequency: a (distances × frequencies) float64 array equal to
    /// the rows of `wfiris optics mtf` (with `pixel`, the pixel aperture's MTF multiplied in).
    #[pyo3(signature = (distances_in, freqs_lpmm, pixel = false))]
    fn mtf<'py>(
        &self,
        py: Python<'py>,
        distances_in: Vec<f64>,
        freqs_lpmm: Vec<f64>,
        pixel: bool,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mm = distances_mm("distances_in", &distances_in)?;
        check_freqs(&freqs_lpmm)?;
        let camera = &self.inner;
        let rows = py
            .detach(|| mtf_table(camera, &mm, &freqs_lpmm, pixel))
            .map_err(optics_error)?;
        let flat: Vec<f64> = rows.into_iter().flat_map(|r| r.mtf).collect();
        Array2::from_shape_vec((mm.len(), freqs_lpmm.len()), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// OTF along fx, complex, normalised to 1 at zero frequency, phase referred to the chief ray: (distances ×
    /// frequencies) complex128.
    fn otf<'py>(
        &self,
        py: Python<'py>,
        distances_in: Vec<f64>,
        freqs_lpmm: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<numpy::Complex64>>> {
        let mm = distances_mm("distances_in", &distances_in)?;
        check_freqs(&freqs_lpmm)?;
        let camera = &self.inner;
        let flat = py.detach(|| -> Result<Vec<numpy::Complex64>, OpticsError> {
            use rayon::prelude::*;
            let rows: Vec<Vec<numpy::Complex64>> = mm
                .par_iter()
                .map(|&d| {
                    camera.check_distance(d)?;
                    Ok(camera
                        .psf(d)?
                        .otf_x(&freqs_lpmm)
                        .into_iter()
                        .map(|c| numpy::Complex64::new(c.re, c.im))
                        .collect())
                })
                .collect::<Result<_, OpticsError>>()?;
            Ok(rows.into_iter().flatten().collect())
        });
        let flat = flat.map_err(optics_error)?;
        Array2::from_shape_vec((mm.len(), freqs_lpmm.len()), flat)
            .map(|a| a.into_pyarray(py))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The PSF at one distance: (psf, x_um), a square float32 array summing to 1 (rows from y = −size/2 up) and
    /// the sample positions along each axis, µm at the sensor (the chief ray at index size/2).
    #[pyo3(signature = (distance_in, window_um = None))]
    fn psf<'py>(
        &self,
        py: Python<'py>,
        distance_in: f64,
        window_um: Option<f64>,
    ) -> PyResult<Pair<'py, PyArray2<f32>, PyArray1<f64>>> {
        let d = distances_mm("distance_in", &[distance_in])?[0];
        let camera = &self.inner;
        let psf = py.detach(|| camera.psf(d)).map_err(optics_error)?;
        let side = match window_um {
            None => psf.energy_window(0.995),
            Some(w) if w.is_finite() && w > 0.0 => {
                ((w / psf.dx_um()).round() as usize).clamp(1, psf.size())
            }
            Some(w) => return Err(value_error(format!("window_um: must be > 0, got {w}"))),
        };
        let psf = psf.crop(side);
        let n = psf.size();
        let x: Vec<f64> = (0..n).map(|i| psf.coord_um(i)).collect();
        let data = Array2::from_shape_vec((n, n), psf.data().to_vec())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok((data.into_pyarray(py), Array1::from(x).into_pyarray(py)))
    }

    /// Simulated raw frames of an eye through this camera (`wfiris capture`): a list with one float32 array of
    /// (trials × height × width) per distance, each frame as a frame file holds it (DN / (2^bits − 1) of the camera's
    /// ADC, its black-level pedestal on; `Decoder.decode` takes it as it is). `eye`: None for the synthetic pair's
    /// enrolled eye of `seed` (`sources` source images), an eye image file, or a 2-D numpy image of a best-focus NIR
    /// eye — its scale from the segmented iris taken as `iris_diameter_mm`. Frame t at distance d has the noise of
    /// `wfiris capture --seed SEED`'s frame `<d>in_<t>.png` for the same distances and trials. Frames grow with the
    /// magnification, so their size differs between distances.
    #[pyo3(signature = (eye, distances_in, *, trials = 1, seed = 2005, iris_diameter_mm = 11.0, sources = 3, recognizer = None))]
    #[allow(clippy::too_many_arguments)]
    fn capture<'py>(
        &self,
        py: Python<'py>,
        eye: Option<&Bound<'py, PyAny>>,
        distances_in: Vec<f64>,
        trials: usize,
        seed: u64,
        iris_diameter_mm: f64,
        sources: u32,
        recognizer: Option<PyRef<'_, PyRecognizer>>,
    ) -> PyResult<Vec<Bound<'py, PyArray3<f32>>>> {
        frames::capture(
            py,
            &self.inner,
            eye,
            distances_in,
            trials,
            seed,
            iris_diameter_mm,
            sources,
            recognizer.as_deref(),
        )
    }

    fn __repr__(&self) -> String {
        format!("Camera('{}')", self.inner.name())
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Images, recognition and templates.

/// Where a float image's median must lie: images are on a scale of [0, 1] (a decoded frame's samples may lie
/// beyond it).
const FLOAT_RANGE: (f32, f32) = (-0.5, 1.5);

/// A 2-D numpy image as a [`GreyImage`]: uint8 (÷255), uint16 (÷65535) or finite float32/float64 on a scale of
/// [0, 1] (its median within [`FLOAT_RANGE`]).
fn grey_image(image: &Bound<'_, PyAny>) -> PyResult<GreyImage> {
    fn collect<T: numpy::Element + Copy>(
        a: &Bound<'_, PyArray2<T>>,
        f: impl Fn(T) -> f32,
    ) -> (usize, usize, Vec<f32>) {
        let view = a.readonly();
        let v = view.as_array();
        let (h, w) = v.dim();
        (w, h, v.iter().map(|&x| f(x)).collect())
    }
    let (w, h, data) = if let Ok(a) = image.cast::<PyArray2<u8>>() {
        collect(a, |v| v as f32 / 255.0)
    } else if let Ok(a) = image.cast::<PyArray2<u16>>() {
        collect(a, |v| v as f32 / 65535.0)
    } else if let Ok(a) = image.cast::<PyArray2<f32>>() {
        collect(a, |v| v)
    } else if let Ok(a) = image.cast::<PyArray2<f64>>() {
        collect(a, |v| v as f32)
    } else {
        let described = match (image.getattr("dtype"), image.getattr("ndim")) {
            (Ok(dtype), Ok(ndim)) => format!("a {ndim}-D array of {dtype}"),
            _ => format!("a {}", image.get_type().name()?),
        };
        return Err(value_error(format!(
            "image: expected a 2-D numpy array of uint8, uint16, float32 or float64, got {described}"
        )));
    };
    if let Some(v) = data.iter().find(|v| !v.is_finite()) {
        return Err(value_error(format!(
            "image: float samples must be finite, got {v}"
        )));
    }
    // A decoded frame rings past black and white, and a corneal reflection decodes far above white; an image whose
    // median is outside FLOAT_RANGE is on another scale (0–255 floats, say) and refused.
    let mut sorted = data.clone();
    let mid = sorted.len() / 2;
    if let Some((_, median, _)) =
        (!sorted.is_empty()).then(|| sorted.select_nth_unstable_by(mid, f32::total_cmp))
    {
        if !(FLOAT_RANGE.0..=FLOAT_RANGE.1).contains(median) {
            return Err(value_error(format!(
                "image: float samples are on a scale of [0, 1]; this image's median is {median}"
            )));
        }
    }
    GreyImage::new(w, h, data).map_err(image_error)
}

/// Reads an eye image file as the CLI does (JPEG, PNG, BMP, TIFF, PNM; colour turned to grey; 10- and 12-bit data
/// in 16-bit files scaled as such): a float32 array in [0, 1].
#[pyfunction]
fn read_image<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let img = py.detach(|| GreyImage::open(&path)).map_err(image_error)?;
    grey_array(py, &img)
}

fn grey_array<'py>(py: Python<'py>, img: &GreyImage) -> PyResult<Bound<'py, PyArray2<f32>>> {
    Array2::from_shape_vec((img.height(), img.width()), img.data().to_vec())
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// An iris template: a masked iris code and the encoder that made it.
#[pyclass(module = "wfiris._wfiris", name = "Template", frozen)]
#[derive(Clone)]
struct PyTemplate {
    inner: Template,
}

#[pymethods]
impl PyTemplate {
    /// The template in wfiris' checksummed binary format (docs/formats.md).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.to_bytes())
    }

    /// A template from `to_bytes()`'s bytes; truncated or damaged bytes raise ValueError.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        Ok(Self {
            inner: Template::from_bytes(data).map_err(iris_error)?,
        })
    }

    /// The encoder's descriptor (templates of different encoders are never compared).
    #[getter]
    fn encoder(&self) -> &str {
        &self.inner.encoder
    }

    /// (rows, columns, bits per cell) of the code.
    #[getter]
    fn shape(&self) -> (usize, usize, usize) {
        let c = &self.inner.code;
        (c.rows(), c.cols(), c.bits_per_cell())
    }

    /// Bits that are valid (not masked).
    #[getter]
    fn valid_bits(&self) -> u32 {
        self.inner.code.valid_bits()
    }

    /// (code, mask): uint8 arrays of `shape`, 1 for a set bit and for a valid bit.
    fn bits<'py>(&self, py: Python<'py>) -> PyResult<Pair<'py, PyArray3<u8>, PyArray3<u8>>> {
        let c = &self.inner.code;
        let (r, k, b) = (c.rows(), c.cols(), c.bits_per_cell());
        let mut code = Array3::<u8>::zeros((r, k, b));
        let mut mask = Array3::<u8>::zeros((r, k, b));
        for i in 0..r {
            for j in 0..k {
                for l in 0..b {
                    let (v, ok) = c.get(i, j, l);
                    code[(i, j, l)] = u8::from(v);
                    mask[(i, j, l)] = u8::from(ok);
                }
            }
        }
        Ok((code.into_pyarray(py), mask.into_pyarray(py)))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner.to_bytes() == other.inner.to_bytes()
    }

    fn __repr__(&self) -> String {
        let (r, k, b) = self.shape();
        format!(
            "Template(encoder='{}', shape=({r}, {k}, {b}), valid_bits={})",
            self.inner.encoder,
            self.valid_bits()
        )
    }
}

/// One encoded eye: its template, the segmentation it came from and the normalised texture.
#[pyclass(module = "wfiris._wfiris", name = "Encoded", frozen)]
struct PyEncoded {
    template: PyTemplate,
    segmentation: SegmentationOut,
    texture_values: Vec<f32>,
    texture_valid: Vec<bool>,
    texture_shape: (usize, usize),
}

/// The segmentation's boundaries and quality (the fields `wfiris segment` prints).
#[derive(Serialize, Clone)]
struct SegmentationOut {
    pupil: wfiris_image::Circle,
    limbus: wfiris_image::Circle,
    upper_lid: Option<wfiris_image::Eyelid>,
    lower_lid: Option<wfiris_image::Eyelid>,
    quality: wfiris_iris::Quality,
}

#[pymethods]
impl PyEncoded {
    #[getter]
    fn template(&self) -> PyTemplate {
        self.template.clone()
    }

    /// Pupil and limbus circles (x, y, r in px), eyelids and quality, as a dict.
    #[getter]
    fn segmentation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.segmentation)
    }

    /// (values, valid): the rubber-sheet texture, (radial × angular) float32 and bool arrays.
    #[getter]
    fn texture<'py>(&self, py: Python<'py>) -> PyResult<Pair<'py, PyArray2<f32>, PyArray2<bool>>> {
        let shape = self.texture_shape;
        let values = Array2::from_shape_vec(shape, self.texture_values.clone());
        let valid = Array2::from_shape_vec(shape, self.texture_valid.clone());
        match (values, valid) {
            (Ok(v), Ok(m)) => Ok((v.into_pyarray(py), m.into_pyarray(py))),
            _ => Err(PyRuntimeError::new_err("texture: inconsistent shape")),
        }
    }
}

/// The iris recognition pipeline: segmentation, normalisation, encoding and matching with one set of settings (the
/// defaults, or a settings file as `--config` takes).
#[pyclass(module = "wfiris._wfiris", name = "Recognizer", frozen)]
struct PyRecognizer {
    inner: Pipeline,
}

#[pymethods]
impl PyRecognizer {
    /// The default settings, or those of `settings` (a TOML file, docs/recognition.md).
    #[new]
    #[pyo3(signature = (settings = None))]
    fn new(settings: Option<PathBuf>) -> PyResult<Self> {
        let cfg = match settings {
            Some(path) => IrisConfig::from_file(&path).map_err(iris_error)?,
            None => IrisConfig::default(),
        };
        Ok(Self {
            inner: Pipeline::new(cfg).map_err(iris_error)?,
        })
    }

    /// Settings from TOML text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let cfg = IrisConfig::from_toml(text, "<toml>").map_err(iris_error)?;
        Ok(Self {
            inner: Pipeline::new(cfg).map_err(iris_error)?,
        })
    }

    /// The settings in force, as TOML.
    fn to_toml(&self) -> String {
        self.inner.config().to_toml()
    }

    /// The encoder's descriptor, stored with every template.
    #[getter]
    fn encoder(&self) -> String {
        self.inner.descriptor()
    }

    /// The decision threshold on the score s = 1 − 2·HD.
    #[getter]
    fn threshold(&self) -> f64 {
        self.inner.config().matching.threshold
    }

    /// Segments, normalises and encodes a 2-D image (uint8, uint16, or float in [0, 1]); an image refused as an
    /// eye (or by the settings' quality policy) raises ValueError.
    fn encode(&self, py: Python<'_>, image: &Bound<'_, PyAny>) -> PyResult<PyEncoded> {
        let img = grey_image(image)?;
        let pipeline = &self.inner;
        let encoded = py.detach(|| pipeline.encode(&img)).map_err(iris_error)?;
        Ok(self.wrap(encoded))
    }

    /// `encode` of an image file (decoded as the CLI decodes it).
    fn encode_file(&self, py: Python<'_>, path: PathBuf) -> PyResult<PyEncoded> {
        let pipeline = &self.inner;
        let encoded = py
            .detach(|| pipeline.encode_file(&path))
            .map_err(|e| iris_error(e.with_origin(&path.display().to_string())))?;
        Ok(self.wrap(encoded))
    }

    /// Compares a probe with a reference over the settings' rotations: a dict with `score` (1 − 2·HD),
    /// `hamming_distance`, `shift` (code columns), `compared_bits` and `accepted`.
    fn compare<'py>(
        &self,
        py: Python<'py>,
        probe: &PyTemplate,
        reference: &PyTemplate,
    ) -> PyResult<Bound<'py, PyAny>> {
        if probe.inner.encoder != reference.inner.encoder {
            return Err(value_error(format!(
                "templates of different encoders cannot be compared ('{}' and '{}')",
                probe.inner.encoder, reference.inner.encoder
            )));
        }
        let cfg = &self.inner.config().matching;
        let s = wfiris_iris::compare(&probe.inner.code, &reference.inner.code, cfg)
            .map_err(iris_error)?;
        #[derive(Serialize)]
        struct Out {
            score: f64,
            hamming_distance: f64,
            shift: isize,
            compared_bits: u32,
            accepted: bool,
        }
        to_python(
            py,
            &Out {
                score: s.score,
                hamming_distance: s.hamming_distance,
                shift: s.shift,
                compared_bits: s.compared_bits,
                accepted: s.accepted(cfg),
            },
        )
    }
}

impl PyRecognizer {
    fn wrap(&self, e: wfiris_iris::Encoded) -> PyEncoded {
        let s = &e.segmentation;
        PyEncoded {
            template: PyTemplate {
                inner: Template {
                    encoder: self.inner.descriptor(),
                    code: e.code,
                },
            },
            segmentation: SegmentationOut {
                pupil: s.pupil,
                limbus: s.limbus,
                upper_lid: s.upper_lid,
                lower_lid: s.lower_lid,
                quality: s.quality,
            },
            texture_shape: (e.texture.radial, e.texture.angular),
            texture_values: e.texture.values,
            texture_valid: e.texture.valid,
        }
    }
}

// ---------------------------------------------------------------------------------------------------------------
// The gallery.

fn parse_eye(eye: &str) -> PyResult<Eye> {
    Eye::parse(eye).map_err(gallery_error)
}

/// The enrolment gallery (one SQLite file): identities with several templates each.
#[pyclass(module = "wfiris._wfiris", name = "Gallery", frozen)]
struct PyGallery {
    inner: Mutex<Gallery>,
    read_only: bool,
}

impl PyGallery {
    fn with<T>(&self, f: impl FnOnce(&mut Gallery) -> Result<T, GalleryError>) -> PyResult<T> {
        let mut g = self
            .inner
            .lock()
            .map_err(|_| PyRuntimeError::new_err("gallery: a previous call panicked"))?;
        f(&mut g).map_err(gallery_error)
    }
}

#[pymethods]
impl PyGallery {
    /// Opens (creating it if needed, unless `read_only`) a gallery file; an older schema is upgraded in place.
    #[new]
    #[pyo3(signature = (path, read_only = false))]
    fn new(path: PathBuf, read_only: bool) -> PyResult<Self> {
        let g = if read_only {
            Gallery::open_read_only(&path)
        } else {
            Gallery::open(&path)
        }
        .map_err(gallery_error)?;
        Ok(Self {
            inner: Mutex::new(g),
            read_only,
        })
    }

    /// Stores templates of one eye ("left" or "right") in one transaction, all or none. `names` label them (default
    /// "template 1", …); `policy` is "new" (refuse an eye enrolled already), "append" or "replace". Returns the
    /// stored rows.
    #[pyo3(signature = (subject, eye, templates, names = None, policy = "new"))]
    fn enroll(
        &self,
        subject: &str,
        eye: &str,
        templates: Vec<PyRef<'_, PyTemplate>>,
        names: Option<Vec<String>>,
        policy: &str,
    ) -> PyResult<Vec<i64>> {
        if self.read_only {
            return Err(value_error("gallery: opened read-only"));
        }
        let eye = parse_eye(eye)?;
        let policy = match policy {
            "new" => EnrolPolicy::New,
            "append" => EnrolPolicy::Append,
            "replace" => EnrolPolicy::Replace,
            other => {
                return Err(value_error(format!(
                    "policy: 'new', 'append' or 'replace', got '{other}'"
                )))
            }
        };
        let names = names.unwrap_or_else(|| {
            (1..=templates.len())
                .map(|i| format!("template {i}"))
                .collect()
        });
        if names.len() != templates.len() {
            return Err(value_error(format!(
                "names: {} names for {} templates",
                names.len(),
                templates.len()
            )));
        }
        let items: Vec<(String, Template)> = names
            .into_iter()
            .zip(templates.iter().map(|t| t.inner.clone()))
            .collect();
        self.with(|g| g.enroll(subject, eye, &items, policy))
    }

    /// The stored templates (of one subject, one eye): dicts with `row`, `subject`, `eye`, `source` and
    /// `template`.
    #[pyo3(signature = (subject = None, eye = None))]
    fn templates<'py>(
        &self,
        py: Python<'py>,
        subject: Option<&str>,
        eye: Option<&str>,
    ) -> PyResult<Vec<Bound<'py, pyo3::types::PyDict>>> {
        let eye = eye.map(parse_eye).transpose()?;
        let stored = self.with(|g| g.templates(subject, eye))?;
        stored
            .into_iter()
            .map(|t| {
                let d = pyo3::types::PyDict::new(py);
                d.set_item("row", t.row)?;
                d.set_item("subject", t.subject)?;
                d.set_item("eye", t.eye.as_str())?;
                d.set_item("source", t.source)?;
                d.set_item("template", PyTemplate { inner: t.template })?;
                Ok(d)
            })
            .collect()
    }

    /// Enrolled eyes and their template counts.
    fn list<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let list = self.with(|g| g.list())?;
        to_python(py, &list)
    }

    /// Removes a subject (one eye, or both); returns how many templates went.
    #[pyo3(signature = (subject, eye = None))]
    fn remove(&self, subject: &str, eye: Option<&str>) -> PyResult<usize> {
        if self.read_only {
            return Err(value_error("gallery: opened read-only"));
        }
        let eye = eye.map(parse_eye).transpose()?;
        self.with(|g| g.remove(subject, eye))
    }

    /// 1:1: the probe against one subject's templates (the best of them), with `recognizer`'s settings: the dict
    /// `wfiris verify` prints.
    #[pyo3(signature = (subject, probe, recognizer, eye = None))]
    fn verify<'py>(
        &self,
        py: Python<'py>,
        subject: &str,
        probe: &PyTemplate,
        recognizer: &PyRecognizer,
        eye: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let eye = eye.map(parse_eye).transpose()?;
        let templates = self.with(|g| g.templates(Some(subject), eye))?;
        if templates.is_empty() {
            return Err(value_error(format!("no enrolment for '{subject}'")));
        }
        let cfg = &recognizer.inner.config().matching;
        let p = Probe::new(&probe.inner.code, cfg.max_shift);
        let v = py
            .detach(|| matching::verify(subject, &templates, &p, &probe.inner.encoder, cfg))
            .map_err(gallery_error)?;
        to_python(py, &v)
    }

    /// 1:N: the `top` best-scoring identities for the probe (dicts `id`, `eye`, `score`, `accepted`).
    #[pyo3(signature = (probe, recognizer, top = 5))]
    fn identify<'py>(
        &self,
        py: Python<'py>,
        probe: &PyTemplate,
        recognizer: &PyRecognizer,
        top: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        if top == 0 {
            return Err(value_error("top: at least 1"));
        }
        let templates = self.with(|g| g.templates(None, None))?;
        if templates.is_empty() {
            return Err(value_error("the gallery has no enrolments"));
        }
        let cfg = &recognizer.inner.config().matching;
        let p = Probe::new(&probe.inner.code, cfg.max_shift);
        let list = py
            .detach(|| matching::identify(&templates, &p, &probe.inner.encoder, cfg, top))
            .map_err(gallery_error)?;
        to_python(py, &list)
    }
}

// ---------------------------------------------------------------------------------------------------------------
// The imaging-volume experiment.

fn cameras(optics: Option<Vec<String>>, distances_mm: &[f64]) -> PyResult<Vec<Camera>> {
    let names = optics.unwrap_or_else(|| DEFAULT_OPTICS.iter().map(|s| s.to_string()).collect());
    if names.is_empty() {
        return Err(value_error("optics: give at least one camera"));
    }
    names
        .iter()
        .map(|name| {
            let c = Camera::resolve(name.trim()).map_err(optics_error)?;
            for &d in distances_mm {
                c.check_distance(d).map_err(optics_error)?;
            }
            Ok(c)
        })
        .collect()
}

/// The option names `light` takes: `wfiris simulate`'s light options (its `--irradiance-mw-per-cm2` … flags).
const LIGHT_OPTIONS: &str =
    "irradiance_mw_per_cm2, falloff, exposure_ms, full_well_e, read_noise_e, \
    quantum_efficiency, cornea_reflectance";

/// `light`, a dict of `wfiris simulate`'s light options by their Python names, as photometry overrides: the same
/// for every camera of the run, checked as a camera file is when they are applied ([`with_light`]).
fn light_overrides(light: Option<&Bound<'_, PyDict>>) -> PyResult<PhotometryOverrides> {
    let mut o = PhotometryOverrides::default();
    let Some(light) = light else {
        return Ok(o);
    };
    for (key, value) in light.iter() {
        let key: String = key.extract().map_err(|_| {
            value_error(format!(
                "light: its keys are option names ({LIGHT_OPTIONS})"
            ))
        })?;
        let number = || -> PyResult<Option<f64>> {
            if value.is_instance_of::<pyo3::types::PyBool>() {
                return Err(value_error(format!("light: {key} is a number, not a bool")));
            }
            value
                .extract::<f64>()
                .map(Some)
                .map_err(|_| value_error(format!("light: {key} is a number")))
        };
        match key.as_str() {
            "irradiance_mw_per_cm2" => o.irradiance_mw_per_cm2 = number()?,
            "exposure_ms" => o.exposure_ms = number()?,
            "full_well_e" => o.full_well_e = number()?,
            "read_noise_e" => o.read_noise_e = number()?,
            "quantum_efficiency" => o.quantum_efficiency = number()?,
            "cornea_reflectance" => o.cornea_reflectance = number()?,
            "falloff" => {
                o.falloff = Some(match value.extract::<String>().as_deref() {
                    Ok("inverse-square") => Falloff::InverseSquare,
                    Ok("none") => Falloff::None,
                    _ => return Err(value_error("light: falloff is 'inverse-square' or 'none'")),
                })
            }
            other => {
                return Err(value_error(format!(
                    "light: unknown option '{other}' (the options: {LIGHT_OPTIONS})"
                )))
            }
        }
    }
    Ok(o)
}

/// `cameras` with the light overrides ([`Camera::with_photometry`], as `wfiris simulate`'s light options): each
/// camera file's `[illumination]` and `[sensor]` photometry replaced where `light` sets it, and checked again.
fn with_light(cameras: Vec<Camera>, light: &PhotometryOverrides) -> PyResult<Vec<Camera>> {
    cameras
        .into_iter()
        .map(|c| c.with_photometry(light).map_err(optics_error))
        .collect()
}

fn settings(
    distances_in: Option<Vec<f64>>,
    design_distances_in: Option<Vec<f64>>,
    trials: usize,
    decode: &str,
    seed: u64,
) -> PyResult<Settings> {
    let distances = match distances_in {
        Some(d) => distances_mm("distances_in", &d)?,
        None => parse_distances_mm("distances_in", DEFAULT_DISTANCES_IN, LengthUnit::Inch)
            .map_err(optics_error)?,
    };
    let design = design_distances_in
        .map(|d| distances_mm("design_distances_in", &d))
        .transpose()?;
    settings_mm(distances, design, trials, decode, seed)
}

/// The experiment's settings (the paper's protocol) at `distances_mm`, as `wfiris simulate` builds them; the filters
/// designed over `design_mm` (the paper's 18–28 in when `None`, as `--design-distances-in`'s default).
fn settings_mm(
    distances_mm: Vec<f64>,
    design_mm: Option<Vec<f64>>,
    trials: usize,
    decode: &str,
    seed: u64,
) -> PyResult<Settings> {
    let decode = DecodeMode::parse(decode).ok_or_else(|| {
        value_error(format!(
            "decode: unknown mode '{decode}' (none, single, bank3, oracle)"
        ))
    })?;
    let paper = Settings::paper_with(distances_mm, trials);
    Ok(Settings {
        decode,
        seed,
        design_distances_mm: design_mm.unwrap_or_else(|| paper.design_distances_mm.clone()),
        ..paper
    })
}

/// A population argument: a number of synthetic eyes or a folder.
fn population_spec(population: &Bound<'_, PyAny>) -> PyResult<PopulationSpec> {
    let refused = || value_error("population: a number of synthetic eyes or a folder of eyes");
    if population.is_instance_of::<pyo3::types::PyBool>() {
        return Err(refused());
    }
    if let Ok(n) = population.extract::<usize>() {
        Ok(PopulationSpec::Synthetic(n))
    } else if let Ok(path) = population.extract::<PathBuf>() {
        Ok(PopulationSpec::Folder(path))
    } else {
        Err(refused())
    }
}

fn recognizer_pipeline(recognizer: Option<&PyRecognizer>) -> PyResult<Pipeline> {
    match recognizer {
        Some(r) => Pipeline::new(r.inner.config().clone()).map_err(iris_error),
        None => Pipeline::new(IrisConfig::default()).map_err(iris_error),
    }
}

/// The imaging-volume experiment for the synthetic pair of eyes (`wfiris simulate`): iris score against distance
/// for each camera. Returns the dict `wfiris simulate --format json` prints, for the same arguments and seed.
/// `light` is a dict of the CLI's light options by their Python names (`full_well_e`, `falloff`, …,
/// docs/python.md), applied to every camera.
#[pyfunction]
#[pyo3(signature = (optics = None, distances_in = None, trials = 10, decode = "bank3", seed = 2005, sources = 3, recognizer = None, design_distances_in = None, light = None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    optics: Option<Vec<String>>,
    distances_in: Option<Vec<f64>>,
    trials: usize,
    decode: &str,
    seed: u64,
    sources: u32,
    recognizer: Option<PyRef<'_, PyRecognizer>>,
    design_distances_in: Option<Vec<f64>>,
    light: Option<&Bound<'_, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let pipeline = recognizer_pipeline(recognizer.as_deref())?;
    wfiris_experiment::check_sources(sources).map_err(experiment_error)?;
    let settings = settings(distances_in, design_distances_in, trials, decode, seed)?;
    let cameras = with_light(
        cameras(optics, &settings.distances_mm)?,
        &light_overrides(light)?,
    )?;
    let results = py
        .detach(|| {
            let (enrolled, impostor, enrol) = synthetic_pair(sources, seed);
            run_cameras(
                &pipeline,
                &cameras,
                &settings,
                (&enrolled, &impostor),
                vec![enrol],
                &|_| {},
            )
        })
        .map_err(experiment_error)?;
    to_python(py, &SweepReport { cameras: results })
}

/// The imaging volume (`wfiris volume`): a face over a grid of positions of its enrolled eye — `x_mm`, `y_mm` from
/// the axis, `distances_in` — through each camera (on `sensor`, a preset name, if given), each frame decoded,
/// searched for eyes, encoded and scored. Returns the dict `wfiris volume --format json` prints for the same
/// arguments: per camera `optics`, `volume_in3`, its interval, and every cell. With `people` ≥ 2, a population at
/// every position, a position recognised where its FNMR at `fmr` is at most `max_fnmr`. With `report_dir`, also
/// writes `wfiris volume --report`'s figures and `volume.html` there. `light` is as `simulate`'s; `yaw_deg` and
/// `pitch_deg` turn the head at every position (`--yaw-deg`, `--pitch-deg`); `eyes`, a folder of eye folders, sets
/// real eyes into the faces (`--eyes`: 2 × people + impostors of them); `field_decoding` is `--field-decoding`;
/// `enrol_captures` is `--enrol-captures`. The defaults are the CLI's.
#[pyfunction]
#[pyo3(signature = (x_mm = None, y_mm = None, distances_in = None, optics = None, sensor = None, trials = 2, impostors = 5, decode = "bank3", seed = 2005, recognizer = None, design_distances_in = None, people = 1, fmr = 1e-3, max_fnmr = 0.01, report_dir = None, light = None, yaw_deg = 0.0, pitch_deg = 0.0, eyes = None, field_decoding = "axis", enrol_captures = 1))]
#[allow(clippy::too_many_arguments)]
fn volume<'py>(
    py: Python<'py>,
    x_mm: Option<Vec<f64>>,
    y_mm: Option<Vec<f64>>,
    distances_in: Option<Vec<f64>>,
    optics: Option<Vec<String>>,
    sensor: Option<String>,
    trials: usize,
    impostors: usize,
    decode: &str,
    seed: u64,
    recognizer: Option<PyRef<'_, PyRecognizer>>,
    design_distances_in: Option<Vec<f64>>,
    people: usize,
    fmr: f64,
    max_fnmr: f64,
    report_dir: Option<PathBuf>,
    light: Option<&Bound<'_, PyDict>>,
    yaw_deg: f64,
    pitch_deg: f64,
    eyes: Option<PathBuf>,
    field_decoding: &str,
    enrol_captures: usize,
) -> PyResult<Bound<'py, PyAny>> {
    use wfiris_experiment::volume::{
        real_eyes_for, FieldDecoding, VolumeGrid, VolumeSpec, DEFAULT_DISTANCES_IN, DEFAULT_OPTICS,
        DEFAULT_SOURCES, DEFAULT_X_MM, DEFAULT_Y_MM,
    };
    let pipeline = recognizer_pipeline(recognizer.as_deref())?;
    let field_decoding = FieldDecoding::parse(field_decoding).map_err(experiment_error)?;
    let axis = |v: Option<Vec<f64>>, default: &str| -> PyResult<Vec<f64>> {
        match v {
            Some(v) => Ok(v),
            None => wfiris_optics::range::parse_number_list("axis", default).map_err(optics_error),
        }
    };
    let distances_in = Some(axis(distances_in, DEFAULT_DISTANCES_IN)?);
    let settings = settings(distances_in, design_distances_in, trials, decode, seed)?;
    let names = optics.unwrap_or_else(|| DEFAULT_OPTICS.split(',').map(str::to_string).collect());
    let mut list = cameras(Some(names), &settings.distances_mm)?;
    if let Some(name) = sensor {
        list = list
            .iter()
            .map(|c| c.on_sensor_preset(&name).map_err(optics_error))
            .collect::<PyResult<_>>()?;
    }
    let list = with_light(list, &light_overrides(light)?)?;
    let spec = VolumeSpec {
        grid: VolumeGrid {
            xs_mm: axis(x_mm, DEFAULT_X_MM)?,
            ys_mm: axis(y_mm, DEFAULT_Y_MM)?,
            distances_mm: settings.distances_mm.clone(),
        },
        trials,
        impostors,
        sources: DEFAULT_SOURCES,
        people,
        criteria: wfiris_experiment::population::Criteria { fmr, max_fnmr },
        yaw_deg,
        pitch_deg,
        field_decoding,
        enrol_captures,
    };
    spec.validate(list.len()).map_err(experiment_error)?;
    // A report folder that is a file is refused before any work, as the CLI refuses it.
    if let Some(dir) = &report_dir {
        wfiris_report::check_report_dir(dir).map_err(design::report_error)?;
    }
    let real = match &eyes {
        Some(dir) => Some(
            py.detach(|| real_eyes_for(&spec, &pipeline.config().segment, dir))
                .map_err(experiment_error)?,
        ),
        None => None,
    };
    let report = py
        .detach(|| {
            wfiris_experiment::run_volume_with(
                &pipeline,
                &list,
                &settings,
                &spec,
                real.as_deref(),
                &|_| {},
            )
        })
        .map_err(experiment_error)?;
    if let Some(dir) = &report_dir {
        py.detach(|| wfiris_report::volume::write_volume_report(dir, &report))
            .map_err(design::report_error)?;
    }
    to_python(py, &report)
}

/// The experiment over a population (`wfiris simulate --population`): `population` is a number of synthetic eyes
/// or a folder of real eyes (the evaluate layout). Returns the dict `wfiris simulate --population … --format json`
/// prints: per camera and distance the FNMR at `fmr`, and the range where it stays ≤ `max_fnmr`.
#[pyfunction]
#[pyo3(signature = (population, optics = None, distances_in = None, trials = 10, decode = "bank3", seed = 2005, sources = 3, fmr = 1e-3, max_fnmr = 0.01, enrol_captures = 1, iris_diameter_mm = 11.0, recognizer = None, design_distances_in = None, light = None))]
#[allow(clippy::too_many_arguments)]
fn simulate_population<'py>(
    py: Python<'py>,
    population: &Bound<'py, PyAny>,
    optics: Option<Vec<String>>,
    distances_in: Option<Vec<f64>>,
    trials: usize,
    decode: &str,
    seed: u64,
    sources: u32,
    fmr: f64,
    max_fnmr: f64,
    enrol_captures: usize,
    iris_diameter_mm: f64,
    recognizer: Option<PyRef<'_, PyRecognizer>>,
    design_distances_in: Option<Vec<f64>>,
    light: Option<&Bound<'_, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let pipeline = recognizer_pipeline(recognizer.as_deref())?;
    wfiris_experiment::check_sources(sources).map_err(experiment_error)?;
    let settings = settings(distances_in, design_distances_in, trials, decode, seed)?;
    let cameras = with_light(
        cameras(optics, &settings.distances_mm)?,
        &light_overrides(light)?,
    )?;
    let criteria = Criteria { fmr, max_fnmr };
    criteria.validate().map_err(experiment_error)?;
    wfiris_experiment::check_enrol_captures(enrol_captures).map_err(experiment_error)?;
    let eyes = population_spec(population)?;
    let segment = pipeline.config().segment.clone();
    let (population, results) = py
        .detach(|| {
            let population =
                eyes.build(&segment, sources, seed, enrol_captures, iris_diameter_mm)?;
            let results = run_population_cameras(
                &pipeline,
                &cameras,
                &population,
                &settings,
                criteria,
                enrol_captures,
                &|_| {},
            )?;
            Ok((population, results))
        })
        .map_err(experiment_error)?;
    to_python(
        py,
        &PopulationReport::new(&population, settings.trials, results),
    )
}

// ---------------------------------------------------------------------------------------------------------------
// A population sweep split into tasks (for Dask or any other engine that maps a function over tasks).

/// What a [`PyPopulationSweep`] is rebuilt from on a worker: its arguments, the cameras and recognition settings as
/// their file formats, the enrolment's templates as bytes (so that workers do not enrol again). Floats travel as
/// their bits, so that a restored sweep is the same sweep exactly.
#[derive(Serialize, serde::Deserialize, Clone)]
struct SweepRecipe {
    eyes: PopulationSpec,
    sources: u32,
    seed: u64,
    enrol_captures: usize,
    iris_diameter_mm_bits: u64,
    cameras_toml: Vec<String>,
    distances_mm_bits: Vec<u64>,
    /// The filters' design range; empty in recipes from before it existed, whose filters were designed over the
    /// swept distances.
    #[serde(default)]
    design_distances_mm_bits: Vec<u64>,
    trials: usize,
    decode: String,
    fmr_bits: u64,
    max_fnmr_bits: u64,
    recognizer_toml: String,
    enrolled: Vec<Vec<Vec<u8>>>,
}

/// An imaging-volume sweep over a population, split into independent tasks (camera × a block of distances): build it
/// once (it enrols every eye), `run` its `tasks()` anywhere — it pickles to a recipe that rebuilds it exactly —
/// and `finish` the chunks into the dict `simulate_population` returns, equal to it for the same arguments.
#[pyclass(module = "wfiris._wfiris", name = "PopulationSweep", frozen)]
struct PyPopulationSweep {
    recipe: SweepRecipe,
    pipeline: Pipeline,
    cameras: Vec<Camera>,
    settings: Settings,
    criteria: Criteria,
    description: String,
    skipped: usize,
    probes: Vec<wfiris_experiment::EyeSource>,
    enrolled: Vec<Vec<wfiris_iris::IrisCode>>,
    /// Per camera, its capture engine and decoder, built by the first task that needs them (once per process).
    rigs: Vec<std::sync::OnceLock<wfiris_experiment::RigParts>>,
}

/// One task's result: the scores of one camera at a block of the sweep's distances.
#[pyclass(module = "wfiris._wfiris", name = "SweepChunk", frozen)]
struct PySweepChunk {
    camera: usize,
    start: usize,
    scores: Vec<wfiris_experiment::DistanceScores>,
}

const CHUNK_MAGIC: &[u8; 8] = b"WFSWEEP1";

impl PySweepChunk {
    /// A plain little-endian layout: floats as their bits, every length before its items.
    fn encode(&self) -> Vec<u8> {
        fn put(out: &mut Vec<u8>, v: u64) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        fn put_scores(out: &mut Vec<u8>, v: &[f64]) {
            put(out, v.len() as u64);
            v.iter().for_each(|x| put(out, x.to_bits()));
        }
        let mut out = CHUNK_MAGIC.to_vec();
        put(&mut out, self.camera as u64);
        put(&mut out, self.start as u64);
        put(&mut out, self.scores.len() as u64);
        for d in &self.scores {
            put(&mut out, d.distance_mm.to_bits());
            let mode = DecodeMode::ALL
                .iter()
                .position(|m| *m == d.decode)
                .unwrap_or(0);
            put(&mut out, mode as u64);
            put(&mut out, d.failed as u64);
            put(&mut out, d.wrong_filter as u64);
            put(&mut out, d.per_eye.len() as u64);
            for e in &d.per_eye {
                put_scores(&mut out, &e.genuine);
                put_scores(&mut out, &e.impostor);
            }
        }
        out
    }

    fn decode(bytes: &[u8]) -> PyResult<Self> {
        let bad = || value_error("sweep chunk: truncated or not a wfiris sweep chunk");
        let body = bytes.strip_prefix(CHUNK_MAGIC.as_slice()).ok_or_else(bad)?;
        let mut words = body.chunks_exact(8).map(|w| {
            let mut b = [0u8; 8];
            b.copy_from_slice(w);
            u64::from_le_bytes(b)
        });
        if body.len() % 8 != 0 {
            return Err(bad());
        }
        let words_left = body.len() / 8;
        let mut next = || words.next().ok_or_else(bad);
        // A length cannot exceed the words that remain: a damaged length does not allocate without bound.
        let length = |next: &mut dyn FnMut() -> PyResult<u64>| -> PyResult<usize> {
            let n = next()? as usize;
            if n > words_left {
                return Err(bad());
            }
            Ok(n)
        };
        let camera = next()? as usize;
        let start = next()? as usize;
        let n = length(&mut next)?;
        let mut scores = Vec::with_capacity(n);
        for _ in 0..n {
            let distance_mm = f64::from_bits(next()?);
            let decode = *DecodeMode::ALL.get(next()? as usize).ok_or_else(bad)?;
            let failed = next()? as usize;
            let wrong_filter = next()? as usize;
            let eyes = length(&mut next)?;
            let mut per_eye = Vec::with_capacity(eyes);
            for _ in 0..eyes {
                let mut e = wfiris_experiment::EyeScores::default();
                for list in [&mut e.genuine, &mut e.impostor] {
                    let k = length(&mut next)?;
                    for _ in 0..k {
                        list.push(f64::from_bits(next()?));
                    }
                }
                per_eye.push(e);
            }
            scores.push(wfiris_experiment::DistanceScores {
                distance_mm,
                decode,
                per_eye,
                failed,
                wrong_filter,
            });
        }
        if words.next().is_some() {
            return Err(bad());
        }
        Ok(Self {
            camera,
            start,
            scores,
        })
    }
}

#[pymethods]
impl PySweepChunk {
    /// (camera index, first distance index, number of distances).
    #[getter]
    fn task(&self) -> (usize, usize, usize) {
        (self.camera, self.start, self.start + self.scores.len())
    }

    /// The chunk as bytes (what pickling sends).
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.encode())
    }

    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        Self::decode(data)
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let restore = py
            .import("wfiris._wfiris")?
            .getattr("SweepChunk")?
            .getattr("from_bytes")?;
        Ok((restore, (self.to_bytes(py),)))
    }
}

impl PyPopulationSweep {
    /// Builds the sweep from its recipe: the eyes, cameras and settings; the enrolment's templates from their bytes
    /// if the recipe carries them, else enrolled here.
    fn build(mut recipe: SweepRecipe) -> Result<Self, PyErr> {
        let cfg =
            IrisConfig::from_toml(&recipe.recognizer_toml, "<recognizer>").map_err(iris_error)?;
        let pipeline = Pipeline::new(cfg).map_err(iris_error)?;
        let distances: Vec<f64> = recipe
            .distances_mm_bits
            .iter()
            .map(|b| f64::from_bits(*b))
            .collect();
        let design: Vec<f64> = if recipe.design_distances_mm_bits.is_empty() {
            distances.clone()
        } else {
            recipe
                .design_distances_mm_bits
                .iter()
                .map(|b| f64::from_bits(*b))
                .collect()
        };
        let settings = settings_mm(
            distances,
            Some(design),
            recipe.trials,
            &recipe.decode,
            recipe.seed,
        )?;
        let cameras = recipe
            .cameras_toml
            .iter()
            .map(|t| {
                let spec = CameraSpec::from_toml(t, "<camera>")?;
                Camera::from_spec(&spec)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(optics_error)?;
        let criteria = Criteria {
            fmr: f64::from_bits(recipe.fmr_bits),
            max_fnmr: f64::from_bits(recipe.max_fnmr_bits),
        };
        criteria.validate().map_err(experiment_error)?;
        wfiris_experiment::check_sources(recipe.sources).map_err(experiment_error)?;
        wfiris_experiment::check_enrol_captures(recipe.enrol_captures).map_err(experiment_error)?;
        let population = recipe
            .eyes
            .build(
                &pipeline.config().segment,
                recipe.sources,
                recipe.seed,
                recipe.enrol_captures,
                f64::from_bits(recipe.iris_diameter_mm_bits),
            )
            .map_err(experiment_error)?;
        settings
            .validate(cameras.len(), population.eyes.len(), population.eyes.len())
            .map_err(experiment_error)?;
        let enrolled = if recipe.enrolled.is_empty() {
            let codes = wfiris_experiment::enroll_population(
                &pipeline,
                &population,
                recipe.enrol_captures,
                &settings,
                &|| {},
            )
            .map_err(experiment_error)?;
            let encoder = pipeline.descriptor();
            recipe.enrolled = codes
                .iter()
                .map(|eye| {
                    eye.iter()
                        .map(|c| {
                            Template {
                                encoder: encoder.clone(),
                                code: c.clone(),
                            }
                            .to_bytes()
                        })
                        .collect()
                })
                .collect();
            codes
        } else {
            recipe
                .enrolled
                .iter()
                .map(|eye| {
                    eye.iter()
                        .map(|b| Template::from_bytes(b).map(|t| t.code))
                        .collect::<Result<Vec<_>, _>>()
                })
                .collect::<Result<Vec<_>, _>>()
                .map_err(iris_error)?
        };
        if enrolled.len() != population.eyes.len() {
            return Err(value_error(
                "sweep: the enrolment does not match the population (another folder?)",
            ));
        }
        Ok(Self {
            rigs: cameras.iter().map(|_| std::sync::OnceLock::new()).collect(),
            probes: population.eyes.iter().map(|(e, _)| e.clone()).collect(),
            description: population.description,
            skipped: population.skipped,
            recipe,
            pipeline,
            cameras,
            settings,
            criteria,
            enrolled,
        })
    }
}

#[pymethods]
impl PyPopulationSweep {
    /// The sweep `simulate_population` runs with the same arguments (every eye enrolled now, once).
    #[new]
    #[pyo3(signature = (population, optics = None, distances_in = None, trials = 10, decode = "bank3", seed = 2005, sources = 3, fmr = 1e-3, max_fnmr = 0.01, enrol_captures = 1, iris_diameter_mm = 11.0, recognizer = None, design_distances_in = None, light = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        population: &Bound<'_, PyAny>,
        optics: Option<Vec<String>>,
        distances_in: Option<Vec<f64>>,
        trials: usize,
        decode: &str,
        seed: u64,
        sources: u32,
        fmr: f64,
        max_fnmr: f64,
        enrol_captures: usize,
        iris_diameter_mm: f64,
        recognizer: Option<PyRef<'_, PyRecognizer>>,
        design_distances_in: Option<Vec<f64>>,
        light: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let pipeline = recognizer_pipeline(recognizer.as_deref())?;
        let settings = settings(distances_in, design_distances_in, trials, decode, seed)?;
        let cameras = with_light(
            cameras(optics, &settings.distances_mm)?,
            &light_overrides(light)?,
        )?;
        let recipe = SweepRecipe {
            eyes: population_spec(population)?,
            sources,
            seed,
            enrol_captures,
            iris_diameter_mm_bits: iris_diameter_mm.to_bits(),
            cameras_toml: cameras.iter().map(|c| c.spec().to_toml()).collect(),
            distances_mm_bits: settings.distances_mm.iter().map(|d| d.to_bits()).collect(),
            design_distances_mm_bits: settings
                .design_distances_mm
                .iter()
                .map(|d| d.to_bits())
                .collect(),
            trials,
            decode: decode.to_string(),
            fmr_bits: fmr.to_bits(),
            max_fnmr_bits: max_fnmr.to_bits(),
            recognizer_toml: pipeline.config().to_toml(),
            enrolled: Vec::new(),
        };
        py.detach(|| Self::build(recipe))
    }

    /// The independent tasks: (camera index, first distance index, end index), `distances_per_task` distances each,
    /// camera by camera.
    #[pyo3(signature = (distances_per_task = 1))]
    fn tasks(&self, distances_per_task: usize) -> PyResult<Vec<(usize, usize, usize)>> {
        if distances_per_task == 0 {
            return Err(value_error("distances_per_task: at least 1"));
        }
        let n = self.settings.distances_mm.len();
        Ok((0..self.cameras.len())
            .flat_map(|c| {
                (0..n)
                    .step_by(distances_per_task)
                    .map(move |a| (c, a, (a + distances_per_task).min(n)))
            })
            .collect())
    }

    /// Runs one task: camera `camera` at distances `start..stop` (indices into the sweep's distances).
    fn run(
        &self,
        py: Python<'_>,
        camera: usize,
        start: usize,
        stop: usize,
    ) -> PyResult<PySweepChunk> {
        let n = self.settings.distances_mm.len();
        let Some(cam) = self.cameras.get(camera) else {
            return Err(value_error(format!(
                "camera: index {camera} of {} cameras",
                self.cameras.len()
            )));
        };
        if !(start < stop && stop <= n) {
            return Err(value_error(format!(
                "distances: {start}..{stop} is not a range of the sweep's {n} distances"
            )));
        }
        let scores = py
            .detach(|| {
                let parts = match self.rigs[camera].get() {
                    Some(parts) => parts.clone(),
                    None => {
                        let parts = wfiris_experiment::RigParts::new(cam, &self.settings)?;
                        // Two tasks racing here build the same parts; the first stored is kept.
                        self.rigs[camera].get_or_init(|| parts).clone()
                    }
                };
                let rig =
                    wfiris_experiment::Rig::from_parts(&self.pipeline, cam, &self.settings, parts);
                wfiris_experiment::population_scores(
                    &rig,
                    &self.enrolled,
                    &self.probes,
                    &self.settings.distances_mm[start..stop],
                    &|| {},
                )
            })
            .map_err(experiment_error)?;
        Ok(PySweepChunk {
            camera,
            start,
            scores,
        })
    }

    /// The result from every task's chunk (in any order): the dict `simulate_population` returns.
    fn finish<'py>(
        &self,
        py: Python<'py>,
        chunks: Vec<PyRef<'py, PySweepChunk>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.settings.distances_mm.len();
        let mut per_camera: Vec<Vec<Option<wfiris_experiment::DistanceScores>>> =
            vec![vec![None; n]; self.cameras.len()];
        for chunk in &chunks {
            let slots = per_camera
                .get_mut(chunk.camera)
                .ok_or_else(|| value_error("chunks: a chunk of another sweep"))?;
            for (k, s) in chunk.scores.iter().enumerate() {
                let slot = slots
                    .get_mut(chunk.start + k)
                    .ok_or_else(|| value_error("chunks: a chunk of another sweep"))?;
                if slot.replace(s.clone()).is_some() {
                    return Err(value_error(format!(
                        "chunks: distance {} of camera {} given twice",
                        chunk.start + k,
                        chunk.camera
                    )));
                }
            }
        }
        let eyes = self.probes.len();
        let results = per_camera
            .into_iter()
            .zip(&self.cameras)
            .map(|(slots, camera)| {
                let scores: Option<Vec<_>> = slots.into_iter().collect();
                let scores = scores.ok_or_else(|| {
                    value_error(format!(
                        "chunks: distances of {} are missing",
                        camera.name()
                    ))
                })?;
                wfiris_experiment::summarise_population(
                    &self.pipeline,
                    camera,
                    &self.enrolled,
                    eyes,
                    &self.settings,
                    self.criteria,
                    &scores,
                )
                .map_err(experiment_error)
            })
            .collect::<PyResult<Vec<_>>>()?;
        to_python(
            py,
            &PopulationReport {
                population: self.description.clone(),
                images_skipped: self.skipped,
                trials: self.settings.trials,
                cameras: results,
            },
        )
    }

    /// The recipe a worker rebuilds the sweep from (the enrolment included).
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let text =
            serde_json::to_vec(&self.recipe).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        Ok(PyBytes::new(py, &text))
    }

    /// A sweep rebuilt from `to_bytes()` (its eyes rendered or read again, its enrolment not repeated).
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let recipe: SweepRecipe = serde_json::from_slice(data)
            .map_err(|e| value_error(format!("sweep: not a sweep's bytes ({e})")))?;
        py.detach(|| Self::build(recipe))
    }

    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let restore = py
            .import("wfiris._wfiris")?
            .getattr("PopulationSweep")?
            .getattr("from_bytes")?;
        Ok((restore, (self.to_bytes(py)?,)))
    }

    #[getter]
    fn eyes(&self) -> usize {
        self.probes.len()
    }

    #[getter]
    fn optics(&self) -> Vec<String> {
        self.cameras.iter().map(|c| c.name().to_string()).collect()
    }

    #[getter]
    fn distances_in(&self) -> Vec<f64> {
        self.settings
            .distances_mm
            .iter()
            .map(|d| d / MM_PER_IN)
            .collect()
    }
}

#[pymodule]
fn _wfiris(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCamera>()?;
    m.add_class::<PyRecognizer>()?;
    m.add_class::<PyTemplate>()?;
    m.add_class::<PyEncoded>()?;
    m.add_class::<PyGallery>()?;
    m.add_class::<PyPopulationSweep>()?;
    m.add_class::<PySweepChunk>()?;
    m.add_class::<frames::PyDecoder>()?;
    m.add_function(wrap_pyfunction!(frames::enrolment_capture, m)?)?;
    m.add_function(wrap_pyfunction!(design::design, m)?)?;
    m.add_function(wrap_pyfunction!(design::design_report, m)?)?;
    m.add_function(wrap_pyfunction!(design::design_config, m)?)?;
    m.add_function(wrap_pyfunction!(read_image, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_population, m)?)?;
    m.add_function(wrap_pyfunction!(volume, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
