//! Camera files: the TOML description of a lens, its phase mask and its sensor, and the built-in presets.
//!
//! A [`CameraSpec`] is what the file says, strings and all; [`crate::Camera::from_spec`] validates it. Distances
//! are strings with a unit (`"50 mm"`, `"21.5 in"`, `"4.65 um"`); other quantities carry their unit in their name.

use serde::{Deserialize, Serialize};

use crate::error::{OpticsError, Result};

/// A camera file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    pub lens: LensSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mask: Option<MaskSpec>,
    pub sensor: SensorSpec,
    #[serde(default)]
    pub sampling: SamplingSpec,
    /// The light the camera images the eye by ([`IlluminationSpec::default`] when left out).
    #[serde(default)]
    pub illumination: IlluminationSpec,
}

/// The lens: a thin lens with a circular entrance pupil of diameter EFL/F#.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LensSpec {
    /// Effective focal length, a length with a unit.
    pub efl: String,
    /// F-number; the entrance pupil diameter is EFL / F#.
    pub f_number: f64,
    pub wavelength_nm: f64,
    /// Object distance the sensor is focused at, a length with a unit.
    pub focus_distance: String,
    #[serde(default, skip_serializing_if = "SphericalSpec::is_zero")]
    pub spherical: SphericalSpec,
    /// Aberrations off the axis; none (a lens corrected over the field) when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldSpec>,
}

/// The lens's aberrations off the axis: the Seidel sums of its equivalent thin lens with the stop where it is
/// (`model = "thin-lens"`): coma, astigmatism, field curvature and distortion growing with the field, on top of the
/// on-axis model (a singlet's, so the most a lens of this focal length and aperture could have uncorrected).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSpec {
    pub model: FieldModel,
    /// The stop's (and the mask's) distance in front of the lens, a length with a unit (0: the stop at the lens).
    #[serde(default = "zero_length")]
    pub stop_before: String,
    /// The thin lens's refractive index (its shape is the best form for an object at infinity).
    #[serde(default = "default_index")]
    pub index: f64,
    /// The lens's clear aperture, a diameter with a unit: off-axis beams it clips are vignetted. Left out: no
    /// vignetting (a lens large enough for every beam).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clear_aperture: Option<String>,
    /// `zernike-table`: the coefficients' convention, `standard` (Noll's order, unit RMS: a lens design program's
    /// "Zernike Standard") or `fringe` (University of Arizona order, unnormalised, up to term 37).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ordering: Option<ZernikeOrdering>,
    /// `zernike-table`: image heights of the table's field points (along +y, as lens design programs export them),
    /// lengths with a unit, ascending from 0 (the on-axis row, subtracted from every row: the table adds what
    /// changes over the field to the camera's own defocus and spherical model).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub field_heights: Vec<String>,
    /// `zernike-table`: object distances of the table, ascending (one distance, or none, for a single table).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distances: Vec<String>,
    /// `zernike-table`: one row of coefficients (waves at the working wavelength) per distance and field point,
    /// distance-major: row d·(field points) + f.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coefficients_waves: Vec<Vec<f64>>,
}

/// The convention of a Zernike table's coefficients.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ZernikeOrdering {
    Standard,
    Fringe,
}

impl FieldSpec {
    /// The thin-lens model with the stop at the lens.
    pub fn thin_lens() -> Self {
        Self {
            model: FieldModel::ThinLens,
            stop_before: zero_length(),
            index: default_index(),
            clear_aperture: None,
            ordering: None,
            field_heights: Vec::new(),
            distances: Vec::new(),
            coefficients_waves: Vec::new(),
        }
    }
}

fn zero_length() -> String {
    "0 mm".into()
}

fn default_index() -> f64 {
    crate::seidel::THIN_LENS_INDEX
}

/// How the field aberrations are modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FieldModel {
    /// The thin lens's Seidel sums ([`crate::seidel::ThinLens`]).
    ThinLens,
    /// A lens design's wavefront over the field and distance, as Zernike coefficients per field point,
    /// interpolated (bilinear in distance and image height) and turned to each field point's azimuth.
    ZernikeTable,
}

