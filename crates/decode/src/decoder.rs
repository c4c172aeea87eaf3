//! The [`Decoder`]: a camera's decoding, built once per camera and mode, applied to raw frames — simulated or real.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use rayon::prelude::*;
use serde::Serialize;
use wfiris_capture::Detector;
use wfiris_image::GreyImage;
use wfiris_optics::{Camera, PsfEngine};

use crate::bank::{group_distances, nearest_group, ranges_mm, FilterBank, BANK3_RANGES_IN};
use crate::distance::DistanceEstimator;
use crate::error::DecodeError;
use crate::filter::{design, design_at, DecodingFilter, FilterDesign, PlannedFilter};
use crate::mode::DecodeMode;
use crate::reflection::ReflectionModel;

/// Which filter of a decoder a frame went through.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FilterChoice {
    /// The frame was not filtered.
    Raw,
    /// Filter `i` of the decoder's [`Decoder::filters`].
    Filter(usize),
}

/// A decoded frame and how it was decoded.
#[derive(Debug, Clone)]
pub struct Decoded {
    pub image: GreyImage,
    pub filter: FilterChoice,
    /// The object distance the filter was chosen for, mm: the estimate, or `None` when the mode needs none or the
    /// estimator could not tell (the filter for the focus distance is used then).
    pub distance_mm: Option<f64>,
}

/// How a distance picks a filter.
#[derive(Debug, Clone)]
enum Selection {
    None,
    Single,
    /// A bank: filter i serves `ranges_mm[i]`.
    Bank(Vec<Vec<(f64, f64)>>),
    /// One filter per distance, mm.
    PerDistance(Vec<f64>),
}

#[derive(Debug)]
struct Filters {
    list: Vec<DecodingFilter>,
    selection: Selection,
    /// A wide filter that decodes a first look, for estimators that read the frame.
    scout: Option<DecodingFilter>,
}

/// Most memory the plans of filters for image sizes seen may hold, bytes (then they are dropped and re-planned).
pub const PLAN_CACHE_BYTES: usize = 256 << 20;

/// (filter, width, height): the scout is filter `usize::MAX`.
type PlanKey = (usize, usize, usize);

/// Filters planned for image sizes, and the bytes their spectra hold.
#[derive(Default)]
struct PlanCache {
    plans: Mutex<(HashMap<PlanKey, Arc<PlannedFilter>>, usize)>,
}

impl PlanCache {
    fn get(&self, id: usize, filter: &DecodingFilter, w: usize, h: usize) -> Arc<PlannedFilter> {
        let key = (id, w, h);
        if let Some(p) = self.plans.lock().expect("not poisoned").0.get(&key) {
            return Arc::clone(p);
        }
        // Planned outside the lock: two threads may plan the same size once each, never wait on each other.
        let plan = Arc::new(filter.plan(w, h));
        let mut guard = self.plans.lock().expect("not poisoned");
        let (map, bytes) = &mut *guard;
        if *bytes + plan.spectrum_bytes() > PLAN_CACHE_BYTES {
            map.clear();
            *bytes = 0;
        }
        if map.insert(key, Arc::clone(&plan)).is_none() {
            *bytes += plan.spectrum_bytes();
        }
        plan
    }
}

const SCOUT: usize = usize::MAX;

/// A camera's decoding: its filters (none, one, the paper's bank of three, or one per distance), the scout filter
/// and a [`DistanceEstimator`] where the mode chooses by distance, and the plans of the filters for each image
/// size met. Built once per camera and mode; cheap to clone (the filters are shared), so that
/// [`Decoder::with_estimator`] can give each eye or distance its own estimate.
#[derive(Clone)]
pub struct Decoder {
    mode: DecodeMode,
    focus_distance_mm: f64,
    filters: Arc<Filters>,
    /// Takes the corneal reflection out of frames before they are filtered (`None`: left in).
    reflection: Option<Arc<ReflectionModel>>,
    estimator: Option<Arc<dyn DistanceEstimator>>,
    plans: Arc<PlanCache>,
}

impl std::fmt::Debug for Decoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Decoder")
            .field("mode", &self.mode)
            .field("filters", &self.filters.list.len())
            .field("estimator", &self.estimator.as_ref().map(|e| e.describe()))
            .finish()
    }
}

