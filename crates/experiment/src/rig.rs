//! A camera set up for the experiment: its capture engine and decoder ([`Rig`]), at one distance
//! ([`AtDistance`]); the enrolment capture ([`enroll`]) and the score of a probe against it.

use std::sync::Arc;

use wfiris_capture::{
    blur, blur_all, capture_engine, capture_engine_over, Detector, Exposure, Scene,
};
use wfiris_decode::{DecodeMode, Decoder, FilterChoice, IrisDiameter, KnownDistance};
use wfiris_image::frame::subtract_black_level;
use wfiris_image::GreyImage;
use wfiris_iris::{iso_quality, IrisCode, IsoQuality, Pipeline, Probe};
use wfiris_optics::{Camera, Psf, PsfEngine};

use crate::error::ExperimentError;
use crate::eyes::EyeSource;
use crate::settings::Settings;

/// The enrolment capture of `reference`: best focus through `traditional`, with the noise of the settings' seed;
/// the raw frame (its ADC's pedestal on, as a frame file holds it).
pub fn enrolment_capture(
    reference: &Scene,
    settings: &Settings,
) -> Result<GreyImage, ExperimentError> {
    enrolment_capture_seeded(reference, settings, settings.seed)
}

/// Most enrolment captures per eye.
pub const MAX_ENROL_CAPTURES: usize = 16;

/// The noise seed of enrolment capture `k` (from 0): capture 0 has the settings' seed ([`enrolment_capture`]), the
/// others their own.
pub fn enrolment_seed(seed: u64, k: usize) -> u64 {
    if k == 0 {
        seed
    } else {
        seed ^ (k as u64).wrapping_mul(0xA24B_AED4_963E_E407)
    }
}

/// [`enrolment_capture`] with the noise of `seed`.
fn enrolment_capture_seeded(
    reference: &Scene,
    settings: &Settings,
    seed: u64,
) -> Result<GreyImage, ExperimentError> {
    let camera = Camera::preset("traditional")?;
    let det = settings.detector.for_camera(&camera);
    let engine = capture_engine(&camera, &det)?;
    let d = camera.focus_distance_mm();
    let psf = engine.psf_checked(&camera.pupil_phase(d)?)?;
    let clean = blur(&camera, &psf, reference, d, &det)?;
    Ok(det.expose(&clean, &Exposure::of(&camera, d), seed))
}

/// A raw frame of `det` as recognition reads it: the pedestal taken off ([`subtract_black_level`], as a frame file
/// is read).
fn as_read(raw: GreyImage, det: &Detector) -> GreyImage {
    subtract_black_level(raw, det.adc_bits, det.black_level_dn)
}

/// The noise seed of capture `trial` (from 0) of eye stream `stream` (0 the enrolled eye, 1 the impostor, or the
/// eye's index in a population) at `distance_mm`: every capture of a run has its own.
pub fn trial_seed(seed: u64, distance_mm: f64, stream: usize, trial: usize) -> u64 {
    seed ^ ((distance_mm * 1e3) as u64).wrapping_mul(0x9E37_79B9)
        ^ ((stream * 1000 + trial + 1) as u64) << 32
}

/// The enrolled code: a best-focus, noisy capture of the eye's first source image through `traditional`.
pub fn enroll(
    pipeline: &Pipeline,
    eye: &EyeSource,
    settings: &Settings,
) -> Result<IrisCode, ExperimentError> {
    let traditional = Camera::preset("traditional")?;
    let img = as_read(
        enrolment_capture(&eye.scenes[0], settings)?,
        &settings.detector.for_camera(&traditional),
    );
    pipeline
        .encode(&img)
        .map(|e| e.code)
        .map_err(|source| ExperimentError::Enrolment {
            eye: eye.name.clone(),
            source,
        })
}

