//! A validated camera: thin-lens geometry, defocus and spherical aberration at each object distance, the mask, the
//! sensor, and the PSF engine that images through them.

use std::sync::Arc;

use crate::error::{finite, positive, within, OpticsError, Result};
use crate::mask::{MaskPhase, MaskStats, SeparablePolynomial};
use crate::material::Material;
use crate::otf::{pixel_mtf, OtfEngine};
use crate::photometry::Photometry;
use crate::psf::{Psf, PsfEngine};
use crate::pupil::{PhaseTerm, PupilPhase};
use crate::seidel::{FieldAberrations, ThinLens};
use crate::spec::{
    CameraSpec, FieldModel, FieldSpec, MaskKind, MaskSpec, MaskUnit, SphericalSpec, ZernikeOrdering,
};
use crate::units::{format_length, parse_length_mm, LengthUnit};
use crate::zernike::{fringe_to_noll, rotate_noll, ZernikeSeries};

/// Largest sensor side accepted, pixels.
pub const MAX_SENSOR_SIDE_PX: u32 = 65_536;

/// Largest aberration or mask coefficient accepted, waves at the working wavelength. Far beyond any real lens or
/// phase mask (the paper's cubic mask is a few tens of waves) and beyond what a 8192-sample pupil can represent.
pub const MAX_ABERRATION_WAVES: f64 = 10_000.0;

/// A camera ready to image: built from a [`CameraSpec`] by [`Camera::from_spec`], which checks every field.
#[derive(Debug, Clone)]
pub struct Camera {
    spec: CameraSpec,
    efl_mm: f64,
    f_number: f64,
    wavelength_nm: f64,
    focus_distance_mm: f64,
    spherical: Spherical,
    /// The equivalent thin lens whose Seidel sums give the field aberrations, if the file models them, and its clear
    /// aperture's diameter, mm (if the file gives one).
    field_lens: Option<(ThinLens, Option<f64>)>,
    /// A lens design's Zernike table over the field, if the file gives one.
    field_table: Option<FieldTable>,
    mask: Option<Mask>,
    sensor: Sensor,
    photometry: Photometry,
    /// Planned once, shared by clones: the FFT plans and buffer pools for this camera's sampling.
    psf_engine: Arc<PsfEngine>,
    otf_engine: Arc<OtfEngine>,
}

/// The mask as the optics sees it: phase in waves at the working wavelength, plus how it is made.
#[derive(Debug, Clone, PartialEq)]
pub struct Mask {
    pub phase: MaskPhase,
    pub material: Material,
    /// µm of sag per wave of phase at the working wavelength.
    pub sag_um_per_wave: f64,
}

#[derive(Debug, Clone, PartialEq)]
enum Spherical {
    Constant(f64),
    /// (distance_mm, w040_waves), sorted by distance.
    Table(Vec<(f64, f64)>),
}

/// The detector's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    pub width_px: u32,
    pub height_px: u32,
    pub pitch_um: f64,
    pub fill_factor: f64,
    /// The ADC's bits (the frames' depth).
    pub adc_bits: u32,
    /// The DN of black (the ADC's pedestal).
    pub black_level_dn: u32,
}

impl Sensor {
    /// Side of the square light-collecting area, µm: pitch·√(fill factor).
    pub fn aperture_um(&self) -> f64 {
        self.pitch_um * self.fill_factor.sqrt()
    }

    /// Nyquist frequency of the pixel grid, cycles/mm: 1/(2·pitch).
    pub fn nyquist_lpmm(&self) -> f64 {
        1.0 / (2.0 * self.pitch_um * 1e-3)
    }
}

impl Camera {
    /// A built-in camera by name.
    pub fn preset(name: &str) -> Result<Self> {
        Self::from_spec(&CameraSpec::preset(name)?)
    }

    /// A preset name or a camera file path.
    pub fn resolve(name_or_path: &str) -> Result<Self> {
        Self::from_spec(&CameraSpec::resolve(name_or_path)?)
    }

    /// Validates `spec`; every error names the field at fault.
    pub fn from_spec(spec: &CameraSpec) -> Result<Self> {
        if spec.name.trim().is_empty() {
            return Err(OpticsError::field("name", "must not be empty"));
        }
        // A name is printed in tables, reports and file headers: no line breaks, escapes or direction overrides.
        let unprintable = |c: char| {
            c.is_control()
                || matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
        };
        if spec.name.chars().count() > 100 || spec.name.chars().any(unprintable) {
            return Err(OpticsError::field(
                "name",
                "must be at most 100 printable characters (no control or direction characters)",
            ));
        }
        if spec.description.chars().count() > 1000 || spec.description.chars().any(unprintable) {
            return Err(OpticsError::field(
                "description",
                "must be at most 1000 printable characters on one line",
            ));
        }
        let lens = &spec.lens;
        let efl_mm = within(
            "lens.efl",
            parse_length_mm("lens.efl", &lens.efl, None)?,
            0.1,
            10_000.0,
            " mm",
        )?;
        // Real lenses: F/0.5 (the limit of a lens in air) to F/128.
        let f_number = within("lens.f_number", lens.f_number, 0.5, 128.0, "")?;
        let wavelength_nm = positive("lens.wavelength_nm", lens.wavelength_nm)?;
        if !(100.0..=20_000.0).contains(&wavelength_nm) {
            return Err(OpticsError::field(
                "lens.wavelength_nm",
                format!("{wavelength_nm} nm is outside 100..=20000 nm"),
            ));
        }
        let focus_distance_mm = within(
            "lens.focus_distance",
            parse_length_mm("lens.focus_distance", &lens.focus_distance, None)?,
            0.1,
            1e9,
            " mm",
        )?;
        if focus_distance_mm <= efl_mm {
            return Err(OpticsError::field(
                "lens.focus_distance",
                format!("must be beyond the focal length ({efl_mm} mm) to form a real image"),
            ));
        }
        let spherical = parse_spherical(&lens.spherical)?;
        let (field_lens, field_table) = match &lens.field {
            None => (None, None),
            Some(f) if f.model == FieldModel::ZernikeTable => (None, Some(parse_field_table(f)?)),
            Some(f) => (Some(parse_field(f, efl_mm, efl_mm / f_number)?), None),
        };
        let mask = spec
            .mask
            .as_ref()
            .map(|m| parse_mask(m, wavelength_nm, efl_mm / f_number / 2.0))
            .transpose()?;
        let s = &spec.sensor;
        for (field, v) in [
            ("sensor.width_px", s.width_px),
            ("sensor.height_px", s.height_px),
        ] {
            if !(1..=MAX_SENSOR_SIDE_PX).contains(&v) {
                return Err(OpticsError::field(
                    field,
                    format!("must be in 1..={MAX_SENSOR_SIDE_PX}, got {v}"),
                ));
            }
        }
        let pitch_um = within(
            "sensor.pitch",
            parse_length_mm("sensor.pitch", &s.pitch, None)? * 1e3,
            0.1,
            1000.0,
            " um",
        )?;
        let fill_factor = positive("sensor.fill_factor", s.fill_factor)?;
        if fill_factor > 1.0 {
            return Err(OpticsError::field(
                "sensor.fill_factor",
                format!("must be in (0, 1], got {fill_factor}"),
            ));
        }
        if !(1..=16).contains(&s.adc_bits) {
            return Err(OpticsError::field(
                "sensor.adc_bits",
                format!(
                    "must be in 1..=16 (a PNG frame's depth), got {}",
                    s.adc_bits
                ),
            ));
        }
        let white_dn = (1u32 << s.adc_bits) - 1;
        if s.black_level_dn >= white_dn {
            return Err(OpticsError::field(
                "sensor.black_level_dn",
                format!(
                    "must be below the {}-bit ADC's white ({white_dn}), got {}",
                    s.adc_bits, s.black_level_dn
                ),
            ));
        }
        let photometry = Photometry::from_spec(&spec.sensor, &spec.illumination)?;
        let psf_engine = PsfEngine::new(
            spec.sampling.pupil_samples,
            spec.sampling.oversampling,
            wavelength_nm * 1e-3,
            working_f_number(efl_mm, f_number, focus_distance_mm),
        )?;
        let otf_engine = OtfEngine::new(psf_engine.fft_size());
        Ok(Camera {
            spec: spec.clone(),
            efl_mm,
            f_number,
            wavelength_nm,
            focus_distance_mm,
            spherical,
            field_lens,
            field_table,
            mask,
            sensor: crate::camera::Sensor {
                width_px: s.width_px,
                height_px: s.height_px,
                pitch_um,
                fill_factor,
                adc_bits: s.adc_bits,
                black_level_dn: s.black_level_dn,
            },
            photometry,
            psf_engine: Arc::new(psf_engine),
            otf_engine: Arc::new(otf_engine),
        })
    }

    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// This camera with its sensor replaced by the preset `name` (`SensorSpec::preset`: `icx204`, `icx285`).
    pub fn on_sensor_preset(&self, name: &str) -> Result<Camera> {
        let sensor = crate::spec::SensorSpec::preset(name)?;
        Camera::from_spec(&self.spec().clone().with_sensor(&sensor))
    }