impl Decoder {
    /// The decoder of `camera` in `mode` ([`DecodeMode::for_camera`]: none for a plain lens), its filters designed
    /// from `engine`'s PSFs (sampled at the pitch over the detector's sub-pixels, as
    /// [`wfiris_capture::capture_engine`] plans) over `distances_mm`, the detector's noise and `design`.
    pub fn new(
        camera: &Camera,
        engine: &PsfEngine,
        mode: DecodeMode,
        distances_mm: &[f64],
        detector: &Detector,
        design_cfg: &FilterDesign,
    ) -> Result<Self, DecodeError> {
        let mode = mode.for_camera(camera);
        if mode != DecodeMode::None && distances_mm.is_empty() {
            return Err(DecodeError::NoDistances(mode));
        }
        for &d in distances_mm {
            camera.check_distance(d)?;
        }
        // Every filter's distances, designed in parallel: [bank or per-distance filters…, scout].
        let (groups, selection): (Vec<Vec<f64>>, Selection) = match mode {
            DecodeMode::None => (Vec::new(), Selection::None),
            DecodeMode::Single => (vec![distances_mm.to_vec()], Selection::Single),
            DecodeMode::Bank3 => {
                let ranges = ranges_mm(&BANK3_RANGES_IN);
                (
                    group_distances(&ranges, distances_mm),
                    Selection::Bank(ranges),
                )
            }
            DecodeMode::Oracle => (
                distances_mm.iter().map(|&d| vec![d]).collect(),
                Selection::PerDistance(distances_mm.to_vec()),
            ),
        };
        let with_scout = mode == DecodeMode::Bank3;
        let jobs: Vec<&[f64]> = groups
            .iter()
            .map(|g| g.as_slice())
            .chain(with_scout.then_some(distances_mm))
            .collect();
        let mut list = jobs
            .par_iter()
            .map(|ds| design(camera, engine, ds, detector, design_cfg))
            .collect::<wfiris_optics::Result<Vec<_>>>()?;
        let scout = if with_scout { list.pop() } else { None };
        let reflection = (mode != DecodeMode::None && design_cfg.remove_reflection)
            .then(|| ReflectionModel::new(camera, engine, distances_mm, detector.subpixels))
            .transpose()?
            .map(Arc::new);
        Ok(Self {
            mode,
            focus_distance_mm: camera.focus_distance_mm(),
            reflection,
            filters: Arc::new(Filters {
                list,
                selection,
                scout,
            }),
            estimator: None,
            plans: Arc::default(),
        })
    }

    /// The same decoder with every filter (and the scout) designed again, over the same distances, from the PSFs of
    /// the object points imaged at `image_mm` from the sensor's centre ([`crate::filter::design_at`]): a decoding
    /// that depends on where in the frame the eye is. The reflection model and the estimator are shared (the
    /// reflection's PSFs stay the axis'); `detector` and `design_cfg` must be those the decoder was built with, and
    /// `engine` must sample the phase there without aliasing.
    pub fn at_field_point(
        &self,
        camera: &Camera,
        engine: &PsfEngine,
        image_mm: (f64, f64),
        detector: &Detector,
        design_cfg: &FilterDesign,
    ) -> Result<Self, DecodeError> {
        if self.mode == DecodeMode::None {
            return Ok(self.clone());
        }
        let jobs: Vec<&[f64]> = self
            .filters
            .list
            .iter()
            .chain(&self.filters.scout)
            .map(|f| f.distances_mm.as_slice())
            .collect();
        let mut list = jobs
            .par_iter()
            .map(|ds| design_at(camera, engine, ds, Some(image_mm), detector, design_cfg))
            .collect::<wfiris_optics::Result<Vec<_>>>()?;
        let scout = self.filters.scout.is_some().then(|| list.pop()).flatten();
        Ok(Self {
            filters: Arc::new(Filters {
                list,
                selection: self.filters.selection.clone(),
                scout,
            }),
            plans: Arc::default(),
            ..self.clone()
        })
    }

    /// The same decoder estimating distances with `estimator` (the filters and plans are shared).
    pub fn with_estimator(&self, estimator: Arc<dyn DistanceEstimator>) -> Self {
        Self {
            estimator: Some(estimator),
            ..self.clone()
        }
    }