/// An eye's enrolment of `captures` templates (1..=[`MAX_ENROL_CAPTURES`]): best-focus, noisy captures through
/// `traditional` of its enrolment references in turn (capture k of reference k mod their number, with the noise of
/// [`enrolment_seed`]), each encoded. Capture 0 is the single-capture enrolment ([`enroll`]'s).
pub fn enroll_captures(
    pipeline: &Pipeline,
    name: &str,
    references: &[Scene],
    captures: usize,
    settings: &Settings,
) -> Result<Vec<IrisCode>, ExperimentError> {
    check_enrol_captures(captures)?;
    if references.is_empty() {
        return Err(ExperimentError::Invalid {
            field: "enrolment",
            reason: format!("eye {name} has no enrolment reference"),
        });
    }
    let traditional = Camera::preset("traditional")?;
    let det = settings.detector.for_camera(&traditional);
    (0..captures)
        .map(|k| {
            let raw = enrolment_capture_seeded(
                &references[k % references.len()],
                settings,
                enrolment_seed(settings.seed, k),
            )?;
            pipeline
                .encode(&as_read(raw, &det))
                .map(|e| e.code)
                .map_err(|source| ExperimentError::Enrolment {
                    eye: name.to_string(),
                    source,
                })
        })
        .collect()
}

/// Checks a number of enrolment captures per eye.
pub fn check_enrol_captures(captures: usize) -> Result<(), ExperimentError> {
    if (1..=MAX_ENROL_CAPTURES).contains(&captures) {
        Ok(())
    } else {
        Err(ExperimentError::Invalid {
            field: "enrol_captures",
            reason: format!("must be in 1..={MAX_ENROL_CAPTURES}, got {captures}"),
        })
    }
}

/// A camera ready to capture: its detector (the settings', with the camera's ADC), its capture PSF engine and its
/// [`Decoder`] (the settings' mode; none for a plain lens).
pub struct Rig<'a> {
    pub camera: &'a Camera,
    pub settings: &'a Settings,
    pub detector: Detector,
    pipeline: &'a Pipeline,
    engine: PsfEngine,
    decoder: Decoder,
}

/// What a [`Rig`] builds for one camera and settings — the detector, the capture PSF engine (sized over the swept
/// distances) and the decoder (designed over [`Settings::filter_distances_mm`] with an engine sized over them) — apart from the rig, so that a sweep run in parts builds
/// them once per camera and process ([`Rig::from_parts`]). Cheap to clone: the filters and plans are shared.
#[derive(Clone)]
pub struct RigParts {
    detector: Detector,
    engine: PsfEngine,
    decoder: Decoder,
}

impl RigParts {
    pub fn new(camera: &Camera, settings: &Settings) -> Result<Self, ExperimentError> {
        let detector = settings.detector.for_camera(camera);
        // Captures are made with an engine sampled for the swept distances, the filters designed with one sampled for
        // their own: the frames do not depend on the design range (as `wfiris capture`'s), nor the filters on the
        // sweep.
        let engine = capture_engine_over(camera, &detector, &settings.distances_mm)?;
        let filters = settings.filter_distances_mm();
        let design_engine = if settings.decode.for_camera(camera) == DecodeMode::None {
            engine.clone()
        } else {
            capture_engine_over(camera, &detector, filters)?
        };
        let decoder = Decoder::new(
            camera,
            &design_engine,
            settings.decode,
            filters,
            &detector,
            &settings.filter,
        )?;
        Ok(Self {
            detector,
            engine,
            decoder,
        })
    }
}

impl<'a> Rig<'a> {
    pub fn new(
        pipeline: &'a Pipeline,
        camera: &'a Camera,
        settings: &'a Settings,
    ) -> Result<Self, ExperimentError> {
        Ok(Self::from_parts(
            pipeline,
            camera,
            settings,
            RigParts::new(camera, settings)?,
        ))
    }

    /// The rig of `parts`, which must have been built ([`RigParts::new`]) for this camera and these settings.
    pub fn from_parts(
        pipeline: &'a Pipeline,
        camera: &'a Camera,
        settings: &'a Settings,
        parts: RigParts,
    ) -> Self {
        let RigParts {
            detector,
            engine,
            decoder,
        } = parts;
        Self {
            camera,
            settings,
            detector,
            pipeline,
            engine,
            decoder,
        }
    }

    /// The decoder in use (its mode is the one reported).
    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    /// A raw frame of this rig's detector as recognition reads it (the pedestal off).
    pub fn as_read(&self, raw: GreyImage) -> GreyImage {
        as_read(raw, &self.detector)
    }

    /// The PSF engine captures are made with (PSFs sampled at the pitch over the detector's sub-pixels).
    pub fn engine(&self) -> &PsfEngine {
        &self.engine
    }