/// Spherical aberration W040·ρ⁴: constant, or piecewise linear in object distance (clamped at the ends).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphericalSpec {
    /// A constant W040, waves (or leave it out and give the table).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub w040_waves: f64,
    /// Object distances of the table, lengths with a unit; empty for a constant W040.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub distances: Vec<String>,
    /// W040 in waves at each of `distances`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub w040_waves_at: Vec<f64>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl SphericalSpec {
    fn is_zero(&self) -> bool {
        self.w040_waves == 0.0 && self.distances.is_empty() && self.w040_waves_at.is_empty()
    }
}

/// The family of a phase mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaskKind {
    /// `"separable-polynomial"`: f(x) + f(y), x, y normalised to the pupil radius (the paper's family, Sec. 5.B).
    SeparablePolynomial,
    /// `"zernike"`: Σ c_j Z_j, Noll ordering and normalisation (unit RMS).
    Zernike,
}

impl MaskKind {
    pub fn as_str(self) -> &'static str {
        match self {
            MaskKind::SeparablePolynomial => "separable-polynomial",
            MaskKind::Zernike => "zernike",
        }
    }
}

impl std::fmt::Display for MaskKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// What a mask's coefficients measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MaskUnit {
    /// `"waves"`: phase, at the reference wavelength.
    Waves,
    /// `"sag-um"`: surface sag of the mask's material, µm.
    SagUm,
}

/// A phase mask in the pupil.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskSpec {
    pub kind: MaskKind,
    /// Separable: ascending, `coefficients[k]` multiplies x^k. Zernike: `coefficients[i]` multiplies Z_{i+1} (Noll).
    pub coefficients: Vec<f64>,
    /// `waves` (phase, at `reference_wavelength_nm`) or `sag-um` (surface sag of `material`, µm).
    pub unit: MaskUnit,
    /// Wavelength the phase coefficients are given at (unit = "waves"); defaults to the lens wavelength.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_wavelength_nm: Option<f64>,
    #[serde(default = "default_material")]
    pub material: String,
    /// The mask's offset from the pupil's centre, two lengths with a unit (x, y); none when centred.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub decenter: Vec<String>,
}

fn default_material() -> String {
    "PMMA".to_string()
}

/// The detector.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorSpec {
    pub width_px: u32,
    pub height_px: u32,
    /// Pixel pitch, a length with a unit (square pixels).
    pub pitch: String,
    /// Fraction of the pixel area that collects light, in (0, 1]; the active area is a centred square.
    #[serde(default = "one")]
    pub fill_factor: f64,
    /// The ADC's bits: the depth of the camera's frames (and of its simulated captures). Default 10, the paper's
    /// 10-bit CCD (domain notes, "sensor").
    #[serde(default = "default_adc_bits")]
    pub adc_bits: u32,
    /// The DN of black in the camera's frames (the ADC's pedestal): frames are read with it taken off, and the
    /// simulated captures add it. Default 0.
    #[serde(default)]
    pub black_level_dn: u32,
    /// Full-well capacity, e⁻: a pixel saturates there, and the ADC's full scale is set to it (a fixed gain).
    #[serde(default = "default_full_well_e")]
    pub full_well_e: f64,
    /// Read noise, e⁻ RMS.
    #[serde(default = "default_read_noise_e")]
    pub read_noise_e: f64,
    /// Dark current, e⁻ per second per pixel.
    #[serde(default = "default_dark_current_e_per_s")]
    pub dark_current_e_per_s: f64,
    /// Quantum efficiency at the lens' wavelength, electrons per photon, in (0, 1].
    #[serde(default = "default_quantum_efficiency")]
    pub quantum_efficiency: f64,
    /// Electrons at the ADC's full scale (a fixed gain); left out, the gain is automatic, set per frame: full scale
    /// is what a scene value of 1 gives in that capture, up to the full well.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adc_full_scale_e: Option<f64>,
}

/// An ICX204AL-class interline CCD's full well, read noise, dark current and QE at 780 nm: estimates for a
/// front-illuminated 4.65 µm interline CCD of its generation, no datasheet figure at hand (docs/simulation.md,
/// "Light", says which figures are sourced and which are not).
pub const DEFAULT_FULL_WELL_E: f64 = 20_000.0;
pub const DEFAULT_READ_NOISE_E: f64 = 10.0;
pub const DEFAULT_DARK_CURRENT_E_PER_S: f64 = 10.0;
pub const DEFAULT_QUANTUM_EFFICIENCY: f64 = 0.18;