    /// This camera with `o`'s light in place of its own ([`crate::spec::CameraSpec::with_photometry`]), checked as a
    /// camera file is (a negative full well, a zero exposure, a NaN irradiance are errors); itself when `o` is empty.
    pub fn with_photometry(self, o: &crate::spec::PhotometryOverrides) -> Result<Camera> {
        if o.is_empty() {
            return Ok(self);
        }
        Camera::from_spec(&self.spec().clone().with_photometry(o))
    }

    /// The file this camera came from, normalised.
    pub fn spec(&self) -> &CameraSpec {
        &self.spec
    }

    pub fn efl_mm(&self) -> f64 {
        self.efl_mm
    }

    /// The lens' F-number at infinity, EFL / EPD (the camera file's `lens.f_number`).
    pub fn f_number(&self) -> f64 {
        self.f_number
    }

    /// The working F-number at the sensor, N_w = v / EPD = N·(1 + m_focus) (the sensor fixed at the focus
    /// conjugate v; pupil magnification 1): it sets the PSF's scale and the diffraction cutoff.
    pub fn working_f_number(&self) -> f64 {
        working_f_number(self.efl_mm, self.f_number, self.focus_distance_mm)
    }

    /// Distance from the lens (its exit pupil) to the sensor, mm: the focus conjugate v = f·d_f / (d_f − f).
    pub fn sensor_distance_mm(&self) -> f64 {
        sensor_distance_mm(self.efl_mm, self.focus_distance_mm)
    }

    pub fn wavelength_nm(&self) -> f64 {
        self.wavelength_nm
    }

    pub fn focus_distance_mm(&self) -> f64 {
        self.focus_distance_mm
    }

    pub fn sensor(&self) -> &Sensor {
        &self.sensor
    }

    /// The sensor's noise parameters and the scene's light (the camera file's `[sensor]` and `[illumination]`).
    pub fn photometry(&self) -> &Photometry {
        &self.photometry
    }

    /// Mean photo-electrons per pixel from a scene value of 1 (a surface of the illumination's white reflectance)
    /// at `distance_mm` ([`Photometry::white_electrons`] with this lens' working F-number and this sensor's pixel
    /// area, pitch² × fill factor).
    pub fn white_electrons(&self, distance_mm: f64) -> f64 {
        self.photometry.white_electrons(
            distance_mm,
            self.working_f_number(),
            self.sensor.pitch_um * self.sensor.pitch_um * self.sensor.fill_factor,
            self.wavelength_nm,
        )
    }

    pub fn mask(&self) -> Option<&Mask> {
        self.mask.as_ref()
    }

    /// Entrance pupil diameter, mm: EFL / F#.
    pub fn epd_mm(&self) -> f64 {
        self.efl_mm / self.f_number
    }

    /// Incoherent diffraction cutoff at the sensor, cycles/mm: 1/(λ·N_w), N_w the working F-number (Goodman §6.3).
    pub fn cutoff_lpmm(&self) -> f64 {
        1.0 / (self.wavelength_nm * 1e-6 * self.working_f_number())
    }

    /// Checks an object distance: finite and beyond the focal length.
    pub fn check_distance(&self, distance_mm: f64) -> Result<f64> {
        finite("distance", distance_mm)?;
        if distance_mm <= self.efl_mm {
            return Err(OpticsError::field(
                "distance",
                format!(
                    "{} is not beyond the focal length ({} mm)",
                    format_length(distance_mm, LengthUnit::Millimetre),
                    self.efl_mm
                ),
            ));
        }
        Ok(distance_mm)
    }

    /// Lateral magnification on the sensor (image/object size) at `distance_mm`: m = v / d, the chief ray through
    /// the pupil's centre meeting the sensor at v ([`Self::sensor_distance_mm`]); f / (d − f) at focus.
    pub fn magnification(&self, distance_mm: f64) -> Result<f64> {
        let d = self.check_distance(distance_mm)?;
        Ok(self.sensor_distance_mm() / d)
    }

    /// The field of view at `distance_mm`, mm at the object: (width, height) = the sensor's size / m.
    pub fn field_of_view_mm(&self, distance_mm: f64) -> Result<(f64, f64)> {
        let m = self.magnification(distance_mm)?;
        let s = &self.sensor;
        Ok((
            s.width_px as f64 * s.pitch_um * 1e-3 / m,
            s.height_px as f64 * s.pitch_um * 1e-3 / m,
        ))
    }

    /// Defocus W020(d) = EPD²/8 · (1/d − 1/d_focus), in waves; positive for nearer objects (sensor fixed at the
    /// focus conjugate; Hopkins' coefficient referred to the entrance pupil).
    pub fn w020_waves(&self, distance_mm: f64) -> Result<f64> {
        let d = self.check_distance(distance_mm)?;
        let epd = self.epd_mm();
        let w020_mm = epd * epd / 8.0 * (1.0 / d - 1.0 / self.focus_distance_mm);
        Ok(w020_mm / (self.wavelength_nm * 1e-6))
    }

    /// Spherical aberration W040 at `distance_mm`, in waves (constant, or interpolated in the file's table).
    pub fn w040_waves(&self, distance_mm: f64) -> Result<f64> {
        let d = self.check_distance(distance_mm)?;
        Ok(match &self.spherical {
            Spherical::Constant(w) => *w,
            Spherical::Table(t) => interpolate_clamped(t, d),
        })
    }

    /// The field aberrations of an object point at `distance_mm` and `field_mm` (x, y) off the axis in the object
    /// plane, waves: the thin lens's Seidel sums (the stop where the file puts it), or none when the file models no
    /// field aberrations. The field's direction in the pupil is that of (x, y).
    pub fn field_aberrations(
        &self,
        distance_mm: f64,
        field_mm: (f64, f64),
    ) -> Result<(FieldAberrations, (f64, f64))> {
        let d = self.check_distance(distance_mm)?;
        let height_mm = field_mm.0.hypot(field_mm.1);
        if !height_mm.is_finite() || height_mm > d {
            return Err(OpticsError::field(
                "field",
                format!("an object point must lie within 45° of the axis, got {height_mm} mm off it at {d} mm"),
            ));
        }
        let direction = if height_mm > 0.0 {
            (field_mm.0 / height_mm, field_mm.1 / height_mm)
        } else {
            (1.0, 0.0)
        };
        let Some((lens, _)) = &self.field_lens else {
            return Ok((FieldAberrations::default(), direction));
        };
        self.check_beyond_stop(lens, d)?;
        let sums = lens.seidel(d, self.chief_slope(lens, d, height_mm));
        Ok((sums.field_waves(self.wavelength_nm), direction))
    }