    /// The camera set up at one object distance: its PSF.
    pub fn at(&self, distance_mm: f64) -> Result<AtDistance<'_>, ExperimentError> {
        let psf = self
            .engine
            .psf_checked(&self.camera.pupil_phase(distance_mm)?)?;
        Ok(AtDistance {
            rig: self,
            distance_mm,
            psf,
        })
    }

    /// The decoder for captures at `distance_mm` of an eye assumed to have `iris_diameter_mm`: for `bank3` the
    /// filter chosen by the distance estimated from the frame's iris diameter, for `oracle` the filter of the true
    /// distance (the oracle is told it).
    pub fn decoder_at(&self, distance_mm: f64, iris_diameter_mm: f64) -> Decoder {
        match self.decoder.mode() {
            DecodeMode::Oracle => self
                .decoder
                .with_estimator(Arc::new(KnownDistance::oracle(distance_mm))),
            DecodeMode::Bank3 => self.decoder.with_estimator(Arc::new(IrisDiameter::new(
                self.camera,
                self.pipeline.config().segment.clone(),
                iris_diameter_mm,
            ))),
            DecodeMode::None | DecodeMode::Single => self.decoder.clone(),
        }
    }

    /// One raw frame as read (its pedestal off) decoded by `decoder` (from [`Rig::decoder_at`]), encoded, and its
    /// ISO/IEC 29794-6 quality (of the decoded frame, as segmented for the code); `None` where segmentation or
    /// encoding failed.
    /// `distance_mm` is the frame's true distance: only to report whether a `bank3` decoder picked the filter of
    /// another range ([`Capture::wrong_filter`]).
    pub fn probe(
        &self,
        decoder: &Decoder,
        frame: GreyImage,
        distance_mm: f64,
    ) -> Result<Capture, ExperimentError> {
        let decoded = decoder.decode(frame)?;
        let wrong_filter = match (decoder.mode(), decoded.filter) {
            (DecodeMode::Bank3, FilterChoice::Filter(i)) => {
                decoder.filter_index_for(distance_mm) != Some(i)
            }
            _ => false,
        };
        Ok(match self.pipeline.encode(&decoded.image) {
            Ok(e) => Capture {
                quality: iso_quality(&decoded.image, &e.segmentation).ok(),
                code: Some(e.code),
                wrong_filter,
            },
            Err(_) => Capture {
                code: None,
                quality: None,
                wrong_filter,
            },
        })
    }

    /// The score of `probe` against an identity enrolled with several templates: the best over them (the gallery's
    /// fusion rule, `wfiris_gallery::matching::verify`); 0 for a failed capture.
    pub fn score_best(&self, probe: &Option<IrisCode>, templates: &[IrisCode]) -> f64 {
        let best = templates
            .iter()
            .map(|t| self.score(probe, t))
            .fold(f64::NEG_INFINITY, f64::max);
        if best.is_finite() {
            best
        } else {
            0.0
        }
    }

    /// The score of `probe` against `enrolled` (0 for a failed capture or too few common bits).
    pub fn score(&self, probe: &Option<IrisCode>, enrolled: &IrisCode) -> f64 {
        let m = &self.pipeline.config().matching;
        probe.as_ref().map_or(0.0, |code| {
            Probe::new(code, m.max_shift)
                .compare(enrolled, m)
                .map(|s| s.score)
                .unwrap_or(0.0)
        })
    }
}

/// One capture as the experiment scores it: its code and its frame's quality, `None` where it failed.
#[derive(Debug, Clone)]
pub struct Capture {
    pub code: Option<IrisCode>,
    pub quality: Option<IsoQuality>,
    /// A `bank3` decoder applied the filter of another range than the true distance's (its distance estimate,
    /// from the iris diameter it assumes, was wrong by enough to cross a range's boundary).
    pub wrong_filter: bool,
}

/// A [`Rig`] at one object distance.
pub struct AtDistance<'r> {
    rig: &'r Rig<'r>,
    pub distance_mm: f64,
    pub psf: Psf,
}