fn default_full_well_e() -> f64 {
    DEFAULT_FULL_WELL_E
}
fn default_read_noise_e() -> f64 {
    DEFAULT_READ_NOISE_E
}
fn default_dark_current_e_per_s() -> f64 {
    DEFAULT_DARK_CURRENT_E_PER_S
}
fn default_quantum_efficiency() -> f64 {
    DEFAULT_QUANTUM_EFFICIENCY
}

/// How the illuminator's irradiance at the eye changes with the eye's distance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Falloff {
    /// A source beside the lens: irradiance ∝ 1/d² (domain notes, "Illumination").
    InverseSquare,
    /// The same irradiance at every distance (a lit room, or an idealised rig).
    None,
}

/// The scene's light (`[illumination]`): an NIR illuminator beside the lens, the exposure, and what a scene value
/// of 1 reflects. Every preset has the same one, so every camera sees the same scene under the same light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IlluminationSpec {
    /// Irradiance at the eye, mW/cm², when the eye is at `reference_distance`.
    #[serde(default = "default_irradiance")]
    pub irradiance_mw_per_cm2: f64,
    /// The distance `irradiance_mw_per_cm2` is given at, a length with a unit.
    #[serde(default = "default_reference_distance")]
    pub reference_distance: String,
    #[serde(default = "default_falloff")]
    pub falloff: Falloff,
    /// Exposure (integration) time, ms.
    #[serde(default = "default_exposure_ms")]
    pub exposure_ms: f64,
    /// The NIR diffuse reflectance that a scene value of 1 stands for (a scene value v reflects v × this).
    #[serde(default = "default_white_reflectance")]
    pub white_reflectance: f64,
    /// The lens' transmission at its wavelength, in (0, 1].
    #[serde(default = "default_lens_transmission")]
    pub lens_transmission: f64,
    /// The cornea's specular reflectance at normal incidence, in [0, 1): the share of the illuminator it reflects as
    /// the corneal reflection (first Purkinje image); 0 draws no reflection.
    #[serde(default = "default_cornea_reflectance")]
    pub cornea_reflectance: f64,
    /// The cornea's anterior radius of curvature, a length with a unit: the convex mirror that images the source.
    #[serde(default = "default_cornea_radius")]
    pub cornea_radius: String,
    /// The illuminator's lateral offset from the lens axis (along the sensor's +x), a length with a unit: where on
    /// the cornea its reflection appears.
    #[serde(default = "default_source_offset")]
    pub source_offset: String,
    /// The illuminator's apparent emitting diameter, a length with a unit: the size of its corneal reflection.
    #[serde(default = "default_source_diameter")]
    pub source_diameter: String,
}

/// Overrides of a camera file's light and sensor noise (each `Some` replaces the file's value), applied with
/// [`CameraSpec::with_photometry`]: one run's light for every camera in it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PhotometryOverrides {
    pub irradiance_mw_per_cm2: Option<f64>,
    pub falloff: Option<Falloff>,
    pub exposure_ms: Option<f64>,
    pub full_well_e: Option<f64>,
    pub read_noise_e: Option<f64>,
    pub quantum_efficiency: Option<f64>,
    pub cornea_reflectance: Option<f64>,
}