    /// Whether the camera file models aberrations that change over the field (`[lens.field]`): without it the
    /// PSF is the axis' everywhere and only the relative illumination changes.
    pub fn has_field_model(&self) -> bool {
        self.field_lens.is_some() || self.field_table.is_some()
    }

    /// The object must lie a focal length or more beyond the stop, which sits in front of the lens.
    fn check_beyond_stop(&self, lens: &ThinLens, d: f64) -> Result<()> {
        if d - lens.stop_before_mm < self.efl_mm {
            return Err(OpticsError::field(
                "distance",
                format!(
                    "{d} mm: the object must lie beyond the stop ({} mm in front of the lens) by a focal length",
                    lens.stop_before_mm
                ),
            ));
        }
        Ok(())
    }

    /// The chief ray's slope from an object point `height_mm` off the axis at `d` mm to the stop's centre.
    fn chief_slope(&self, lens: &ThinLens, d: f64, height_mm: f64) -> f64 {
        -height_mm / (d - lens.stop_before_mm)
    }

    /// The image irradiance at the image of an object point `field_mm` off the axis at `distance_mm`, relative to
    /// the axis': cos⁴ of the chief ray's angle behind the lens (Slater 1951; Kingslake, *Lens Design Fundamentals*
    /// §1.10) times the fraction of the beam the lens's clear aperture passes, over the axis' fraction. Without a field model the stop is at the
    /// lens: cos⁴ alone.
    pub fn relative_illumination(&self, distance_mm: f64, field_mm: (f64, f64)) -> Result<f64> {
        self.field_aberrations(distance_mm, field_mm)?;
        let d = self.check_distance(distance_mm)?;
        let height_mm = field_mm.0.hypot(field_mm.1);
        let at_lens = ThinLens {
            efl_mm: self.efl_mm,
            index: crate::seidel::THIN_LENS_INDEX,
            shape: 0.0,
            stop_before_mm: 0.0,
            stop_diameter_mm: self.epd_mm(),
        };
        let (lens, clear) = match &self.field_lens {
            Some((lens, clear)) => (lens, *clear),
            None => (&at_lens, None),
        };
        self.check_beyond_stop(lens, d)?;
        let slope = self.chief_slope(lens, d, height_mm);
        let cos2 = 1.0 / (1.0 + lens.image_side_slope(slope).powi(2));
        // Relative to the axis, which a lens narrower than the beam clips too.
        let kept = clear.map_or(1.0, |c| {
            lens.unvignetted_fraction(d, slope, c) / lens.unvignetted_fraction(d, 0.0, c)
        });
        Ok(cos2 * cos2 * kept)
    }

    /// The pupil phase at `distance_mm` and `field_mm` off the axis: [`Self::pupil_phase`] and the field
    /// aberrations there (the thin lens's, [`Self::field_aberrations`], or the Zernike table's); the mask, at the
    /// stop, is the same for every field point.
    ///
    /// Frames are upright: the object point at `field_mm` is seen at +m·`field_mm` on the sensor as a frame shows
    /// it (the readout turns the lens's inverted image round, as the captures render the scene). So the PSF this
    /// phase gives is the physical one turned through 180°: the odd terms (coma, distortion) point along
    /// −`field_mm`'s direction in the pupil, and a Zernike table (field points along object +y) is turned by its
    /// azimuth + 90°.
    pub fn pupil_phase_at(&self, distance_mm: f64, field_mm: (f64, f64)) -> Result<PupilPhase> {
        let mut phase = self.pupil_phase(distance_mm)?;
        let (aberrations, (c, s)) = self.field_aberrations(distance_mm, field_mm)?;
        if aberrations != FieldAberrations::default() {
            phase.terms.push(PhaseTerm::Field {
                aberrations,
                direction: (-c, -s),
            });
        }
        if let Some(table) = &self.field_table {
            let image_mm = field_mm.0.hypot(field_mm.1) * self.magnification(distance_mm)?;
            let coefficients = table.at(distance_mm, image_mm);
            if coefficients.iter().any(|&c| c != 0.0) {
                // The table's field points lie along +y; this one's azimuth is that of (x, y), and the upright frame
                // turns the image through 180°.
                let azimuth = field_mm.1.atan2(field_mm.0);
                let turned = rotate_noll(&coefficients, azimuth + std::f64::consts::FRAC_PI_2);
                phase
                    .terms
                    .push(PhaseTerm::Zernike(ZernikeSeries::new(turned)));
            }
        }
        Ok(phase)
    }

    /// The pupil phase at `distance_mm`: defocus, spherical aberration and the mask.
    pub fn pupil_phase(&self, distance_mm: f64) -> Result<PupilPhase> {
        let mut terms = vec![PhaseTerm::Defocus {
            w020_waves: self.w020_waves(distance_mm)?,
        }];
        let w040 = self.w040_waves(distance_mm)?;
        if w040 != 0.0 {
            terms.push(PhaseTerm::Spherical { w040_waves: w040 });
        }
        if let Some(mask) = &self.mask {
            terms.push(match &mask.phase {
                MaskPhase::Separable(p) => PhaseTerm::Separable(p.clone()),
                MaskPhase::Zernike(z) => PhaseTerm::Zernike(z.clone()),
            });
        }
        Ok(PupilPhase::new(terms))
    }

    /// The same lens, sensor and sampling with another mask, or none: the camera a mask design evaluates (the PSF
    /// engines are shared, nothing is re-planned). The mask is checked as a camera file's is, and [`Self::spec`]
    /// carries it.
    pub fn with_mask(&self, mask: Option<MaskSpec>) -> Result<Camera> {
        let mut out = self.clone();
        out.mask = mask
            .as_ref()
            .map(|m| parse_mask(m, self.wavelength_nm, self.efl_mm / self.f_number / 2.0))
            .transpose()?;
        out.spec.mask = mask;
        Ok(out)
    }

    /// The PSF engine for this camera's sampling, planned when the camera was built.
    pub fn psf_engine(&self) -> &PsfEngine {
        &self.psf_engine
    }

    /// The 2-D OTF engine for this camera's PSFs.
    pub fn otf_engine(&self) -> &OtfEngine {
        &self.otf_engine
    }

    /// The PSF at `distance_mm`.
    /// The PSF at `distance_mm`; an error when the camera's pupil samples cannot resolve its phase there
    /// ([`PsfEngine::check_sampling`]).
    pub fn psf(&self, distance_mm: f64) -> Result<Psf> {
        self.psf_engine.psf_checked(&self.pupil_phase(distance_mm)?)
    }

    /// The PSF of an object point `field_mm` off the axis at `distance_mm` ([`Self::pupil_phase_at`]).
    pub fn psf_at(&self, distance_mm: f64, field_mm: (f64, f64)) -> Result<Psf> {
        self.psf_engine
            .psf_checked(&self.pupil_phase_at(distance_mm, field_mm)?)
    }

    /// MTF of the pixel aperture along one axis at `freq_lpmm`.
    pub fn pixel_mtf(&self, freq_lpmm: f64) -> f64 {
        pixel_mtf(freq_lpmm, self.sensor.aperture_um())
    }