    /// What the decoder does, in one line: its mode, its filters and how it chooses among them.
    pub fn describe(&self) -> String {
        let n = self.filters.list.len();
        match (self.mode, &self.estimator) {
            (DecodeMode::None, _) => "not decoded".into(),
            (DecodeMode::Single, _) => "single filter".into(),
            (mode, Some(e)) => format!("{mode} ({n} filters; distance: {})", e.describe()),
            (mode, None) => format!("{mode} ({n} filters; no distance estimate)"),
        }
    }

    /// The mode in force (a plain lens' decoder is [`DecodeMode::None`] whatever was asked).
    pub fn mode(&self) -> DecodeMode {
        self.mode
    }

    /// The filters a frame may go through ([`FilterChoice::Filter`] indexes them).
    pub fn filters(&self) -> &[DecodingFilter] {
        &self.filters.list
    }

    /// The wide filter that decodes a first look for the distance estimate (bank3 only).
    pub fn scout(&self) -> Option<&DecodingFilter> {
        self.filters.scout.as_ref()
    }

    /// The filter the decoder uses at `distance_mm` (none for [`DecodeMode::None`]).
    pub fn filter_for(&self, distance_mm: f64) -> Option<&DecodingFilter> {
        self.index_for(distance_mm).map(|i| &self.filters.list[i])
    }

    /// The bank3 filters with their ranges, mm, for figures of the decoded transfer function.
    pub fn bank(&self) -> Option<FilterBank> {
        match &self.filters.selection {
            Selection::Bank(ranges) => Some(FilterBank {
                ranges_mm: ranges.clone(),
                filters: self.filters.list.clone(),
            }),
            _ => None,
        }
    }

    /// The index of the filter this decoder applies to a frame at `distance_mm` (its [`FilterChoice::Filter`]):
    /// with the true distance, the filter an exact estimate would pick; `None` for a decoder without filters.
    pub fn filter_index_for(&self, distance_mm: f64) -> Option<usize> {
        self.index_for(distance_mm)
    }

    fn index_for(&self, distance_mm: f64) -> Option<usize> {
        match &self.filters.selection {
            Selection::None => None,
            Selection::Single => Some(0),
            Selection::Bank(ranges) => Some(nearest_group(ranges, distance_mm)),
            Selection::PerDistance(ds) => (0..ds.len()).min_by(|&a, &b| {
                (ds[a] - distance_mm)
                    .abs()
                    .total_cmp(&(ds[b] - distance_mm).abs())
            }),
        }
    }

    fn apply(&self, id: usize, filter: &DecodingFilter, img: &GreyImage) -> GreyImage {
        self.plans
            .get(id, filter, img.width(), img.height())
            .apply(img)
    }

    /// Decodes a raw frame: [`DecodeMode::None`] returns it as it is; `single` applies its filter; `bank3` and
    /// `oracle` ask the estimator for the distance (bank3's estimators read a first look through the scout filter)
    /// and apply the filter for it — the focus distance's when the estimator cannot tell.
    pub fn decode(&self, raw: GreyImage) -> Result<Decoded, DecodeError> {
        let raw = match (&self.reflection, self.mode) {
            (Some(model), mode) if mode != DecodeMode::None => model.remove(&raw).unwrap_or(raw),
            _ => raw,
        };
        let (index, distance_mm) = match self.mode {
            DecodeMode::None => {
                return Ok(Decoded {
                    image: raw,
                    filter: FilterChoice::Raw,
                    distance_mm: None,
                })
            }
            DecodeMode::Single => (0, None),
            DecodeMode::Bank3 | DecodeMode::Oracle => {
                let estimator = self
                    .estimator
                    .as_ref()
                    .ok_or(DecodeError::NoEstimator(self.mode))?;
                let estimate = if estimator.reads_frame() {
                    let scout = self
                        .filters
                        .scout
                        .as_ref()
                        .ok_or(DecodeError::NeedsKnownDistance(self.mode))?;
                    estimator.estimate_mm(&self.apply(SCOUT, scout, &raw))
                } else {
                    estimator.estimate_mm(&raw)
                };
                let d = estimate.unwrap_or(self.focus_distance_mm);
                (self.index_for(d).expect("filters by distance"), estimate)
            }
        };
        let image = self.apply(index, &self.filters.list[index], &raw);
        Ok(Decoded {
            image,
            filter: FilterChoice::Filter(index),
            distance_mm,
        })
    }
}
