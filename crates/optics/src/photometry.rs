//! The light of a capture: electrons a pixel collects from the scene. An illuminator gives the eye an irradiance E
//! (falling as 1/d² from a source beside the lens); a Lambertian surface of reflectance R has radiance L = E·R/π;
//! the lens forms an image of irradiance π·L·τ/(4·N_w²) on axis (the camera equation, paraxial, N_w the working
//! F-number); a pixel of area A collects it for the exposure t and converts photons of energy h·c/λ with quantum
//! efficiency η. A scene value of 1 is a surface of reflectance `white_reflectance`.

use crate::error::{positive, within, Result};
use crate::spec::{Falloff, IlluminationSpec, SensorSpec};
use crate::units::parse_length_mm;

/// Planck's constant × the speed of light, J·m (CODATA 2018, exact).
const HC_J_M: f64 = 6.626_070_15e-34 * 299_792_458.0;

/// A camera's photometric model, checked: the sensor's noise parameters and the scene's light.
#[derive(Debug, Clone, PartialEq)]
pub struct Photometry {
    pub full_well_e: f64,
    pub read_noise_e: f64,
    pub dark_current_e_per_s: f64,
    pub quantum_efficiency: f64,
    /// Irradiance at the eye at `reference_distance_mm`, W/m².
    pub irradiance_w_per_m2: f64,
    pub reference_distance_mm: f64,
    pub falloff: Falloff,
    pub exposure_s: f64,
    pub white_reflectance: f64,
    pub lens_transmission: f64,
    /// A fixed ADC full scale, e⁻, or `None` for the automatic gain ([`Photometry::adc_full_scale_e`]).
    pub fixed_full_scale_e: Option<f64>,
    /// The corneal reflection ([`Photometry::glint_white_mm2`]): the cornea's specular reflectance (0 for none),
    /// its radius, and the source's lateral offset and apparent diameter, mm.
    pub cornea_reflectance: f64,
    pub cornea_radius_mm: f64,
    pub source_offset_mm: f64,
    pub source_diameter_mm: f64,
}

/// A length field (a number and a unit), mm: finite, > 0 (or ≥ 0 with `zero_ok`), at most 10 m.
fn length(field: &str, text: &str, zero_ok: bool) -> Result<f64> {
    let mm = parse_length_mm(field, text, None)?;
    if zero_ok {
        within(field, mm, 0.0, 10_000.0, " mm")
    } else {
        positive(field, mm)?;
        within(field, mm, 0.0, 10_000.0, " mm")
    }
}

/// A fraction in (0, 1].
fn fraction(field: &str, v: f64) -> Result<f64> {
    positive(field, v)?;
    within(field, v, 0.0, 1.0, "")
}

impl Photometry {
    /// Checks a camera file's `[sensor]` noise parameters and `[illumination]`; every error names its field.
    pub fn from_spec(sensor: &SensorSpec, light: &IlluminationSpec) -> Result<Self> {
        let reference = "illumination.reference_distance";
        Ok(Self {
            full_well_e: positive("sensor.full_well_e", sensor.full_well_e)?,
            read_noise_e: within("sensor.read_noise_e", sensor.read_noise_e, 0.0, 1e6, " e⁻")?,
            dark_current_e_per_s: within(
                "sensor.dark_current_e_per_s",
                sensor.dark_current_e_per_s,
                0.0,
                1e9,
                " e⁻/s",
            )?,
            quantum_efficiency: fraction("sensor.quantum_efficiency", sensor.quantum_efficiency)?,
            irradiance_w_per_m2: 10.0
                * positive(
                    "illumination.irradiance_mw_per_cm2",
                    light.irradiance_mw_per_cm2,
                )?,
            reference_distance_mm: positive(
                reference,
                parse_length_mm(reference, &light.reference_distance, None)?,
            )?,
            falloff: light.falloff,
            exposure_s: 1e-3 * positive("illumination.exposure_ms", light.exposure_ms)?,
            white_reflectance: fraction("illumination.white_reflectance", light.white_reflectance)?,
            lens_transmission: fraction("illumination.lens_transmission", light.lens_transmission)?,
            fixed_full_scale_e: sensor
                .adc_full_scale_e
                .map(|v| positive("sensor.adc_full_scale_e", v))
                .transpose()?,
            cornea_reflectance: within(
                "illumination.cornea_reflectance",
                light.cornea_reflectance,
                0.0,
                0.5,
                "",
            )?,
            // Human corneas are 7–9 mm; the bounds only refuse what is not an eye.
            cornea_radius_mm: within(
                "illumination.cornea_radius",
                length("illumination.cornea_radius", &light.cornea_radius, false)?,
                3.0,
                20.0,
                " mm",
            )?,
            source_offset_mm: length("illumination.source_offset", &light.source_offset, true)?,
            // An illuminator up to a metre across (a ring light or a lit panel).
            source_diameter_mm: within(
                "illumination.source_diameter",
                length(
                    "illumination.source_diameter",
                    &light.source_diameter,
                    false,
                )?,
                0.0,
                1000.0,
                " mm",
            )?,
        })
    }