    /// Peak-to-valley and slope of the mask, if there is one.
    pub fn mask_stats(&self) -> Option<MaskStats> {
        self.mask
            .as_ref()
            .map(|m| m.phase.stats(m.sag_um_per_wave, self.epd_mm() / 2.0, 1001))
    }

    /// Mask sag in µm at normalised pupil coordinates (x, y), 0 without a mask.
    pub fn mask_sag_um(&self, x: f64, y: f64) -> f64 {
        self.mask
            .as_ref()
            .map_or(0.0, |m| m.phase.waves(x, y) * m.sag_um_per_wave)
    }
}

/// The focus conjugate of a thin lens, mm: v = f·d_f / (d_f − f) (Gaussian lens formula).
fn sensor_distance_mm(efl_mm: f64, focus_distance_mm: f64) -> f64 {
    efl_mm * focus_distance_mm / (focus_distance_mm - efl_mm)
}

/// N_w = v / EPD = N·v / f at the focus conjugate v (domain notes: N·(1 + |m|), pupil magnification 1).
fn working_f_number(efl_mm: f64, f_number: f64, focus_distance_mm: f64) -> f64 {
    f_number * sensor_distance_mm(efl_mm, focus_distance_mm) / efl_mm
}

/// Checks that an aberration coefficient is finite and at most [`MAX_ABERRATION_WAVES`] in size.
fn waves(field: &str, w: f64) -> Result<f64> {
    within(
        field,
        w,
        -MAX_ABERRATION_WAVES,
        MAX_ABERRATION_WAVES,
        " waves",
    )
}

/// The field model's thin lens: the stop within ±10 focal lengths in front of or behind the lens, an index of glass.
fn parse_field(f: &FieldSpec, efl_mm: f64, epd_mm: f64) -> Result<(ThinLens, Option<f64>)> {
    if f.ordering.is_some()
        || !f.field_heights.is_empty()
        || !f.distances.is_empty()
        || !f.coefficients_waves.is_empty()
    {
        return Err(OpticsError::field(
            "lens.field.model",
            "ordering, field_heights, distances and coefficients_waves belong to model = \"zernike-table\"",
        ));
    }
    let stop_before_mm = parse_length_mm("lens.field.stop_before", &f.stop_before, None)?;
    // In front of the lens the stop is the entrance pupil the trace takes the chief ray through; behind it, the
    // entrance pupil would be the stop's image, which this model does not form.
    if !(0.0..=10.0 * efl_mm).contains(&stop_before_mm) {
        return Err(OpticsError::field(
            "lens.field.stop_before",
            format!(
                "must be in front of the lens, within 10 focal lengths (0–{} mm), got {stop_before_mm} mm",
                10.0 * efl_mm
            ),
        ));
    }
    let index = within("lens.field.index", f.index, 1.2, 4.0, "")?;
    let clear = f
        .clear_aperture
        .as_ref()
        .map(|c| {
            within(
                "lens.field.clear_aperture",
                parse_length_mm("lens.field.clear_aperture", c, None)?,
                0.01,
                10.0 * efl_mm,
                " mm",
            )
        })
        .transpose()?;
    Ok((
        ThinLens {
            efl_mm,
            index,
            shape: ThinLens::best_form_shape(index),
            stop_before_mm,
            stop_diameter_mm: epd_mm,
        },
        clear,
    ))
}

/// A lens design's wavefront over the field: Noll coefficients (waves) at each (distance, image height), the
/// on-axis row subtracted.
#[derive(Debug, Clone, PartialEq)]
struct FieldTable {
    distances_mm: Vec<f64>,
    heights_mm: Vec<f64>,
    /// Row d·heights + f.
    rows: Vec<Vec<f64>>,
}

impl FieldTable {
    /// The coefficients at `distance_mm` and image height `height_mm`: bilinear between the table's points,
    /// clamped at its ends.
    fn at(&self, distance_mm: f64, height_mm: f64) -> Vec<f64> {
        let bracket = |axis: &[f64], v: f64| -> (usize, usize, f64) {
            if axis.len() == 1 || v <= axis[0] {
                return (0, 0, 0.0);
            }
            if v >= axis[axis.len() - 1] {
                let last = axis.len() - 1;
                return (last, last, 0.0);
            }
            let i = axis.partition_point(|&a| a <= v) - 1;
            (i, i + 1, (v - axis[i]) / (axis[i + 1] - axis[i]))
        };
        let (d0, d1, td) = bracket(&self.distances_mm, distance_mm);
        let (f0, f1, tf) = bracket(&self.heights_mm, height_mm);
        let nf = self.heights_mm.len();
        let len = self.rows.iter().map(|r| r.len()).max().unwrap_or(0);
        let row =
            |d: usize, f: usize, i: usize| self.rows[d * nf + f].get(i).copied().unwrap_or(0.0);
        (0..len)
            .map(|i| {
                let near = row(d0, f0, i) * (1.0 - tf) + row(d0, f1, i) * tf;
                let far = row(d1, f0, i) * (1.0 - tf) + row(d1, f1, i) * tf;
                near * (1.0 - td) + far * td
            })
            .collect()
    }
}

/// Most Zernike terms a table row may hold (Noll j ≤ 231, order 20).
const MAX_TABLE_TERMS: usize = 231;

fn parse_field_table(f: &FieldSpec) -> Result<FieldTable> {
    // The table is the lens's own wavefront: the thin lens's settings do not apply to it.
    let thin = FieldSpec::thin_lens();
    if f.stop_before != thin.stop_before || f.index != thin.index || f.clear_aperture.is_some() {
        return Err(OpticsError::field(
            "lens.field.model",
            "stop_before, index and clear_aperture belong to model = \"thin-lens\"; a Zernike table carries the lens's own wavefront",
        ));
    }
    let ordering = f.ordering.ok_or_else(|| {
        OpticsError::field(
            "lens.field.ordering",
            "a Zernike table needs ordering = \"standard\" or \"fringe\"",
        )
    })?;
    let ascending = |field: &str, values: &[String]| -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(values.len());
        for (i, v) in values.iter().enumerate() {
            let name = format!("{field}[{i}]");
            let mm = parse_length_mm(&name, v, None)?;
            if !(0.0..=1e9).contains(&mm) || out.last().is_some_and(|&p| mm <= p) {
                return Err(OpticsError::field(
                    &name,
                    format!("must be ascending, finite and ≥ 0, got {mm} mm"),
                ));
            }
            out.push(mm);
        }
        Ok(out)
    };
    let heights_mm = ascending("lens.field.field_heights", &f.field_heights)?;
    if heights_mm.first() != Some(&0.0) {
        return Err(OpticsError::field(
            "lens.field.field_heights",
            "must start at 0 mm: the on-axis row is the reference the field's change is taken from",
        ));
    }
    let mut distances_mm = ascending("lens.field.distances", &f.distances)?;
    if distances_mm.is_empty() {
        distances_mm.push(0.0);
    }
    let want = distances_mm.len() * heights_mm.len();
    if f.coefficients_waves.len() != want {
        return Err(OpticsError::field(
            "lens.field.coefficients_waves",
            format!(
                "needs {want} rows ({} distances × {} field points), got {}",
                distances_mm.len(),
                heights_mm.len(),
                f.coefficients_waves.len()
            ),
        ));
    }
    let mut rows = Vec::with_capacity(want);
    for (r, row) in f.coefficients_waves.iter().enumerate() {
        let name = format!("lens.field.coefficients_waves[{r}]");
        if row.len() > MAX_TABLE_TERMS {
            return Err(OpticsError::field(
                &name,
                format!("at most {MAX_TABLE_TERMS} terms, got {}", row.len()),
            ));
        }
        for (i, &c) in row.iter().enumerate() {
            if !(c.is_finite() && c.abs() <= 1000.0) {
                return Err(OpticsError::field(
                    &name,
                    format!(
                        "term {}: must be finite, within ±1000 waves, got {c}",
                        i + 1
                    ),
                ));
            }
        }
        rows.push(match ordering {
            ZernikeOrdering::Standard => row.clone(),
            ZernikeOrdering::Fringe => fringe_to_noll(row).ok_or_else(|| {
                OpticsError::field(&name, format!("Fringe terms stop at 37, got {}", row.len()))
            })?,
        });
    }
    // Each distance's on-axis row taken off its field points.
    let nf = heights_mm.len();
    for d in 0..distances_mm.len() {
        let axis = rows[d * nf].clone();
        for row in &mut rows[d * nf..(d + 1) * nf] {
            row.resize(row.len().max(axis.len()), 0.0);
            for (c, a) in row.iter_mut().zip(&axis) {
                *c -= a;
            }
        }
    }
    Ok(FieldTable {
        distances_mm,
        heights_mm,
        rows,
    })
}

