//! Where a decoder's object distance comes from: a [`DistanceEstimator`] reads it off the frame (the iris
//! diameter, paper Fig. 17) or is told it ([`KnownDistance`]: a rangefinder on a device, the truth in a
//! simulation — an oracle, labelled as one).

use wfiris_image::GreyImage;
use wfiris_iris::{segment, SegmentConfig};
use wfiris_optics::Camera;

/// Object distance from the iris diameter measured in the image (paper Fig. 17): the magnification on the sensor
/// m = D_px·pitch / D_mm, and d = v / m, v the lens-to-sensor distance ([`Camera::magnification`]).
pub fn distance_from_iris_mm(camera: &Camera, iris_diameter_px: f64, iris_diameter_mm: f64) -> f64 {
    distance_at_size_mm(
        camera.sensor_distance_mm(),
        camera.sensor().pitch_um,
        iris_diameter_px,
        iris_diameter_mm,
    )
}

/// d = v / m with m = size_px·pitch / size_mm.
fn distance_at_size_mm(sensor_distance_mm: f64, pitch_um: f64, size_px: f64, size_mm: f64) -> f64 {
    let m = size_px * pitch_um * 1e-3 / size_mm;
    sensor_distance_mm / m
}

/// Estimates the object distance of a frame.
pub trait DistanceEstimator: Send + Sync {
    /// The distance in mm, or `None` when the frame does not tell. `frame` is the capture after the decoder's
    /// wide scout filter, when [`Self::reads_frame`]; the raw capture otherwise.
    fn estimate_mm(&self, frame: &GreyImage) -> Option<f64>;

    /// Whether the estimate looks at the frame (a decoder then decodes a first look with its scout filter).
    fn reads_frame(&self) -> bool {
        true
    }

    /// What the estimate assumes, for reports.
    fn describe(&self) -> String;
}

/// The paper's estimator: segment the frame, take the limbus diameter in pixels, and invert the magnification for
/// an iris of an assumed size.
#[derive(Debug, Clone)]
pub struct IrisDiameter {
    sensor_distance_mm: f64,
    pitch_um: f64,
    segment: SegmentConfig,
    assumed_iris_diameter_mm: f64,
}

impl IrisDiameter {
    /// For frames of `camera`, segmented with `segment`, assuming irises of `assumed_iris_diameter_mm`.
    pub fn new(camera: &Camera, segment: SegmentConfig, assumed_iris_diameter_mm: f64) -> Self {
        Self {
            sensor_distance_mm: camera.sensor_distance_mm(),
            pitch_um: camera.sensor().pitch_um,
            segment,
            assumed_iris_diameter_mm,
        }
    }
}

impl DistanceEstimator for IrisDiameter {
    fn estimate_mm(&self, frame: &GreyImage) -> Option<f64> {
        segment(frame, &self.segment).ok().map(|s| {
            distance_at_size_mm(
                self.sensor_distance_mm,
                self.pitch_um,
                2.0 * s.limbus.r as f64,
                self.assumed_iris_diameter_mm,
            )
        })
    }

    fn describe(&self) -> String {
        format!(
            "iris diameter (assumed {} mm)",
            self.assumed_iris_diameter_mm
        )
    }
}

/// The paper's estimator for a whole frame (a face, not an eye-sized image): find the eyes
/// ([`wfiris_iris::locate::locate_eyes`]), take the strongest one's limbus diameter, and invert the magnification for
/// an iris of an assumed size. `None` where no eye is found.
#[derive(Debug, Clone)]
pub struct LocatedIris {
    sensor_distance_mm: f64,
    pitch_um: f64,
    locate: wfiris_iris::locate::LocateConfig,
    assumed_iris_diameter_mm: f64,
}

impl LocatedIris {
    /// For frames of `camera`, searched with `locate`, assuming irises of `assumed_iris_diameter_mm`.
    pub fn new(
        camera: &Camera,
        locate: wfiris_iris::locate::LocateConfig,
        assumed_iris_diameter_mm: f64,
    ) -> Self {
        Self {
            sensor_distance_mm: camera.sensor_distance_mm(),
            pitch_um: camera.sensor().pitch_um,
            locate,
            assumed_iris_diameter_mm,
        }
    }
}

impl DistanceEstimator for LocatedIris {
    fn estimate_mm(&self, frame: &GreyImage) -> Option<f64> {
        let found = wfiris_iris::locate::locate_eyes(frame, &self.locate).ok()?;
        let strongest = found.iter().max_by(|a, b| a.votes.total_cmp(&b.votes))?;
        Some(distance_at_size_mm(
            self.sensor_distance_mm,
            self.pitch_um,
            2.0 * strongest.limbus.r as f64,
            self.assumed_iris_diameter_mm,
        ))
    }

    fn describe(&self) -> String {
        format!(
            "iris diameter of the strongest eye in the frame (assumed {} mm)",
            self.assumed_iris_diameter_mm
        )
    }
}

/// A distance known without looking at the frame: a rangefinder's reading, or — in a simulation — the truth (an
/// oracle: say so in what is reported).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownDistance {
    pub distance_mm: f64,
    /// True when the distance is the simulation's ground truth.
    pub oracle: bool,
}

impl KnownDistance {
    /// The simulation's true distance.
    pub fn oracle(distance_mm: f64) -> Self {
        Self {
            distance_mm,
            oracle: true,
        }
    }
}

impl DistanceEstimator for KnownDistance {
    fn estimate_mm(&self, _frame: &GreyImage) -> Option<f64> {
        Some(self.distance_mm)
    }

    fn reads_frame(&self) -> bool {
        false
    }

    fn describe(&self) -> String {
        if self.oracle {
            format!("oracle: the true distance, {:.1} mm", self.distance_mm)
        } else {
            format!("given: {:.1} mm", self.distance_mm)
        }
    }
}