impl AtDistance<'_> {
    /// One raw capture of `scene` at this distance, with the noise of `seed`: magnified, blurred, integrated over
    /// the pixels, exposed (before decoding; the ADC's pedestal on, as a frame file holds it).
    pub fn capture(&self, scene: &Scene, seed: u64) -> Result<GreyImage, ExperimentError> {
        let (camera, det) = (self.rig.camera, &self.rig.detector);
        let clean = blur(camera, &self.psf, scene, self.distance_mm, det)?;
        Ok(det.expose(&clean, &Exposure::of(camera, self.distance_mm), seed))
    }

    /// The raw frame of the sweep's capture `trial` of `eye` as stream `stream` ([`trial_seed`]; its source image
    /// `trial mod sources`): the very frame [`AtDistance::probe_codes`] decodes and encodes.
    pub fn trial_capture(
        &self,
        eye: &EyeSource,
        stream: usize,
        trial: usize,
    ) -> Result<GreyImage, ExperimentError> {
        let seed = trial_seed(self.rig.settings.seed, self.distance_mm, stream, trial);
        self.capture(&eye.scenes[trial % eye.scenes.len()], seed)
    }

    /// The decoder of this rig for captures of `eye` ([`Rig::decoder_at`] this distance).
    pub fn decoder_for(&self, eye: &EyeSource) -> Decoder {
        self.rig.decoder_at(self.distance_mm, eye.iris_diameter_mm)
    }

    /// The `trials` captures of `eye` (new noise each, cycling through its source images), decoded, segmented
    /// afresh and encoded ([`Rig::probe`]). `stream` separates the noise of
    /// different eyes. `bank3` estimates each capture's distance from its iris diameter, assuming the eye's
    /// `iris_diameter_mm`; `oracle` is told the true distance.
    pub fn probe_codes(
        &self,
        eye: &EyeSource,
        stream: usize,
    ) -> Result<Vec<Capture>, ExperimentError> {
        let rig = self.rig;
        let (camera, settings, det) = (rig.camera, rig.settings, &rig.detector);
        let d = self.distance_mm;
        let decoder = self.decoder_for(eye);
        let clean = blur_all(camera, &self.psf, &eye.scenes, d, det)?;
        let light = Exposure::of(camera, d);
        let mut codes = Vec::with_capacity(settings.trials);
        for t in 0..settings.trials {
            let seed = trial_seed(settings.seed, d, stream, t);
            let raw = det.expose(&clean[t % clean.len()], &light, seed);
            codes.push(rig.probe(&decoder, as_read(raw, det), d)?);
        }
        Ok(codes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wfiris_decode::DecodingFilter;
    use wfiris_optics::units::MM_PER_IN;

    #[test]
    fn the_decoder_does_not_depend_on_how_far_the_sweep_reaches() {
        // Before the design range was the camera's, the bank's filters were designed over the swept distances: a
        // sweep of 12–40 in instead of 16–30 in took wfc-designed's FNMR at 26 in from 3.3 % to 31.7 % (30 synthetic
        // eyes). Now the filter serving 27 in (the ends filter) and the distance scout are the same whatever else is
        // swept; designed over the swept distances the ends filter moved by 69 % of its response.
        let camera = Camera::preset("wfc-designed").unwrap();
        let decoder = |sweep_in: &[f64]| {
            let settings =
                Settings::paper_with(sweep_in.iter().map(|v| v * MM_PER_IN).collect(), 1);
            RigParts::new(&camera, &settings).unwrap().decoder
        };
        let (near, wide) = (decoder(&[27.0]), decoder(&[12.0, 27.0, 40.0]));
        let freqs: Vec<f64> = (1..=45).map(|i| i as f64 * 0.01).collect();
        let worst = |a: &DecodingFilter, b: &DecodingFilter| {
            let (ra, rb) = (a.response_x(&freqs), b.response_x(&freqs));
            ra.iter()
                .zip(&rb)
                .map(|(x, y)| (x - y).norm() / x.norm().max(1e-3))
                .fold(0.0f64, f64::max)
        };
        let d = 27.0 * MM_PER_IN;
        let ends = worst(near.filter_for(d).unwrap(), wide.filter_for(d).unwrap());
        let scout = worst(near.scout().unwrap(), wide.scout().unwrap());
        assert!(
            ends < 0.1,
            "the ends filter moved by {ends} of its response"
        );
        assert!(scout < 0.1, "the scout moved by {scout} of its response");
    }
}