fn parse_spherical(s: &SphericalSpec) -> Result<Spherical> {
    waves("lens.spherical.w040_waves", s.w040_waves)?;
    if s.distances.is_empty() && s.w040_waves_at.is_empty() {
        return Ok(Spherical::Constant(s.w040_waves));
    }
    if s.w040_waves != 0.0 {
        return Err(OpticsError::field(
            "lens.spherical.w040_waves",
            "give either a constant w040_waves or the distances/w040_waves_at table, not both",
        ));
    }
    if s.distances.len() != s.w040_waves_at.len() {
        return Err(OpticsError::field(
            "lens.spherical.w040_waves_at",
            format!(
                "has {} values for {} distances",
                s.w040_waves_at.len(),
                s.distances.len()
            ),
        ));
    }
    let mut table = Vec::with_capacity(s.distances.len());
    for (i, (d, &w)) in s.distances.iter().zip(&s.w040_waves_at).enumerate() {
        let d_mm = within(
            &format!("lens.spherical.distances[{i}]"),
            parse_length_mm(&format!("lens.spherical.distances[{i}]"), d, None)?,
            0.1,
            1e9,
            " mm",
        )?;
        waves(&format!("lens.spherical.w040_waves_at[{i}]"), w)?;
        table.push((d_mm, w));
    }
    table.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let Some(w) = table.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(OpticsError::field(
            "lens.spherical.distances",
            format!("{} mm is given twice", w[0].0),
        ));
    }
    Ok(Spherical::Table(table))
}

fn parse_mask(m: &MaskSpec, wavelength_nm: f64, pupil_radius_mm: f64) -> Result<Mask> {
    if m.coefficients.len() > 64 {
        return Err(OpticsError::field(
            "mask.coefficients",
            "more than 64 coefficients",
        ));
    }
    for (i, &c) in m.coefficients.iter().enumerate() {
        finite(&format!("mask.coefficients[{i}]"), c)?;
    }
    let material = Material::parse("mask.material", &m.material)?;
    let sag_um_per_wave = material.waves_to_sag_um(1.0, wavelength_nm);
    let to_working_waves = match m.unit {
        MaskUnit::Waves => {
            let reference_nm = match m.reference_wavelength_nm {
                Some(l) => positive("mask.reference_wavelength_nm", l)?,
                None => wavelength_nm,
            };
            // Same sag, seen at the working wavelength.
            material.waves_to_sag_um(1.0, reference_nm) / sag_um_per_wave
        }
        MaskUnit::SagUm => 1.0 / sag_um_per_wave,
    };
    let working: Vec<f64> = m
        .coefficients
        .iter()
        .enumerate()
        .map(|(i, c)| waves(&format!("mask.coefficients[{i}]"), c * to_working_waves))
        .collect::<Result<_>>()?;
    let (dx, dy) = match m.decenter.as_slice() {
        [] => (0.0, 0.0),
        // A decenter of more than the pupil radius moves the mask's centre off the pupil.
        [x, y] => (
            within(
                "mask.decenter[0]",
                parse_length_mm("mask.decenter[0]", x, None)?,
                -pupil_radius_mm,
                pupil_radius_mm,
                " mm (the pupil radius)",
            )? / pupil_radius_mm,
            within(
                "mask.decenter[1]",
                parse_length_mm("mask.decenter[1]", y, None)?,
                -pupil_radius_mm,
                pupil_radius_mm,
                " mm (the pupil radius)",
            )? / pupil_radius_mm,
        ),
        other => {
            return Err(OpticsError::field(
                "mask.decenter",
                format!("needs two lengths (x, y), got {}", other.len()),
            ))
        }
    };
    let phase = match m.kind {
        MaskKind::Zernike => MaskPhase::Zernike(ZernikeSeries::new(working).decentered(dx, dy)),
        MaskKind::SeparablePolynomial => {
            MaskPhase::Separable(SeparablePolynomial::new(working).decentered(dx, dy))
        }
    };
    Ok(Mask {
        phase,
        material,
        sag_um_per_wave,
    })
}

