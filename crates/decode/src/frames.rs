//! Real or saved frames of a camera: read as the camera's sensor gives them (bit depth, black level, size) and
//! decoded by the same [`Decoder`] the simulation uses.

use std::path::Path;
use std::sync::Arc;

use wfiris_capture::{capture_engine, Detector};
use wfiris_image::frame::{read_frame, subtract_black_level};
use wfiris_image::{Frame, GreyImage};
use wfiris_iris::SegmentConfig;
use wfiris_optics::Camera;

use crate::decoder::{Decoded, Decoder};
use crate::distance::{IrisDiameter, KnownDistance};
use crate::error::DecodeError;
use crate::filter::FilterDesign;
use crate::mode::DecodeMode;

/// How a camera's frames are read and decoded.
#[derive(Debug, Clone)]
pub struct FrameSettings {
    pub mode: DecodeMode,
    /// The distances the filters are designed over, mm (the simulation's range: the same filters).
    pub design_distances_mm: Vec<f64>,
    /// A known object distance (a rangefinder's), mm: picks the filter instead of an estimate from the frame.
    pub known_distance_mm: Option<f64>,
    /// The iris diameter the estimate from the frame assumes, mm.
    pub assumed_iris_diameter_mm: f64,
    /// The sensor's detector: its ADC's bit depth and black level are the frames' (and its noise goes into the
    /// filters' design).
    pub detector: Detector,
    pub filter: FilterDesign,
}

impl FrameSettings {
    /// The detector of `camera`'s frames: its sensor's ADC bits and black level unless given, and its full well and
    /// read noise (the filters' noise model); refused if the ADC and black level do not make a frame.
    pub fn detector_of(
        camera: &Camera,
        adc_bits: Option<u32>,
        black_level_dn: Option<u32>,
    ) -> Result<Detector, DecodeError> {
        let sensor = camera.sensor();
        let detector = Detector {
            adc_bits: adc_bits.unwrap_or(sensor.adc_bits),
            black_level_dn: black_level_dn.unwrap_or(sensor.black_level_dn),
            ..Detector::default().for_camera(camera)
        };
        detector
            .validate()
            .map_err(|e| DecodeError::Frame(e.to_string()))?;
        Ok(detector)
    }
}

/// How a camera's sensor writes its frames: the frames' size, bit depth and black level are checked and taken
/// off as they are read.
#[derive(Debug, Clone)]
pub struct FrameReader {
    /// The sensor's name and size, px: larger frames are refused.
    sensor: Option<(String, u32, u32)>,
    adc_bits: u32,
    black_level_dn: u32,
}

impl FrameReader {
    /// The reader of `camera`'s frames from a `adc_bits` ADC with black at `black_level_dn`.
    pub fn new(camera: &Camera, adc_bits: u32, black_level_dn: u32) -> Result<Self, DecodeError> {
        let s = camera.sensor();
        Ok(Self {
            sensor: Some((camera.name().to_string(), s.width_px, s.height_px)),
            ..Self::any_sensor(adc_bits, black_level_dn)?
        })
    }

    /// The reader of frames of any size from a `adc_bits` ADC with black at `black_level_dn`.
    fn any_sensor(adc_bits: u32, black_level_dn: u32) -> Result<Self, DecodeError> {
        if !(1..=16).contains(&adc_bits) {
            return Err(DecodeError::Frame(format!(
                "an ADC of {adc_bits} bits: frames hold 1 to 16"
            )));
        }
        let levels = (1u32 << adc_bits) - 1;
        if black_level_dn >= levels {
            return Err(DecodeError::Frame(format!(
                "black level {black_level_dn} DN is not below the {adc_bits}-bit ADC's white ({levels})"
            )));
        }
        Ok(Self {
            sensor: None,
            adc_bits,
            black_level_dn,
        })
    }

    /// A frame file held in memory, checked against the camera: a frame that declares another bit depth, whose
    /// values do not fit the ADC, or larger than the sensor is refused; the black level is taken off.
    pub fn read(&self, bytes: &[u8]) -> Result<Frame, DecodeError> {
        let mut frame = read_frame(bytes, Some(self.adc_bits))
            .map_err(|e| DecodeError::Frame(e.to_string()))?;
        self.check_size(&frame.image)?;
        frame.image = subtract_black_level(frame.image, frame.bits, self.black_level_dn);
        Ok(frame)
    }