impl PhotometryOverrides {
    /// Whether it overrides nothing.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

/// The default light (docs/simulation.md, "Light"): 1 mW/cm² at 21.5 in from a source beside the lens, a tenth
/// of the ICNIRP / IEC 62471 limit for the cornea and lens at 780–3000 nm over long exposures (100 W/m² beyond
/// 1000 s; 1.43 mW/cm² at 18 in); a 10 ms exposure (an estimate: under one 30 fps frame, long enough for a still
/// subject); a scene value of 1 reflecting 0.33, so that the synthetic iris (≈ 0.45) reflects ≈ 0.15 (Daugman: the
/// iris' NIR reflectance hardly depends on its colour; 0.15 is an estimate); a lens transmission of 0.9.
pub const DEFAULT_IRRADIANCE_MW_PER_CM2: f64 = 1.0;
pub const DEFAULT_EXPOSURE_MS: f64 = 10.0;
pub const DEFAULT_WHITE_REFLECTANCE: f64 = 0.33;
pub const DEFAULT_LENS_TRANSMISSION: f64 = 0.9;
/// The corneal reflection (docs/simulation.md, "Light"): the cornea (n ≈ 1.376, Le Grand's full theoretical eye)
/// reflects ((n − 1)/(n + 1))² = 0.025 at normal incidence (domain notes); its anterior radius is 7.8 mm (Le Grand &
/// El Hage, Physiological Optics, 1980); the source is an estimate: a T-1¾ (5 mm) NIR LED 50 mm beside the lens.
pub const DEFAULT_CORNEA_REFLECTANCE: f64 = 0.025;

fn default_irradiance() -> f64 {
    DEFAULT_IRRADIANCE_MW_PER_CM2
}
fn default_reference_distance() -> String {
    "21.5 in".into()
}
fn default_falloff() -> Falloff {
    Falloff::InverseSquare
}
fn default_exposure_ms() -> f64 {
    DEFAULT_EXPOSURE_MS
}
fn default_white_reflectance() -> f64 {
    DEFAULT_WHITE_REFLECTANCE
}
fn default_lens_transmission() -> f64 {
    DEFAULT_LENS_TRANSMISSION
}
fn default_cornea_reflectance() -> f64 {
    DEFAULT_CORNEA_REFLECTANCE
}
fn default_cornea_radius() -> String {
    "7.8 mm".into()
}
fn default_source_offset() -> String {
    "50 mm".into()
}
fn default_source_diameter() -> String {
    "5 mm".into()
}

impl Default for IlluminationSpec {
    fn default() -> Self {
        Self {
            irradiance_mw_per_cm2: DEFAULT_IRRADIANCE_MW_PER_CM2,
            reference_distance: default_reference_distance(),
            falloff: Falloff::InverseSquare,
            exposure_ms: DEFAULT_EXPOSURE_MS,
            white_reflectance: DEFAULT_WHITE_REFLECTANCE,
            lens_transmission: DEFAULT_LENS_TRANSMISSION,
            cornea_reflectance: DEFAULT_CORNEA_REFLECTANCE,
            cornea_radius: default_cornea_radius(),
            source_offset: default_source_offset(),
            source_diameter: default_source_diameter(),
        }
    }
}

fn one() -> f64 {
    1.0
}

/// The paper's ADC: 10 bits (domain notes, "sensor").
pub const DEFAULT_ADC_BITS: u32 = 10;

fn default_adc_bits() -> u32 {
    DEFAULT_ADC_BITS
}

/// How finely the pupil and the PSF are sampled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplingSpec {
    /// Samples across the pupil diameter.
    #[serde(default = "default_pupil_samples")]
    pub pupil_samples: usize,
    /// Q: FFT size / pupil samples. The PSF is sampled at λ·N_w/Q (N_w the working F-number); Q ≥ 2 is Nyquist for the intensity.
    #[serde(default = "default_oversampling")]
    pub oversampling: f64,
}

/// Default pupil samples: enough for ~14 waves of defocus plus a ~40-wave cubic (see docs/optics.md).
pub const DEFAULT_PUPIL_SAMPLES: usize = 512;
pub const DEFAULT_OVERSAMPLING: f64 = 2.0;

fn default_pupil_samples() -> usize {
    DEFAULT_PUPIL_SAMPLES
}

fn default_oversampling() -> f64 {
    DEFAULT_OVERSAMPLING
}

impl Default for SamplingSpec {
    fn default() -> Self {
        Self {
            pupil_samples: DEFAULT_PUPIL_SAMPLES,
            oversampling: DEFAULT_OVERSAMPLING,
        }
    }
}

/// Object distances, inches, of the presets' spherical-aberration tables (clamped beyond the ends).
const SPHERICAL_TABLE_IN: [f64; 9] = [12.0, 16.0, 18.0, 20.0, 21.5, 23.0, 25.0, 28.0, 36.0];