fn interpolate_clamped(table: &[(f64, f64)], x: f64) -> f64 {
    match table {
        [] => 0.0,
        [only] => only.1,
        _ => {
            if x <= table[0].0 {
                return table[0].1;
            }
            for w in table.windows(2) {
                let ((x0, y0), (x1, y1)) = (w[0], w[1]);
                if x <= x1 {
                    return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
                }
            }
            table[table.len() - 1].1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::MM_PER_IN;

    #[test]
    fn a_light_override_replaces_the_files_value_and_is_checked() {
        use crate::spec::PhotometryOverrides;
        let c = Camera::preset("wfc-cubic").unwrap();
        let same = c
            .clone()
            .with_photometry(&PhotometryOverrides::default())
            .unwrap();
        assert_eq!(same.spec(), c.spec());
        let o = PhotometryOverrides {
            full_well_e: Some(8000.0),
            cornea_reflectance: Some(0.0),
            ..Default::default()
        };
        let lit = c.clone().with_photometry(&o).unwrap();
        assert_eq!(lit.spec().sensor.full_well_e, 8000.0);
        assert_eq!(lit.spec().illumination.cornea_reflectance, 0.0);
        // Everything else is the file's.
        assert_eq!(lit.spec().mask, c.spec().mask);
        for bad in [
            PhotometryOverrides {
                full_well_e: Some(-1.0),
                ..Default::default()
            },
            PhotometryOverrides {
                irradiance_mw_per_cm2: Some(f64::NAN),
                ..Default::default()
            },
        ] {
            assert!(c.clone().with_photometry(&bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn the_field_of_view_is_the_sensor_over_the_magnification() {
        // By hand: v = 1/(1/50 − 1/546.1) = 55.039 mm for focus at 21.5 in; at 21.5 in m = 55.039/546.1 = 0.100786,
        // so the 4.7616 × 3.5712 mm array sees 47.245 × 35.434 mm (1.860 × 1.395 in); at 28 in (711.2 mm)
        // m = 0.077389: 61.53 × 46.15 mm, 2.422 × 1.817 in, 3.028 in across the diagonal.
        let c = Camera::preset("traditional").unwrap();
        let (w, h) = c.field_of_view_mm(21.5 * MM_PER_IN).unwrap();
        assert!(
            (w - 47.245).abs() < 0.01 && (h - 35.434).abs() < 0.01,
            "{w} × {h}"
        );
        let rows = crate::field_table(&c, &[28.0 * MM_PER_IN], 11.71).unwrap();
        let r = &rows[0];
        assert!(
            (r.width_in - 2.422).abs() < 1e-3 && (r.height_in - 1.817).abs() < 1e-3,
            "{r:?}"
        );
        assert!((r.diagonal_in - 3.028).abs() < 1e-3, "{r:?}");
        // An 11.71 mm iris at 28 in: 11.71 × 0.077389 / 4.65 µm = 194.9 px.
        assert!((r.iris_px - 194.9).abs() < 0.1, "{r:?}");
        // The field grows linearly with distance.
        let (w36, _) = c.field_of_view_mm(36.0 * MM_PER_IN).unwrap();
        assert!((w36 / w - 36.0 / 21.5).abs() < 1e-9);
    }

    fn traditional() -> Camera {
        Camera::preset("traditional").unwrap()
    }

    #[test]
    fn geometry_matches_the_domain_notes() {
        let c = traditional();
        assert!((c.epd_mm() - 14.2857).abs() < 1e-3);
        // The sensor at the 21.5 in conjugate: v = 50·546.1/496.1 = 55.039 mm, N_w = 3.5·v/50 = 3.8527, and the
        // cutoff 1/(λ·N_w) = 332.8 lp/mm (366.3 at the infinity F-number).
        assert!((c.sensor_distance_mm() - 55.039).abs() < 1e-3);
        assert!((c.working_f_number() - 3.8527).abs() < 1e-3);
        assert!((c.cutoff_lpmm() - 332.8).abs() < 0.1);
        let m = c.magnification(546.1).unwrap();
        assert!((m - 0.1009).abs() < 1e-3, "m {m}");
        // Off focus the chief ray meets the fixed sensor at v/d, not at the object's own conjugate f/(d − f).
        for d_in in [18.0, 28.0] {
            let d = d_in * 25.4;
            let m = c.magnification(d).unwrap();
            assert!((m - 55.039 / d).abs() < 1e-5, "{d_in} in: {m}");
            assert!((m - 50.0 / (d - 50.0)).abs() > 1e-3);
        }
        // An 11 mm iris at 21.5 in spans ≈ 240 px of 4.65 µm.
        assert!((11.0 * m / 4.65e-3 - 239.0).abs() < 2.0);
        for (d_in, w) in [(18.0, 11.645), (20.0, 4.5), (23.0, -3.9), (28.0, -13.9)] {
            let got = c.w020_waves(d_in * 25.4).unwrap();
            assert!((got - w).abs() < 0.05, "{d_in} in: {got} vs {w}");
        }
        assert!(c.w020_waves(546.1).unwrap().abs() < 1e-12);
    }

    #[test]
    fn cubic_preset_is_19_6_waves_at_780() {
        let c = Camera::preset("wfc-cubic").unwrap();
        let stats = c.mask_stats().unwrap();
        assert!((stats.pv_waves - 39.2).abs() < 1e-6, "{stats:?}");
        assert!((stats.pv_sag_um - 62.9).abs() < 0.3, "{stats:?}");
    }

    #[test]
    fn a_decentre_moves_the_mask_surface() {
        let mut spec = CameraSpec::wfc_cubic();
        spec.mask.as_mut().unwrap().decenter = vec!["714.29 um".into(), "0 mm".into()];
        let moved = Camera::from_spec(&spec).unwrap();
        let centred = Camera::preset("wfc-cubic").unwrap();
        // 714.29 µm is a tenth of the 7.1429 mm pupil radius.
        let (a, b) = (moved.mask_sag_um(0.3, 0.2), centred.mask_sag_um(0.2, 0.2));
        assert!((a - b).abs() < 1e-3, "{a} vs {b}");
        spec.mask.as_mut().unwrap().decenter = vec!["1 mm".into()];
        let e = Camera::from_spec(&spec).unwrap_err().to_string();
        assert!(e.contains("mask.decenter"), "{e}");
    }

    #[test]
    fn mask_units_convert_through_the_material() {
        let mut spec = CameraSpec::wfc_cubic();
        let m = spec.mask.as_mut().unwrap();
        // 28.5 waves of cubic at 546 nm is the same element as 19.6 at 780 nm.
        m.coefficients = vec![0.0, 0.0, 0.0, 28.5];
        m.reference_wavelength_nm = Some(546.1);
        let a = Camera::from_spec(&spec)
            .unwrap()
            .mask()
            .unwrap()
            .phase
            .separable()
            .unwrap()
            .coefficients_waves()[3];
        assert!((a - 19.6).abs() < 0.1, "{a}");
        let m = spec.mask.as_mut().unwrap();
        m.unit = MaskUnit::SagUm;
        m.coefficients = vec![0.0, 0.0, 0.0, 31.5];
        let c = Camera::from_spec(&spec).unwrap();
        assert!((c.mask_stats().unwrap().pv_sag_um - 63.0).abs() < 1e-6);
    }

    #[test]
    fn spherical_table_interpolates_and_clamps() {
        let mut spec = CameraSpec::traditional();
        spec.lens.spherical = SphericalSpec {
            w040_waves: 0.0,
            distances: vec!["18 in".into(), "28 in".into()],
            w040_waves_at: vec![2.0, 1.0],
        };
        let c = Camera::from_spec(&spec).unwrap();
        assert_eq!(c.w040_waves(10.0 * 25.4).unwrap(), 2.0);
        assert!((c.w040_waves(23.0 * 25.4).unwrap() - 1.5).abs() < 1e-12);
        assert_eq!(c.w040_waves(40.0 * 25.4).unwrap(), 1.0);
    }

    #[test]
    fn bad_values_name_their_field() {
        type Mutation = Box<dyn Fn(&mut CameraSpec)>;
        let cases: Vec<(Mutation, &str)> = vec![
            (Box::new(|s| s.lens.f_number = 0.0), "lens.f_number"),
            (Box::new(|s| s.lens.f_number = -2.0), "lens.f_number"),
            (Box::new(|s| s.lens.f_number = f64::NAN), "lens.f_number"),
            (
                Box::new(|s| s.lens.wavelength_nm = f64::INFINITY),
                "lens.wavelength_nm",
            ),
            (Box::new(|s| s.lens.efl = "50 furlongs".into()), "lens.efl"),
            (
                Box::new(|s| s.lens.focus_distance = "-3 in".into()),
                "lens.focus_distance",
            ),
            (
                Box::new(|s| s.lens.focus_distance = "40 mm".into()),
                "lens.focus_distance",
            ),
            (Box::new(|s| s.sensor.pitch = "0 um".into()), "sensor.pitch"),
            (
                Box::new(|s| s.sensor.fill_factor = 1.5),
                "sensor.fill_factor",
            ),
            (Box::new(|s| s.sensor.adc_bits = 0), "sensor.adc_bits"),
            (Box::new(|s| s.sensor.adc_bits = 17), "sensor.adc_bits"),
            (
                Box::new(|s| s.sensor.black_level_dn = 1023),
                "sensor.black_level_dn",
            ),
            (
                Box::new(|s| s.sampling.pupil_samples = 7),
                "sampling.pupil_samples",
            ),
            (
                Box::new(|s| s.sampling.oversampling = f64::NAN),
                "sampling.oversampling",
            ),
            (
                Box::new(|s| s.lens.spherical.w040_waves = f64::NAN),
                "lens.spherical.w040_waves",
            ),
        ];
        for (mutate, field) in cases {
            let mut spec = CameraSpec::traditional();
            mutate(&mut spec);
            let e = Camera::from_spec(&spec).unwrap_err().to_string();
            assert!(e.starts_with(field), "expected {field}: {e}");
        }
        let mut spec = CameraSpec::wfc_cubic();
        spec.mask.as_mut().unwrap().coefficients[3] = f64::NAN;
        let e = Camera::from_spec(&spec).unwrap_err().to_string();
        assert!(e.starts_with("mask.coefficients[3]"), "{e}");
    }

    #[test]
    fn aberrations_no_lens_could_have_are_refused() {
        // Found by the fuzz target: 1e308 waves of spherical aberration made w040 at a distance infinite.
        let mut spec = CameraSpec::traditional();
        spec.lens.spherical.w040_waves_at[5] = 1e308;
        let e = Camera::from_spec(&spec).unwrap_err().to_string();
        assert!(e.starts_with("lens.spherical.w040_waves_at[5]"), "{e}");
        let mut spec = CameraSpec::wfc_cubic();
        spec.mask.as_mut().unwrap().coefficients[3] = -1e6;
        let e = Camera::from_spec(&spec).unwrap_err().to_string();
        assert!(e.starts_with("mask.coefficients[3]"), "{e}");
        let mut spec = CameraSpec::wfc_cubic();
        spec.mask.as_mut().unwrap().decenter = vec!["1e300 mm".into(), "0 mm".into()];
        let e = Camera::from_spec(&spec).unwrap_err().to_string();
        assert!(e.starts_with("mask.decenter[0]"), "{e}");
        // The limits leave every preset, and a 1 mm decenter, alone.
        let mut spec = CameraSpec::wfc_cubic();
        spec.mask.as_mut().unwrap().decenter = vec!["1 mm".into(), "-0.5 mm".into()];
        assert!(Camera::from_spec(&spec).is_ok());
    }

    #[test]
    fn distances_inside_the_focal_length_are_refused() {
        let c = traditional();
        for d in [0.0, -10.0, 50.0, f64::NAN] {
            assert!(c.w020_waves(d).is_err(), "{d}");
            assert!(c.magnification(d).is_err(), "{d}");
        }
    }

    fn with_field(stop_before: &str) -> Camera {
        let mut spec = CameraSpec::traditional();
        spec.lens.field = Some(FieldSpec {
            model: FieldModel::ThinLens,
            stop_before: stop_before.into(),
            index: 1.5,
            clear_aperture: None,
            ..FieldSpec::thin_lens()
        });
        Camera::from_spec(&spec).unwrap()
    }

    #[test]
    fn the_thin_lens_field_model_gives_the_textbook_astigmatism_at_the_sensor_corner() {
        // The 1/3-in sensor's corner is 2.98 mm off the axis; at 21.5 in (|m| = 50/496.1 = 0.1008) that is an object
        // point 29.5 mm off it, a chief ray of slope 0.054. With the stop at the thin lens, H = ū·y = 0.386 mm,
        // S_III = H²K = 2.98 µm and S_IV = S_III/n (Welford 1986 §7.4): W222 = S_III/2 = 1.91 waves at 780 nm and
        // W220 = (S_III + S_IV)/4 = 1.59 waves, negative in our convention (the off-axis image falls short).
        let camera = with_field("0 mm");
        let d = 21.5 * MM_PER_IN;
        let corner_mm = 0.5 * (4.7616f64.powi(2) + 3.5712f64.powi(2)).sqrt();
        let m = camera.magnification(d).unwrap();
        let eta = corner_mm / m;
        let (a, direction) = camera.field_aberrations(d, (0.0, eta)).unwrap();
        let h = eta / d * camera.epd_mm() / 2.0;
        let s3 = h * h / 50.0;
        assert!((a.w222_waves + s3 / 2.0 / 780e-6).abs() < 1e-9, "{a:?}");
        assert!((a.w222_waves + 1.91).abs() < 0.01, "{a:?}");
        assert!((a.w220_waves + (s3 + s3 / 1.5) / 4.0 / 780e-6).abs() < 1e-9);
        assert!(
            a.w311_waves.abs() < 1e-12,
            "no distortion from a stop at the lens"
        );
        assert_eq!(direction, (0.0, 1.0));
        // On the axis, and with no field model, nothing is added; the phase at the corner carries the term.
        assert_eq!(
            camera.field_aberrations(d, (0.0, 0.0)).unwrap().0,
            FieldAberrations::default()
        );
        assert_eq!(
            traditional().field_aberrations(d, (0.0, eta)).unwrap().0,
            FieldAberrations::default()
        );
        assert_eq!(
            camera.pupil_phase_at(d, (0.0, 0.0)).unwrap(),
            camera.pupil_phase(d).unwrap()
        );
        assert_eq!(camera.pupil_phase_at(d, (0.0, eta)).unwrap().terms.len(), 3);
        // A stop ahead of the lens brings distortion; the camera file round-trips the section.
        let ahead = with_field("20 mm");
        assert!(
            ahead
                .field_aberrations(d, (0.0, eta))
                .unwrap()
                .0
                .w311_waves
                .abs()
                > 0.1
        );
        let again = CameraSpec::from_toml(&ahead.spec().to_toml(), "<test>").unwrap();
        assert_eq!(&again, ahead.spec());
    }

    #[test]
    fn the_corner_is_dimmer_by_cos4_and_by_what_the_lens_clips() {
        // With the stop at the lens the chief ray is undeviated: at the 1/3-in corner, slope 2.98/55.08 = 0.0541 behind
        // the lens (image distance 55.08 mm at 21.5 in), cos⁴ = 1/(1 + 0.0541²)² = 0.9942.
        let d = 21.5 * MM_PER_IN;
        let c = traditional();
        let corner_mm = 0.5 * (4.7616f64.powi(2) + 3.5712f64.powi(2)).sqrt();
        let eta = corner_mm / c.magnification(d).unwrap();
        let ri = c.relative_illumination(d, (eta, 0.0)).unwrap();
        let slope = eta / d;
        assert!(
            (ri - 1.0 / (1.0 + slope * slope).powi(2)).abs() < 1e-12,
            "{ri}"
        );
        assert!((ri - 0.9942).abs() < 5e-4, "{ri}");
        assert_eq!(c.relative_illumination(d, (0.0, 0.0)).unwrap(), 1.0);
        // The stop 20 mm ahead and a lens only as wide as the stop: the beam (7.414 mm in radius at the lens, for a
        // 7.143 mm stop at 546 mm) walks 20·ū = 1.1225 mm across the 7.143 mm lens, which keeps 0.9339 of what it keeps
        // on the axis (the two-disk overlaps); the chief ray leaves the lens at 0.0337, cos⁴ = 0.9977: 0.9318.
        let mut spec = CameraSpec::traditional();
        spec.lens.field = Some(FieldSpec {
            model: FieldModel::ThinLens,
            stop_before: "20 mm".into(),
            index: 1.5,
            clear_aperture: Some(format!("{} mm", c.epd_mm())),
            ..FieldSpec::thin_lens()
        });
        let clipped = Camera::from_spec(&spec).unwrap();
        let ri = clipped.relative_illumination(d, (eta, 0.0)).unwrap();
        assert!((ri - 0.9318).abs() < 1e-4, "{ri}");
    }

    #[test]
    fn field_models_no_lens_could_have_are_refused() {
        for (stop, index, field) in [
            ("1 km", 1.5, "lens.field.stop_before"),
            ("-5 mm", 1.5, "lens.field.stop_before"),
            ("nan mm", 1.5, "lens.field.stop_before"),
            ("0 mm", f64::NAN, "lens.field.index"),
            ("0 mm", 0.9, "lens.field.index"),
        ] {
            let mut spec = CameraSpec::traditional();
            spec.lens.field = Some(FieldSpec {
                model: FieldModel::ThinLens,
                stop_before: stop.into(),
                index,
                clear_aperture: None,
                ..FieldSpec::thin_lens()
            });
            let e = Camera::from_spec(&spec).unwrap_err().to_string();
            assert!(e.starts_with(field), "{stop} {index}: {e}");
        }
        let camera = with_field("0 mm");
        for far in [(f64::NAN, 0.0), (0.0, 1e6)] {
            assert!(camera.field_aberrations(546.1, far).is_err(), "{far:?}");
        }
        // An object at (or nearer than a focal length beyond) a stop 15 in ahead: an error, not NaN.
        let ahead = with_field("15 in");
        for d in [15.0 * MM_PER_IN, 16.5 * MM_PER_IN] {
            assert!(ahead.field_aberrations(d, (0.0, 10.0)).is_err());
            assert!(ahead.relative_illumination(d, (0.0, 10.0)).is_err());
            assert!(ahead.pupil_phase_at(d, (0.0, 10.0)).is_err());
        }
        assert!(ahead
            .field_aberrations(30.0 * MM_PER_IN, (0.0, 10.0))
            .is_ok());
    }

    #[test]
    fn a_stop_in_front_of_a_positive_lens_gives_barrel_distortion() {
        // The textbook case (Hecht, Optics, §6.3.5; Kingslake, Lens Design Fundamentals, §8.1): the stop ahead of a
        // positive lens draws off-axis images towards the axis. The PSF's centroid follows the wavefront's mean slope
        // (its G-tilt): W311·t contributes W311 and coma W131·ρ²t contributes W131 (the mean of 3x² + y² over the
        // unit disk is 1); astigmatism and defocus none. A mean tilt of T waves at the pupil's edge moves the image by
        // T·λ·2N (N the working F-number). In the upright frame the corner's PSF must move towards the centre.
        let camera = with_field("20 mm");
        let d = 21.5 * MM_PER_IN;
        let m = camera.magnification(d).unwrap();
        let object = (2.38 / m, 1.79 / m);
        let (a, _) = camera.field_aberrations(d, object).unwrap();
        assert!(a.w311_waves > 1.0, "{a:?}");
        let psf = camera.psf_at(d, object).unwrap();
        let on_axis = camera.psf(d).unwrap().centroid_um();
        let (cx, cy) = psf.centroid_um();
        let (dx, dy) = (cx - on_axis.0, cy - on_axis.1);
        let towards = -(dx * 2.38 + dy * 1.79) / 2.38f64.hypot(1.79);
        assert!(
            towards > 0.0,
            "the corner's image moved away from the centre: ({dx}, {dy}) µm"
        );
        let expected_um = (a.w311_waves + a.w131_waves) * 0.78 * 2.0 * camera.working_f_number();
        assert!(
            (towards - expected_um).abs() < 0.03 * expected_um,
            "{towards} µm towards the centre, {expected_um} µm expected"
        );
        // Sideways, nothing.
        let across = (dx * 1.79 - dy * 2.38) / 2.38f64.hypot(1.79);
        assert!(across.abs() < 0.01 * expected_um, "{across} µm sideways");
    }

    #[test]
    fn a_zernike_table_of_the_thin_lens_is_the_thin_lens() {
        // The thin lens's field terms at three image heights written as Fringe terms, as a lens design program would
        // export them (field along +y, t = ρ sin θ): W222·t² + W220·ρ² = (W220 + W222/2)·ρ² − (W222/2)·ρ²cos 2θ with
        // ρ² = (Z4 + 1)/2 and Z5 = ρ²cos 2θ, so Z4 = (W220 + W222/2)/2, Z5 = −W222/2; W131·ρ²t + W311·t with
        // Z3 = ρ sin θ and Z8 = (3ρ² − 2)ρ sin θ: Z8 = W131/3, Z3 = W311 + 2W131/3. An on-axis defocus row is added
        // to every row, which the table takes off.
        let thin = with_field("0 mm");
        let d = 21.5 * MM_PER_IN;
        let m = thin.magnification(d).unwrap();
        let heights = [0.0, 1.5, 3.0];
        let rows: Vec<Vec<f64>> = heights
            .iter()
            .map(|&h: &f64| {
                let (a, _) = thin.field_aberrations(d, (0.0, h / m)).unwrap();
                vec![
                    0.0,
                    0.0,
                    a.w311_waves + 2.0 * a.w131_waves / 3.0,
                    0.3 + (a.w220_waves + a.w222_waves / 2.0) / 2.0,
                    -a.w222_waves / 2.0,
                    0.0,
                    0.0,
                    a.w131_waves / 3.0,
                ]
            })
            .collect();
        let mut spec = CameraSpec::traditional();
        spec.lens.field = Some(FieldSpec {
            model: FieldModel::ZernikeTable,
            ordering: Some(ZernikeOrdering::Fringe),
            field_heights: heights.iter().map(|h| format!("{h} mm")).collect(),
            coefficients_waves: rows,
            ..FieldSpec::thin_lens()
        });
        let table = Camera::from_spec(&spec).unwrap();
        // At the table's points, along +y and at 30° (the table turned), the phases agree up to piston.
        for (h, azimuth) in [(1.5, 90f64), (3.0, 90.0), (3.0, 30.0), (0.0, 0.0)] {
            let field = (
                h / m * azimuth.to_radians().cos(),
                h / m * azimuth.to_radians().sin(),
            );
            let (a, b) = (
                thin.pupil_phase_at(d, field).unwrap(),
                table.pupil_phase_at(d, field).unwrap(),
            );
            for &(x, y) in &[(0.3, 0.4), (-0.6, 0.2), (0.1, -0.9), (0.7, 0.0)] {
                let (da, db) = (
                    a.waves(x, y) - a.waves(0.0, 0.0),
                    b.waves(x, y) - b.waves(0.0, 0.0),
                );
                assert!(
                    (da - db).abs() < 1e-9,
                    "{h} mm at {azimuth}°, ({x}, {y}): {da} vs {db}"
                );
            }
        }
        // Between the points the table is linear in height: at 2.25 mm, the mean of 1.5 and 3 mm's coefficients.
        let mid = table.pupil_phase_at(d, (0.0, 2.25 / m)).unwrap();
        let (lo, hi) = (
            table.pupil_phase_at(d, (0.0, 1.5 / m)).unwrap(),
            table.pupil_phase_at(d, (0.0, 3.0 / m)).unwrap(),
        );
        let rel = |p: &PupilPhase| p.waves(0.7, 0.0) - p.waves(0.0, 0.0);
        assert!((rel(&mid) - (rel(&lo) + rel(&hi)) / 2.0).abs() < 1e-9);
        // A table that does not start on the axis, or has the wrong number of rows, is refused by field.
        let mut bad = spec.clone();
        bad.lens.field.as_mut().unwrap().field_heights[0] = "0.5 mm".into();
        let e = Camera::from_spec(&bad).unwrap_err().to_string();
        assert!(e.starts_with("lens.field.field_heights"), "{e}");
        let mut bad = spec.clone();
        bad.lens.field.as_mut().unwrap().coefficients_waves.pop();
        let e = Camera::from_spec(&bad).unwrap_err().to_string();
        assert!(e.starts_with("lens.field.coefficients_waves"), "{e}");
        let mut bad = spec.clone();
        bad.lens.field.as_mut().unwrap().coefficients_waves[1][2] = f64::NAN;
        let e = Camera::from_spec(&bad).unwrap_err().to_string();
        assert!(e.starts_with("lens.field.coefficients_waves[1]"), "{e}");
        let mut bad = spec.clone();
        bad.lens.field.as_mut().unwrap().clear_aperture = Some("16 mm".into());
        let e = Camera::from_spec(&bad).unwrap_err().to_string();
        assert!(e.starts_with("lens.field.model"), "{e}");
        let mut bad = spec;
        bad.lens.field.as_mut().unwrap().ordering = None;
        let e = Camera::from_spec(&bad).unwrap_err().to_string();
        assert!(e.starts_with("lens.field.ordering"), "{e}");
    }
}
