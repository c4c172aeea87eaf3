//! The camera as a device from Python: simulated raw frames of an eye ([`capture`], `Camera.capture`), the
//! enrolment frame ([`enrolment_capture`]) and a camera's frame decoder ([`PyDecoder`]) — `wfiris capture` and
//! `wfiris decode` on numpy arrays. Frames are float32 arrays as a frame file holds them: DN / (2^bits − 1) of the
//! camera's ADC, its black-level pedestal on.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray2, PyArray3};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use serde::Serialize;

use wfiris_capture::Scene;
use wfiris_decode::{
    DecodeError, DecodeMode, FilterChoice, FilterDesign, FrameDecoder, FrameSettings,
};
use wfiris_experiment::{
    capture_series, check_iris_diameter_mm, check_sources, eye_of_image, image_eye, synthetic_pair,
    CaptureRecord, EyeSource, Role, Settings,
};
use wfiris_image::GreyImage;
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

use crate::{
    distances_mm, experiment_error, grey_array, grey_image, image_error, optics_error,
    recognizer_pipeline, settings_mm, to_python, value_error, PyCamera, PyRecognizer,
};

/// The filters' design distances unless told otherwise (`wfiris decode --design-distances-in`'s default), inches.
const DEFAULT_DESIGN_DISTANCES_IN: &str = "18:28:0.5";

/// The eye a capture images: `None` the synthetic pair's enrolled eye of `seed` (`wfiris capture`'s default), a
/// path an eye image file (`wfiris capture IMAGE`), or a 2-D numpy image; a real image's scale comes from its
/// segmented iris, taken as `iris_diameter_mm`. Returns the eye and its enrolment reference.
fn eye_source(
    py: Python<'_>,
    eye: Option<&Bound<'_, PyAny>>,
    recognizer: Option<&PyRecognizer>,
    iris_diameter_mm: f64,
    sources: u32,
    seed: u64,
) -> PyResult<(EyeSource, Scene)> {
    check_iris_diameter_mm(iris_diameter_mm).map_err(experiment_error)?;
    check_sources(sources).map_err(experiment_error)?;
    let segment = recognizer_pipeline(recognizer)?.config().segment.clone();
    match eye {
        None => {
            let (enrolled, _, reference) = py.detach(|| synthetic_pair(sources, seed));
            Ok((enrolled, reference))
        }
        Some(e) => {
            if let Ok(path) = e.extract::<PathBuf>() {
                py.detach(|| image_eye(&segment, &path, iris_diameter_mm))
                    .map_err(|e| match e {
                        wfiris_experiment::ExperimentError::EyeImage(
                            wfiris_iris::IrisError::Image(i),
                        ) => image_error(i),
                        other => experiment_error(other),
                    })
            } else {
                let img = grey_image(e)?;
                py.detach(|| eye_of_image(&segment, img, "eye", iris_diameter_mm))
                    .map_err(experiment_error)
            }
        }
    }
}

/// `Camera.capture`: raw frames of `eye` through `camera` at each distance, `trials` each, with the noise of the
/// sweep's seeds (the frames `wfiris capture` writes for the same eye, distances, trials and seed).
#[allow(clippy::too_many_arguments)]
pub(crate) fn capture<'py>(
    py: Python<'py>,
    camera: &Camera,
    eye: Option<&Bound<'py, PyAny>>,
    distances_in: Vec<f64>,
    trials: usize,
    seed: u64,
    iris_diameter_mm: f64,
    sources: u32,
    recognizer: Option<&PyRecognizer>,
) -> PyResult<Vec<Bound<'py, PyArray3<f32>>>> {
    let distances = distances_mm("distances_in", &distances_in)?;
    for &d in &distances {
        camera.check_distance(d).map_err(optics_error)?;
    }
    // One array per distance: a distance given twice would be one series written twice.
    for (i, d) in distances.iter().enumerate() {
        if distances[..i].contains(d) {
            return Err(value_error(format!(
                "distances_in: {} in is given twice",
                d / MM_PER_IN
            )));
        }
    }
    let settings = settings_mm(distances, None, trials, "none", seed)?;
    settings.validate(1, 1, 0).map_err(experiment_error)?;
    let pipeline = recognizer_pipeline(recognizer)?;
    let (eye, _) = eye_source(py, eye, recognizer, iris_diameter_mm, sources, seed)?;
    // frames[distance][trial], filled as the series makes them (in parallel over distances).
    let frames: Mutex<Vec<Vec<Option<GreyImage>>>> =
        Mutex::new(vec![vec![None; trials]; settings.distances_mm.len()]);
    let each = |r: &CaptureRecord, img: GreyImage| {
        let i = settings
            .distances_mm
            .iter()
            .position(|&d| Some(d) == r.distance_mm)
            .expect("a distance of the series");
        frames.lock().expect("the frames")[i][r.trial] = Some(img);
        Ok(())
    };
    py.detach(|| {
        capture_series(
            &pipeline,
            std::slice::from_ref(camera),
            &settings,
            &[(Role::Enrolled, &eye)],
            &each,
            &|_| {},
        )
    })
    .map_err(experiment_error)?;
    frames
        .into_inner()
        .expect("the frames")
        .into_iter()
        .map(|at| {
            stack(
                py,
                at.into_iter()
                    .map(|f| f.expect("every frame made"))
                    .collect(),
            )
        })
        .collect()
}