    /// A frame already in memory as a frame file holds it (values DN / (2^bits − 1), the ADC's pedestal on, as
    /// [`wfiris_capture::Detector::expose`] makes it): refused if larger than the sensor; the black level is taken off.
    pub fn read_image(&self, image: GreyImage) -> Result<GreyImage, DecodeError> {
        self.check_size(&image)?;
        Ok(subtract_black_level(
            image,
            self.adc_bits,
            self.black_level_dn,
        ))
    }

    fn check_size(&self, image: &GreyImage) -> Result<(), DecodeError> {
        let (w, h) = (image.width(), image.height());
        match &self.sensor {
            Some((name, sw, sh)) if w > *sw as usize || h > *sh as usize => {
                Err(DecodeError::Frame(format!(
                    "a {w}×{h} px frame, larger than the {sw}×{sh} px sensor of {name}"
                )))
            }
            _ => Ok(()),
        }
    }

    /// Reads a frame file (bounded: [`wfiris_image::io::read_image_file`]); errors name the file.
    pub fn read_file(&self, path: &Path) -> Result<Frame, DecodeError> {
        let in_file = |e: DecodeError| DecodeError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let bytes = wfiris_image::io::read_image_file(path)
            .map_err(|e| in_file(DecodeError::Frame(e.to_string())))?;
        self.read(&bytes).map_err(in_file)
    }
}

/// A camera's frame reader and decoder.
#[derive(Debug, Clone)]
pub struct FrameDecoder {
    reader: FrameReader,
    decoder: Decoder,
}

impl FrameDecoder {
    /// The reader and decoder of `camera`'s frames; `segment` is the segmentation the distance estimate uses.
    pub fn new(
        camera: &Camera,
        settings: &FrameSettings,
        segment: &SegmentConfig,
    ) -> Result<Self, DecodeError> {
        let det = &settings.detector;
        let reader = FrameReader::new(camera, det.adc_bits, det.black_level_dn)?;
        let engine = capture_engine(camera, det).map_err(|e| DecodeError::Frame(e.to_string()))?;
        let mode = settings.mode.for_camera(camera);
        if mode == DecodeMode::Oracle && settings.known_distance_mm.is_none() {
            return Err(DecodeError::Frame(
                "decoding oracle needs the distance (a filter per known distance)".into(),
            ));
        }
        let distances = match (mode, settings.known_distance_mm) {
            // One filter, designed for the distance given, as the simulation's oracle has at each distance.
            (DecodeMode::Oracle, Some(d)) => vec![d],
            _ => settings.design_distances_mm.clone(),
        };
        let decoder = Decoder::new(camera, &engine, mode, &distances, det, &settings.filter)?;
        let decoder = match (mode, settings.known_distance_mm) {
            (DecodeMode::Bank3 | DecodeMode::Oracle, Some(d)) => {
                camera.check_distance(d)?;
                decoder.with_estimator(Arc::new(KnownDistance {
                    distance_mm: d,
                    oracle: false,
                }))
            }
            (DecodeMode::Bank3, None) => decoder.with_estimator(Arc::new(IrisDiameter::new(
                camera,
                segment.clone(),
                settings.assumed_iris_diameter_mm,
            ))),
            _ => decoder,
        };
        Ok(Self { reader, decoder })
    }

    /// The decoder (its mode, filters and estimator).
    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    /// The camera whose frames these are (its name).
    pub fn camera_name(&self) -> &str {
        self.reader.sensor.as_ref().map_or("", |(name, _, _)| name)
    }

    /// The frames' reader (size, bit depth, black level).
    pub fn reader(&self) -> &FrameReader {
        &self.reader
    }

    /// A frame file held in memory, read as [`FrameReader::read`].
    pub fn read(&self, bytes: &[u8]) -> Result<Frame, DecodeError> {
        self.reader.read(bytes)
    }

    /// Decodes a frame held in memory as a frame file holds it ([`FrameReader::read_image`]).
    pub fn decode_image(&self, frame: GreyImage) -> Result<Decoded, DecodeError> {
        self.decoder.decode(self.reader.read_image(frame)?)
    }

    /// Reads a frame file and decodes it; errors name the file.
    pub fn decode_file(&self, path: &Path) -> Result<Decoded, DecodeError> {
        let in_file = |e: DecodeError| DecodeError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let frame = self.reader.read_file(path)?;
        self.decoder.decode(frame.image).map_err(in_file)
    }
}