/// The presets' W040 table: what a lens corrected at infinity gains at each distance ([`crate::seidel`]), to 0.001
/// wave.
fn conjugate_spherical(efl_mm: f64, f_number: f64, wavelength_nm: f64) -> SphericalSpec {
    SphericalSpec {
        w040_waves: 0.0,
        distances: SPHERICAL_TABLE_IN
            .iter()
            .map(|d| format!("{d} in"))
            .collect(),
        w040_waves_at: SPHERICAL_TABLE_IN
            .iter()
            .map(|d| {
                let w = crate::seidel::conjugate_w040_waves(
                    efl_mm,
                    efl_mm / f_number,
                    wavelength_nm,
                    d * crate::units::MM_PER_IN,
                );
                (w * 1000.0).round() / 1000.0
            })
            .collect(),
    }
}

/// Names of the built-in cameras.
pub const PRESETS: [&str; 4] = ["traditional", "commercial-f8", "wfc-cubic", "wfc-designed"];

/// The built-in sensors: (name, optical format, description). `icx204` is the presets' (the paper's 1/3-in,
/// 1024 × 768 CCD of 4.65 µm pixels: domain notes); `icx285` is a 2/3-in CCD of the same generation, the format the
/// paper plans for its 6 × 6 in field (Sec. 6).
pub const SENSOR_PRESETS: [(&str, &str, &str); 2] = [
    (
        "icx204",
        "1/3-in",
        "Sony ICX204AL-class interline CCD: 1024 × 768 pixels of 4.65 µm (4.76 × 3.57 mm)",
    ),
    (
        "icx285",
        "2/3-in",
        "Sony ICX285AL-class interline CCD: 1392 × 1040 pixels of 6.45 µm (8.98 × 6.71 mm)",
    ),
];