    /// The corneal reflection's flux, as the area (mm²) of a scene white that reflects as much light towards the
    /// lens: F = R_c·π·(r/2)²/R_white. The cornea, a convex mirror of radius r (focal length r/2), images a source of
    /// intensity I at distance d into a virtual image of area A·(r/2d)² and radiance R_c·I/A, so it sends the lens
    /// R_c·I·(r/2)²/d²; a white of area S under the same source's irradiance I/d² sends R_white·(I/d²)·S/π. Both fall
    /// as 1/d², so F holds at every distance: 3.62 mm² for the defaults (the light of a white disc 2.1 mm across,
    /// concentrated in a spot some 30 µm wide; domain notes, "Corneal specular reflection").
    pub fn glint_white_mm2(&self) -> f64 {
        let focal_mm = self.cornea_radius_mm / 2.0;
        self.cornea_reflectance * std::f64::consts::PI * focal_mm * focal_mm
            / self.white_reflectance
    }

    /// The corneal reflection's lateral offset from the corneal apex as the camera sees it, mm (towards the source):
    /// the mirror's normal bisects the directions to the lens and to the source, so r·sin(θ/2), θ = atan(offset/d).
    pub fn glint_offset_mm(&self, distance_mm: f64) -> f64 {
        let theta = (self.source_offset_mm / distance_mm).atan();
        self.cornea_radius_mm * (theta / 2.0).sin()
    }

    /// The corneal reflection's diameter, mm: the source's apparent diameter × the mirror's magnification (r/2)/d.
    pub fn glint_diameter_mm(&self, distance_mm: f64) -> f64 {
        self.source_diameter_mm * self.cornea_radius_mm / 2.0 / distance_mm
    }

    /// Irradiance at the eye at `distance_mm`, W/m²: E_ref·(d_ref/d)² for a source beside the lens.
    pub fn irradiance_at_w_per_m2(&self, distance_mm: f64) -> f64 {
        match self.falloff {
            Falloff::InverseSquare => {
                self.irradiance_w_per_m2 * (self.reference_distance_mm / distance_mm).powi(2)
            }
            Falloff::None => self.irradiance_w_per_m2,
        }
    }

    /// Mean photo-electrons a pixel of `pixel_area_um2` collects from a scene value of 1 at `distance_mm`, through
    /// a lens of working F-number `working_f_number` at `wavelength_nm`: E_img = π·(E·R/π)·τ/(4·N_w²) = E·R·τ/(4·N_w²),
    /// times A·t·η·λ/(h·c).
    pub fn white_electrons(
        &self,
        distance_mm: f64,
        working_f_number: f64,
        pixel_area_um2: f64,
        wavelength_nm: f64,
    ) -> f64 {
        let e_image = self.irradiance_at_w_per_m2(distance_mm)
            * self.white_reflectance
            * self.lens_transmission
            / (4.0 * working_f_number * working_f_number);
        let joules = e_image * pixel_area_um2 * 1e-12 * self.exposure_s;
        joules * wavelength_nm * 1e-9 / HC_J_M * self.quantum_efficiency
    }