/// Frames of one size as a (frames × height × width) float32 array.
fn stack(py: Python<'_>, frames: Vec<GreyImage>) -> PyResult<Bound<'_, PyArray3<f32>>> {
    let (h, w) = frames.first().map_or((0, 0), |f| (f.height(), f.width()));
    let mut data = Vec::with_capacity(frames.len() * h * w);
    for f in &frames {
        data.extend_from_slice(f.data());
    }
    Array3::from_shape_vec((frames.len(), h, w), data)
        .map(|a| a.into_pyarray(py))
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The enrolment frame of an eye (`wfiris capture --enrolment`): `traditional` at best focus with the noise of
/// `seed`, as a raw frame of its sensor (DN / (2^bits − 1), pedestal on).
#[pyfunction]
#[pyo3(signature = (eye = None, *, seed = 2005, iris_diameter_mm = 11.0, sources = 3, recognizer = None))]
pub(crate) fn enrolment_capture<'py>(
    py: Python<'py>,
    eye: Option<&Bound<'py, PyAny>>,
    seed: u64,
    iris_diameter_mm: f64,
    sources: u32,
    recognizer: Option<PyRef<'_, PyRecognizer>>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let (_, reference) = eye_source(
        py,
        eye,
        recognizer.as_deref(),
        iris_diameter_mm,
        sources,
        seed,
    )?;
    let settings = Settings {
        seed,
        ..Settings::paper()
    };
    let frame = py
        .detach(|| wfiris_experiment::enrolment_capture(&reference, &settings))
        .map_err(experiment_error)?;
    grey_array(py, &frame)
}

/// A camera's frame decoder (`wfiris decode`): reads raw frames as the camera's sensor gives them (size, ADC bits,
/// black level) and decodes them with the simulation's filters — one filter (`single`), the bank's filter for the
/// distance estimated from the iris diameter or given (`bank3`), or the filter designed for a known distance
/// (`oracle`). A plain lens is never decoded.
#[pyclass(module = "wfiris._wfiris", name = "Decoder", frozen)]
pub(crate) struct PyDecoder {
    inner: FrameDecoder,
}

/// What `Decoder.decode` returns besides the image.
#[derive(Serialize)]
struct DecodedOut {
    filter: Option<usize>,
    distance_estimate_in: Option<f64>,
}

fn decode_error(e: DecodeError) -> PyErr {
    match e {
        // A frame file that cannot be opened is an OSError (as `read_image`'s), one that is not the camera's frame
        // a ValueError.
        DecodeError::Io { path, reason } => {
            image_error(wfiris_image::ImageError::File { path, reason })
        }
        other => value_error(other),
    }
}