impl SensorSpec {
    /// A built-in sensor by name or optical format ([`SENSOR_PRESETS`]): its size and pitch; the noise and ADC terms
    /// are the presets' defaults (estimates, docs/simulation.md "Light"), the same for both.
    pub fn preset(name: &str) -> Result<Self> {
        let base = CameraSpec::traditional().sensor;
        match SENSOR_PRESETS
            .iter()
            .find(|(n, format, _)| name == *n || name == *format)
        {
            Some(("icx204", _, _)) => Ok(base),
            Some(("icx285", _, _)) => Ok(Self {
                width_px: 1392,
                height_px: 1040,
                pitch: "6.45 um".into(),
                ..base
            }),
            _ => Err(OpticsError::field(
                "sensor",
                format!(
                    "unknown sensor '{name}' (known: {})",
                    SENSOR_PRESETS
                        .iter()
                        .map(|(n, f, _)| format!("{n} ({f})"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    }
}

impl CameraSpec {
    /// The paper's 50 mm CCTV lens at F/3.5, 780 nm, focused at 21.5 in, on a 1024×768 sensor of 4.65 µm pixels.
    pub fn traditional() -> Self {
        CameraSpec {
            name: "traditional".into(),
            description: "50 mm CCTV lens at F/3.5, 780 nm NIR, focused at 21.5 in, clear pupil \
                          (Narayanswamy et al. 2005, Sec. 4)"
                .into(),
            lens: LensSpec {
                efl: "50 mm".into(),
                f_number: 3.5,
                wavelength_nm: 780.0,
                focus_distance: "21.5 in".into(),
                spherical: conjugate_spherical(50.0, 3.5, 780.0),
                field: None,
            },
            mask: None,
            sensor: SensorSpec {
                width_px: 1024,
                height_px: 768,
                pitch: "4.65 um".into(),
                fill_factor: 1.0,
                adc_bits: DEFAULT_ADC_BITS,
                black_level_dn: 0,
                full_well_e: DEFAULT_FULL_WELL_E,
                read_noise_e: DEFAULT_READ_NOISE_E,
                dark_current_e_per_s: DEFAULT_DARK_CURRENT_E_PER_S,
                quantum_efficiency: DEFAULT_QUANTUM_EFFICIENCY,
                adc_full_scale_e: None,
            },
            sampling: SamplingSpec::default(),
            illumination: IlluminationSpec::default(),
        }
    }

    /// A commercial iris camera: the same lens stopped down to F/8.
    pub fn commercial_f8() -> Self {
        let mut spec = Self::traditional();
        spec.name = "commercial-f8".into();
        spec.description =
            "the traditional lens stopped down to F/8, as in commercial iris cameras".into();
        spec.lens.f_number = 8.0;
        spec.lens.spherical = conjugate_spherical(50.0, 8.0, 780.0);
        spec
    }

    /// `traditional` with the off-the-shelf cubic element, a·(x³ + y³), a = 19.6 waves at 780 nm
    /// (57 waves peak-to-valley over the disk at 546 nm, in PMMA).
    pub fn wfc_cubic() -> Self {
        let mut spec = Self::traditional();
        spec.name = "wfc-cubic".into();
        spec.description = "traditional + off-the-shelf separable cubic Wavefront Coding element, \
                            57 waves PV at 546 nm (paper Sec. 4)"
            .into();
        spec.mask = Some(MaskSpec {
            kind: MaskKind::SeparablePolynomial,
            coefficients: vec![0.0, 0.0, 0.0, 19.6],
            unit: MaskUnit::Waves,
            reference_wavelength_nm: Some(780.0),
            material: "PMMA".into(),
            decenter: Vec::new(),
        });
        spec
    }

    /// `traditional` with the mask `wfiris design` finds with its shipped default design file (`docs/design.md`):
    /// f(x) = 2.529x² + 10.863x³ − 0.461x⁴ − 1.596x⁵ + 0.187x⁷ waves at 780 nm, 30.3 µm PV of PMMA (re-derived on
    /// 2026-12-24 with the merit's corneal-reflection term; the 2026-12-14 design was 4.028, 12.015, −0.415, −1.947,
    /// 0.349 waves, 33.4 µm).
    pub fn wfc_designed() -> Self {
        let mut spec = Self::traditional();
        spec.name = "wfc-designed".into();
        spec.description =
            "traditional + the separable polynomial element designed by `wfiris design` (default \
                            design file): 30 µm PV of PMMA, within the 40 µm fabrication limit"
                .into();
        spec.mask = Some(MaskSpec {
            kind: MaskKind::SeparablePolynomial,
            coefficients: vec![
                0.0, 0.0, 2.529218, 10.863263, -0.461207, -1.595942, 0.0, 0.187036,
            ],
            unit: MaskUnit::Waves,
            reference_wavelength_nm: Some(780.0),
            material: "PMMA".into(),
            decenter: Vec::new(),
        });
        spec
    }

    /// A built-in camera by name.
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "traditional" => Ok(Self::traditional()),
            "commercial-f8" => Ok(Self::commercial_f8()),
            "wfc-cubic" => Ok(Self::wfc_cubic()),
            "wfc-designed" => Ok(Self::wfc_designed()),
            _ => Err(OpticsError::UnknownPreset {
                name: name.to_string(),
                known: PRESETS.join(", "),
            }),
        }
    }

    /// This camera file on `sensor`'s array: its size, pitch and fill factor, keeping this file's ADC and noise.
    pub fn with_sensor(mut self, sensor: &SensorSpec) -> Self {
        self.sensor = SensorSpec {
            width_px: sensor.width_px,
            height_px: sensor.height_px,
            pitch: sensor.pitch.clone(),
            fill_factor: sensor.fill_factor,
            ..self.sensor
        };
        self
    }

    /// This camera file with `o`'s values in place of its own (checked when the camera is built from it).
    pub fn with_photometry(mut self, o: &PhotometryOverrides) -> Self {
        let (l, s) = (&mut self.illumination, &mut self.sensor);
        for (slot, v) in [
            (&mut l.irradiance_mw_per_cm2, o.irradiance_mw_per_cm2),
            (&mut l.exposure_ms, o.exposure_ms),
            (&mut s.full_well_e, o.full_well_e),
            (&mut s.read_noise_e, o.read_noise_e),
            (&mut s.quantum_efficiency, o.quantum_efficiency),
            (&mut l.cornea_reflectance, o.cornea_reflectance),
        ] {
            if let Some(v) = v {
                *slot = v;
            }
        }
        if let Some(f) = o.falloff {
            l.falloff = f;
        }
        self
    }

    /// Parses a camera file's text; `origin` (a path, say) prefixes error messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        wfiris_config::from_toml(text, origin).map_err(|e| OpticsError::Parse {
            origin: e.origin,
            reason: e.reason,
        })
    }

    /// Reads a camera file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text = wfiris_config::read_settings_file(path).map_err(|e| OpticsError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// A preset name or, failing that, a camera file path.
    pub fn resolve(name_or_path: &str) -> Result<Self> {
        if PRESETS.contains(&name_or_path) {
            return Self::preset(name_or_path);
        }
        let path = std::path::Path::new(name_or_path);
        if path.exists() {
            Self::from_file(path)
        } else {
            Self::preset(name_or_path)
        }
    }

    /// The file text, ready to copy and edit.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a CameraSpec always serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_value_names_its_line_and_field() {
        let text = CameraSpec::wfc_cubic()
            .to_toml()
            .replace("unit = \"waves\"", "unit = \"radians\"");
        let e = CameraSpec::from_toml(&text, "cam.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("cam.toml: line"), "{e}");
        assert!(e.contains("(mask.unit)") && e.contains("radians"), "{e}");
        let text = CameraSpec::wfc_cubic()
            .to_toml()
            .replace("separable-polynomial", "spline");
        let e = CameraSpec::from_toml(&text, "cam.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("(mask.kind)") && e.contains("spline"), "{e}");
    }

    #[test]
    fn presets_round_trip_through_toml() {
        for name in PRESETS {
            let spec = CameraSpec::preset(name).unwrap();
            let back = CameraSpec::from_toml(&spec.to_toml(), name).unwrap();
            assert_eq!(spec, back);
        }
    }

    #[test]
    fn parse_errors_are_one_line_with_a_line_number() {
        let text = CameraSpec::traditional()
            .to_toml()
            .replace("f_number", "f_numbr");
        let e = CameraSpec::from_toml(&text, "cam.toml")
            .unwrap_err()
            .to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.starts_with("cam.toml: line"), "{e}");
        assert!(e.contains("f_numbr"), "{e}");
    }

    #[test]
    fn sensor_presets_by_name_and_format() {
        let third = SensorSpec::preset("1/3-in").unwrap();
        assert_eq!(third, SensorSpec::preset("icx204").unwrap());
        assert_eq!(
            (third.width_px, third.height_px, third.pitch.as_str()),
            (1024, 768, "4.65 um")
        );
        let two_thirds = SensorSpec::preset("2/3-in").unwrap();
        assert_eq!((two_thirds.width_px, two_thirds.height_px), (1392, 1040));
        // A 2/3-in format is 8.8 × 6.6 mm nominally; the ICX285's active area 8.98 × 6.71 mm.
        let pitch_mm = 6.45e-3;
        assert!(
            (1392.0 * pitch_mm - 8.98f64).abs() < 0.01
                && (1040.0 * pitch_mm - 6.71f64).abs() < 0.01
        );
        let e = SensorSpec::preset("full-frame").unwrap_err().to_string();
        assert!(
            e.contains("icx204 (1/3-in)") && e.contains("icx285 (2/3-in)"),
            "{e}"
        );
        // On a camera: the array changes, the ADC and noise stay the camera file's.
        let mut base = CameraSpec::traditional();
        base.sensor.adc_bits = 12;
        let moved = base.with_sensor(&two_thirds);
        assert_eq!((moved.sensor.width_px, moved.sensor.adc_bits), (1392, 12));
    }

    #[test]
    fn photometry_overrides_replace_only_what_they_give() {
        let base = CameraSpec::traditional();
        assert_eq!(
            base.clone()
                .with_photometry(&PhotometryOverrides::default()),
            base
        );
        let o = PhotometryOverrides {
            exposure_ms: Some(4.0),
            falloff: Some(Falloff::None),
            read_noise_e: Some(3.0),
            ..Default::default()
        };
        let s = base.clone().with_photometry(&o);
        assert_eq!(s.illumination.exposure_ms, 4.0);
        assert_eq!(s.illumination.falloff, Falloff::None);
        assert_eq!(s.sensor.read_noise_e, 3.0);
        assert_eq!(
            s.illumination.irradiance_mw_per_cm2,
            base.illumination.irradiance_mw_per_cm2
        );
        assert_eq!(s.sensor.full_well_e, base.sensor.full_well_e);
    }

    #[test]
    fn unknown_preset_lists_the_known_ones() {
        let e = CameraSpec::preset("nope").unwrap_err().to_string();
        assert!(e.contains("nope") && e.contains("wfc-cubic"), "{e}");
    }
}