    /// Electrons at the ADC's full scale, given what a scene value of 1 gives in this capture: the fixed full
    /// scale, or (automatic gain control, set per frame) that white level; never beyond the full well. The gain
    /// changes quantisation and clipping, not the photons: shot noise follows the light either way.
    pub fn adc_full_scale_e(&self, white_e: f64) -> f64 {
        self.fixed_full_scale_e
            .unwrap_or(white_e)
            .min(self.full_well_e)
    }

    /// Mean dark electrons per pixel over the exposure.
    pub fn dark_electrons(&self) -> f64 {
        self.dark_current_e_per_s * self.exposure_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::CameraSpec;

    fn preset() -> Photometry {
        let spec = CameraSpec::traditional();
        Photometry::from_spec(&spec.sensor, &spec.illumination).unwrap()
    }

    #[test]
    fn electrons_follow_the_camera_equation() {
        // By hand: 10 W/m² × 0.33 × 0.9 / (4 × 3.853²) = 0.05003 W/m² on the sensor; × 21.62 µm² × 10 ms
        // = 1.082e-14 J; × 780 nm / (h·c) = 4.246e4 photons; × QE 0.18 = 7,644 e⁻.
        let p = preset();
        let e = p.white_electrons(21.5 * 25.4, 3.853, 4.65 * 4.65, 780.0);
        let by_hand =
            10.0 * 0.33 * 0.9 / (4.0 * 3.853f64.powi(2)) * 4.65 * 4.65e-12 * 0.01 * 780e-9
                / (6.62607015e-34 * 299792458.0)
                * 0.18;
        assert!((e / by_hand - 1.0).abs() < 1e-12);
        assert!((e - 7643.5).abs() < 1.0, "{e}");
        // Twice the F-number, a quarter of the light; 28 in instead of 21.5 in, (21.5/28)² of it.
        let slow = p.white_electrons(21.5 * 25.4, 2.0 * 3.853, 4.65 * 4.65, 780.0);
        assert!((slow / e - 0.25).abs() < 1e-12);
        let far = p.white_electrons(28.0 * 25.4, 3.853, 4.65 * 4.65, 780.0);
        assert!((far / e - (21.5f64 / 28.0).powi(2)).abs() < 1e-12);
        let flat = Photometry {
            falloff: Falloff::None,
            ..p.clone()
        };
        assert!(
            (flat.white_electrons(28.0 * 25.4, 3.853, 4.65 * 4.65, 780.0) / e - 1.0).abs() < 1e-12
        );
        assert!((p.dark_electrons() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn bad_values_are_refused_with_the_field() {
        let spec = CameraSpec::traditional();
        let check = |edit: &dyn Fn(&mut CameraSpec), field: &str| {
            let mut s = spec.clone();
            edit(&mut s);
            let e = Photometry::from_spec(&s.sensor, &s.illumination)
                .unwrap_err()
                .to_string();
            assert!(e.contains(field), "{e}");
        };
        check(&|s| s.sensor.full_well_e = -1.0, "sensor.full_well_e");
        check(&|s| s.sensor.read_noise_e = f64::NAN, "sensor.read_noise_e");
        check(
            &|s| s.sensor.quantum_efficiency = 1.5,
            "sensor.quantum_efficiency",
        );
        check(
            &|s| s.illumination.exposure_ms = 0.0,
            "illumination.exposure_ms",
        );
        check(
            &|s| s.illumination.irradiance_mw_per_cm2 = f64::NAN,
            "illumination.irradiance_mw_per_cm2",
        );
        check(
            &|s| s.illumination.white_reflectance = 0.0,
            "illumination.white_reflectance",
        );
        check(
            &|s| s.illumination.reference_distance = "-3 in".into(),
            "illumination.reference_distance",
        );
    }
}