#[pymethods]
impl PyDecoder {
    /// The decoder of `camera`'s frames. `mode`: none, single, bank3 or oracle; `design_distances_in`: the distances
    /// the filters are designed over (the simulation's default 18–28 in by 0.5); `distance_in`: a known object
    /// distance (a rangefinder's), which picks the filter (oracle needs it); `iris_diameter_mm`: the iris diameter
    /// the estimate from the frame assumes; `adc_bits` / `black_level_dn`: the frames' ADC if not the camera file's.
    #[new]
    #[pyo3(signature = (camera, mode = "bank3", *, design_distances_in = None, distance_in = None, iris_diameter_mm = 11.0, adc_bits = None, black_level_dn = None, recognizer = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        camera: &PyCamera,
        mode: &str,
        design_distances_in: Option<Vec<f64>>,
        distance_in: Option<f64>,
        iris_diameter_mm: f64,
        adc_bits: Option<u32>,
        black_level_dn: Option<u32>,
        recognizer: Option<PyRef<'_, PyRecognizer>>,
    ) -> PyResult<Self> {
        let camera = &camera.inner;
        let mode = DecodeMode::parse(mode).ok_or_else(|| {
            value_error(format!(
                "mode: unknown mode '{mode}' (none, single, bank3, oracle)"
            ))
        })?;
        check_iris_diameter_mm(iris_diameter_mm).map_err(experiment_error)?;
        let design_distances_mm = match design_distances_in {
            Some(d) => distances_mm("design_distances_in", &d)?,
            None => wfiris_optics::range::parse_distances_mm(
                "design_distances_in",
                DEFAULT_DESIGN_DISTANCES_IN,
                wfiris_optics::units::LengthUnit::Inch,
            )
            .map_err(optics_error)?,
        };
        let known_distance_mm = match distance_in {
            Some(d) => Some(distances_mm("distance_in", &[d])?[0]),
            None => None,
        };
        let detector = FrameSettings::detector_of(camera, adc_bits, black_level_dn)
            .map_err(|e| value_error(format!("adc_bits/black_level_dn: {e}")))?;
        let settings = FrameSettings {
            mode,
            design_distances_mm,
            known_distance_mm,
            assumed_iris_diameter_mm: iris_diameter_mm,
            detector,
            filter: FilterDesign::default(),
        };
        let segment = recognizer_pipeline(recognizer.as_deref())?
            .config()
            .segment
            .clone();
        let inner = py
            .detach(|| FrameDecoder::new(camera, &settings, &segment))
            .map_err(decode_error)?;
        Ok(Self { inner })
    }

    /// The decoding mode in use (`bank3` and `single` become `none` for a plain lens).
    #[getter]
    fn mode(&self) -> &'static str {
        self.inner.decoder().mode().as_str()
    }

    /// The number of decoding filters.
    #[getter]
    fn filters(&self) -> usize {
        self.inner.decoder().filters().len()
    }

    /// The filter a frame at `distance_in` goes through when its distance is known (`None` without filters).
    fn filter_for(&self, distance_in: f64) -> PyResult<Option<usize>> {
        let d = distances_mm("distance_in", &[distance_in])?[0];
        Ok(self.inner.decoder().filter_index_for(d))
    }

    /// Decodes a raw frame (a 2-D array as a frame file holds it: float DN / (2^bits − 1) as `Camera.capture`
    /// returns, or uint16 / uint8 full range as a 16- or 8-bit PNG frame); a frame larger than the sensor raises
    /// ValueError. Returns a dict: `image` (float32, the decoded frame), `filter` (its index, or None) and
    /// `distance_estimate_in` (the distance the filter was chosen for, or None).
    fn decode<'py>(
        &self,
        py: Python<'py>,
        frame: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let img = grey_image(frame)?;
        let decoded = py
            .detach(|| self.inner.decode_image(img))
            .map_err(decode_error)?;
        self.out(py, decoded)
    }

    /// `decode` of a frame file (PNG or another image format; 8 or 16 bit), checked as `wfiris decode` checks it.
    fn decode_file<'py>(&self, py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
        let decoded = py
            .detach(|| self.inner.decode_file(&path))
            .map_err(decode_error)?;
        self.out(py, decoded)
    }

    fn __repr__(&self) -> String {
        format!(
            "Decoder('{}', mode='{}', filters={})",
            self.inner.camera_name(),
            self.mode(),
            self.filters()
        )
    }
}

impl PyDecoder {
    fn out<'py>(
        &self,
        py: Python<'py>,
        decoded: wfiris_decode::Decoded,
    ) -> PyResult<Bound<'py, PyAny>> {
        let meta = DecodedOut {
            filter: match decoded.filter {
                FilterChoice::Raw => None,
                FilterChoice::Filter(i) => Some(i),
            },
            distance_estimate_in: decoded.distance_mm.map(|d| d / MM_PER_IN),
        };
        let out = to_python(py, &meta)?;
        out.set_item("image", grey_array(py, &decoded.image)?)?;
        Ok(out)
    }
}
