//! The merit function (lower is better), evaluated from the integrated OTF at each design distance and field point
//! (along fx, and along fy where the two can differ: astigmatism, coma, a non-separable mask):
//!
//! - main term: the soft minimum of the system MTF (optics × pixel, before decoding) over the iris code's band, the
//!   distance range and the field — what the decoding filter cannot restore (paper Sec. 5.B);
//! - the OTF phase after decoding beyond ±limit up to `phase_max_lpmm` (paper Fig. 20), less its linear part (an
//!   image shift) by default, with the decoding filters designed as `bank3` designs them (1-D MMSE along fx from
//!   the axis' OTF, the same signal and noise model) and applied at every field point, as the decoder does;
//! - the geometric RMS spot radius beyond its bound (the specular reflection grows with the PSF);
//! - ln(noise gain) of the filters and the decoded MTF's overshoot above 1.05 (ringing artefacts);
//! - fabrication: sag peak-to-valley and slope beyond their limits.

use num_complex::Complex64;
use rayon::prelude::*;
use serde::Serialize;
use wfiris_capture::{capture_engine_over, Detector};
use wfiris_decode::bank::{ranges_mm, serving};
use wfiris_decode::reflection::spread_evenly;
use wfiris_decode::{FilterDesign, Wiener, BANK3_RANGES_IN};
use wfiris_optics::range::parse_distances_mm;
use wfiris_optics::spec::{CameraSpec, MaskKind, MaskSpec, MaskUnit, SensorSpec};
use wfiris_optics::units::LengthUnit;
use wfiris_optics::{Camera, Material, PsfEngine, PupilPhase};

use crate::config::{DesignConfig, MeritConfig};
use crate::error::DesignError;
use crate::otf::PupilModel;
use crate::spill::{spill, Spill};

/// Frequencies of the evaluation grid between 0 and the pixel Nyquist frequency.
const GRID: usize = 24;

/// The merit of a mask no camera file may hold (finite, so that the optimiser's arithmetic stays finite).
pub const INFEASIBLE_MERIT: f64 = 1e300;

/// The merit's parts, for reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Terms {
    /// Smallest system MTF (optics × pixel) over the band and the range.
    pub min_mtf: f64,
    pub softmin_mtf: f64,
    /// Mean squared excess of |decoded OTF phase| over the limit, rad².
    pub phase_excess: f64,
    /// Largest |decoded OTF phase| up to `phase_max_lpmm` over the range, rad.
    pub max_phase_rad: f64,
    /// The same, after removing each distance's linear phase (an image shift) when the merit does.
    pub max_residual_phase_rad: f64,
    pub max_rms_spot_um: f64,
    /// The corneal reflection's clipped area, and its part outside the pupil, mm² at the eye: the largest over the
    /// distances the merit checks ([`crate::spill`]).
    pub max_clipped_mm2: f64,
    pub max_spill_mm2: f64,
    /// Largest white-noise gain of the decoding filters (1-D estimate along fx).
    pub noise_gain: f64,
    pub overshoot: f64,
    pub pv_sag_um: f64,
    pub max_slope_mrad: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evaluation {
    pub merit: f64,
    pub terms: Terms,
}

impl Evaluation {
    /// The evaluation of a mask no camera file may hold: [`INFEASIBLE_MERIT`], every term 0.
    fn infeasible() -> Self {
        Self {
            merit: INFEASIBLE_MERIT,
            terms: Terms {
                min_mtf: 0.0,
                softmin_mtf: 0.0,
                phase_excess: 0.0,
                max_phase_rad: 0.0,
                max_residual_phase_rad: 0.0,
                max_rms_spot_um: 0.0,
                max_clipped_mm2: 0.0,
                max_spill_mm2: 0.0,
                noise_gain: 0.0,
                overshoot: 0.0,
                pv_sag_um: 0.0,
                max_slope_mrad: 0.0,
            },
        }
    }
}

/// A design problem: the lens, the family, the distances and everything the merit needs, prepared once.
pub struct Problem {
    base: CameraSpec,
    camera: Camera,
    kind: MaskKind,
    terms: Vec<usize>,
    material: Material,
    sag_um_per_wave: f64,
    pub distances_mm: Vec<f64>,
    /// The field points the merit samples besides the axis, object mm at each distance (empty where the base lens
    /// models no field aberrations: its PSF is the axis' everywhere).
    field_mm: Vec<Vec<(f64, f64)>>,
    /// For each distance, the bank filters that serve it (ties: several; the first is applied), and those designed
    /// over it: the same where it lies within the bank's span (18–28 in: the distances the decoder designs its
    /// filters over, `--design-distances-in`), none beyond, where the ends filter serves without being designed for.
    groups: Vec<Vec<usize>>,
    design_groups: Vec<Vec<usize>>,
    freqs_lpmm: Vec<f64>,
    band: Vec<usize>,
    phase_upto: usize,
    texture: Vec<f64>,
    pixel: Vec<f64>,
    noise: f64,
    /// The capture's detector, and the distances the reflection's spill is checked at.
    detector: Detector,
    reflection_mm: Vec<f64>,
    /// The capture's PSF engine for the start mask at those distances (a candidate it would alias gets its own).
    spill_engine: Option<PsfEngine>,
    cfg: MeritConfig,
    /// For non-separable masks: an FFT PSF engine (the integrated OTF's 2-D quadrature would cost seconds).
    engine: Option<PsfEngine>,
}

impl Problem {
    pub fn new(cfg: &DesignConfig) -> Result<Self, DesignError> {
        cfg.validate()?;
        let mut base = CameraSpec::resolve(&cfg.base)?;
        base.mask = None;
        if let Some(name) = &cfg.sensor {
            base = base.with_sensor(&SensorSpec::preset(name)?);
        }
        let camera = Camera::from_spec(&base)?;
        let distances_mm =
            parse_distances_mm("range.distances", &cfg.range.distances, LengthUnit::Inch)?;
        for &d in &distances_mm {
            camera.check_distance(d)?;
        }
        let field_mm = distances_mm
            .iter()
            .map(|&d| field_points_mm(&camera, d, &cfg.range.field))
            .collect::<Result<_, _>>()?;
        let material = Material::parse("mask.material", &cfg.mask.material)?;
        let sag_um_per_wave = material.waves_to_sag_um(1.0, camera.wavelength_nm());
        let bank = ranges_mm(&BANK3_RANGES_IN);
        let groups = distances_mm.iter().map(|&d| serving(&bank, d)).collect();
        let span = bank
            .iter()
            .flatten()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &(a, b)| {
                (lo.min(a), hi.max(b))
            });
        let design_groups = distances_mm
            .iter()
            .map(|&d| {
                if d >= span.0 - 1e-6 && d <= span.1 + 1e-6 {
                    serving(&bank, d)
                } else {
                    Vec::new()
                }
            })
            .collect();
        let pitch_mm = camera.sensor().pitch_um * 1e-3;
        let nyquist = 0.5 / pitch_mm;
        let freqs_lpmm: Vec<f64> = (0..=GRID)
            .map(|i| nyquist * i as f64 / GRID as f64)
            .collect();
        let m = &cfg.merit;
        let band = (0..=GRID)
            .filter(|&i| {
                freqs_lpmm[i] >= m.band_lpmm[0] - 1e-9 && freqs_lpmm[i] <= m.band_lpmm[1] + 1e-9
            })
            .collect::<Vec<_>>();
        let band = if band.is_empty() {
            // A band narrower than the grid step: its nearest grid frequency.
            let mid = 0.5 * (m.band_lpmm[0] + m.band_lpmm[1]);
            vec![((mid / nyquist * GRID as f64).round() as usize).clamp(1, GRID)]
        } else {
            band
        };
        let phase_upto = (0..=GRID)
            .filter(|&i| freqs_lpmm[i] <= m.phase_max_lpmm + 1e-9)
            .count();
        let filter = FilterDesign::default();
        let texture = freqs_lpmm
            .iter()
            .map(|f| filter.texture_power((f * pitch_mm).powi(2)))
            .collect();
        let pixel = freqs_lpmm.iter().map(|&f| camera.pixel_mtf(f)).collect();
        // The noise of the camera's own light at its focus distance (its `[illumination]` and `[sensor]`).
        let detector = Detector::default().for_camera(&camera);
        let sigma = filter.noise_sigma(
            &detector,
            &wfiris_capture::Exposure::of(&camera, camera.focus_distance_mm()),
        );
        // 256 pupil samples keep the phase step below half a wave for the range's defocus and a few waves of
        // Zernike terms; Q = 2 samples the PSF at Nyquist.
        let engine = if cfg.mask.kind == MaskKind::Zernike {
            Some(PsfEngine::new(
                256,
                2.0,
                camera.wavelength_nm() * 1e-3,
                camera.working_f_number(),
            )?)
        } else {
            None
        };
        let reflection_mm = spread_evenly(&distances_mm, m.reflection_points);
        let mut problem = Self {
            base,
            camera,
            kind: cfg.mask.kind,
            terms: cfg.mask.terms.clone(),
            material,
            sag_um_per_wave,
            distances_mm,
            field_mm,
            groups,
            design_groups,
            freqs_lpmm,
            band,
            phase_upto,
            texture,
            pixel,
            noise: sigma * sigma,
            detector,
            reflection_mm,
            spill_engine: None,
            cfg: cfg.merit.clone(),
            engine,
        };
        // The capture's engine for the start mask with its coefficients half as large again, so that most
        // candidates fit it.
        if !problem.reflection_mm.is_empty() {
            let roomy: Vec<f64> = cfg.mask.start_waves.iter().map(|c| 1.5 * c).collect();
            problem.spill_engine = problem.candidate(&roomy).ok().and_then(|c| {
                capture_engine_over(&c, &problem.detector, &problem.reflection_mm).ok()
            });
        }
        Ok(problem)
    }

    /// The camera the mask is designed for (without a mask).
    pub fn base_camera(&self) -> &Camera {
        &self.camera
    }

    /// The full coefficient vector of the family for `params` (one value per free term), waves at the lens
    /// wavelength.
    pub fn coefficients(&self, params: &[f64]) -> Vec<f64> {
        let len = self.terms.iter().max().map_or(0, |&t| t + 1);
        let mut c = vec![0.0; len];
        for (&t, &p) in self.terms.iter().zip(params) {
            // Zernike: Noll index j lives at position j − 1.
            let at = if self.kind == MaskKind::Zernike {
                t - 1
            } else {
                t
            };
            c[at] = p;
        }
        if self.kind == MaskKind::Zernike {
            c.truncate(len - 1);
        }
        c
    }

    /// The mask of `params` as a camera file gives it: waves at the lens wavelength, the coefficients rounded to
    /// 1e-6 wave when `rounded` (for the file written out).
    fn mask_spec(&self, params: &[f64], rounded: bool) -> MaskSpec {
        let round = |c: f64| if rounded { (c * 1e6).round() / 1e6 } else { c };
        MaskSpec {
            kind: self.kind,
            coefficients: self.coefficients(params).into_iter().map(round).collect(),
            unit: MaskUnit::Waves,
            reference_wavelength_nm: Some(self.camera.wavelength_nm()),
            material: self.material.name().to_string(),
            decenter: Vec::new(),
        }
    }

    /// The base camera carrying the mask of `params`; an error for coefficients no camera file may hold (beyond
    /// [`wfiris_optics::camera::MAX_ABERRATION_WAVES`], where the optimiser can step).
    pub fn candidate(&self, params: &[f64]) -> Result<Camera, DesignError> {
        Ok(self.camera.with_mask(Some(self.mask_spec(params, false)))?)
    }

    /// The designed camera's file.
    pub fn camera_spec(&self, params: &[f64], name: &str, description: &str) -> CameraSpec {
        let mut spec = self.base.clone();
        spec.name = name.to_string();
        spec.description = description.to_string();
        spec.mask = Some(self.mask_spec(params, true));
        spec
    }

    /// The system OTF (optics × pixel) along fx at each grid frequency, for each distance, on the axis: integrated
    /// directly ([`PupilModel::otf_x`]), or through the FFT PSF engine for a non-separable mask.
    pub fn system_otf(&self, camera: &Camera) -> Vec<Vec<Complex64>> {
        self.distances_mm
            .par_iter()
            .map(|&d| self.otf_curves(&camera.pupil_phase(d).expect("distances checked"), false))
            .map(|mut c| c.swap_remove(0))
            .collect()
    }

    /// Every system OTF the merit judges at each distance: the axis' along fx first (the one the decoding filters
    /// are designed from), then along fy where it can differ, then each field point's along fx and fy.
    pub fn field_otfs(&self, camera: &Camera) -> Vec<Vec<Vec<Complex64>>> {
        self.distances_mm
            .par_iter()
            .zip(&self.field_mm)
            .map(|(&d, points)| {
                let mut curves =
                    self.otf_curves(&camera.pupil_phase(d).expect("distances checked"), true);
                for &xy in points {
                    let phase = camera.pupil_phase_at(d, xy).expect("field points checked");
                    curves.extend(self.otf_curves(&phase, true));
                }
                curves
            })
            .collect()
    }

    /// The system OTF of `phase` along fx and, with `both` and where it can differ, along fy.
    fn otf_curves(&self, phase: &PupilPhase, both: bool) -> Vec<Vec<Complex64>> {
        let fc = self.camera.cutoff_lpmm();
        let times_pixel = |h: Vec<Complex64>| -> Vec<Complex64> {
            h.iter().zip(&self.pixel).map(|(h, &p)| h * p).collect()
        };
        match &self.engine {
            Some(engine) => {
                let psf = engine.psf(phase);
                let mut out = vec![times_pixel(psf.otf_x(&self.freqs_lpmm))];
                if both {
                    out.push(times_pixel(psf.otf_along([0.0, 1.0], &self.freqs_lpmm)));
                }
                out
            }
            None => {
                let pupil = PupilModel::new(phase.clone());
                let along = |f: &dyn Fn(f64) -> Complex64| {
                    times_pixel(self.freqs_lpmm.iter().map(|&v| f(2.0 * v / fc)).collect())
                };
                let mut out = vec![along(&|s| pupil.otf_x(s))];
                if both && pupil.is_anisotropic() {
                    let transposed = pupil.transposed();
                    out.push(along(&|s| transposed.otf_x(s)));
                }
                out
            }
        }
    }

    pub fn freqs_lpmm(&self) -> &[f64] {
        &self.freqs_lpmm
    }

    /// The 1-D MMSE decoding filter of each bank group, from the system OTFs `h` — decode's [`Wiener`] gain over
    /// the distances of the bank's span the group serves, equal weights, as bank3's 2-D filters are designed over the
    /// decoder's design distances.
    pub fn filters(&self, h: &[Vec<Complex64>]) -> Vec<Vec<Complex64>> {
        (0..BANK3_RANGES_IN.len())
            .map(|g| {
                let members: Vec<usize> = (0..h.len())
                    .filter(|&k| self.design_groups[k].contains(&g))
                    .collect();
                (0..=GRID)
                    .map(|i| {
                        if members.is_empty() {
                            return Complex64::new(1.0, 0.0);
                        }
                        let w = 1.0 / members.len() as f64;
                        let mut sum = Wiener::default();
                        for &k in &members {
                            sum.add(h[k][i], w, self.texture[i]);
                        }
                        sum.gain(self.noise)
                    })
                    .collect()
            })
            .collect()
    }

    /// Each distance's curves ([`Problem::field_otfs`]) × its group's filter.
    fn decoded_curves(
        &self,
        curves: &[Vec<Vec<Complex64>>],
        g: &[Vec<Complex64>],
    ) -> Vec<Vec<Complex64>> {
        curves
            .iter()
            .enumerate()
            .flat_map(|(k, ck)| {
                let grp = &g[self.groups[k][0]];
                ck.iter()
                    .map(|h| h.iter().zip(grp).map(|(a, b)| a * b).collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            })
            .collect()
    }

    /// The decoded phase at the grid frequencies up to `phase_max_lpmm` where the decoded MTF is at least 0.02:
    /// unwrapped along frequency and, with `remove_shift`, less its best linear fit through the origin (weighted by
    /// the modulation) — a linear phase is a translation of the image, which segmentation absorbs; what remains
    /// distorts the texture. Returns (grid index, residual phase in (−π, π]).
    pub fn phase_residual(&self, decoded: &[Complex64], remove_shift: bool) -> Vec<(usize, f64)> {
        let mut points: Vec<(usize, f64, f64)> = Vec::new();
        let mut previous = 0.0;
        for (i, v) in decoded.iter().enumerate().take(self.phase_upto).skip(1) {
            if v.norm() < 0.02 {
                continue;
            }
            let mut p = v.arg();
            while p - previous > std::f64::consts::PI {
                p -= std::f64::consts::TAU;
            }
            while p - previous < -std::f64::consts::PI {
                p += std::f64::consts::TAU;
            }
            previous = p;
            points.push((i, p, v.norm()));
        }
        let slope = if remove_shift {
            let f = |i: usize| self.freqs_lpmm[i];
            let num: f64 = points.iter().map(|&(i, p, w)| w * f(i) * p).sum();
            let den: f64 = points.iter().map(|&(i, _, w)| w * f(i) * f(i)).sum();
            if den > 0.0 {
                num / den
            } else {
                0.0
            }
        } else {
            0.0
        };
        points
            .iter()
            .map(|&(i, p, _)| {
                let r = p - slope * self.freqs_lpmm[i];
                (
                    i,
                    r - std::f64::consts::TAU * (r / std::f64::consts::TAU).round(),
                )
            })
            .collect()
    }

    /// The merit of the mask `params` (lower is better); a mask beyond the camera file's limits gets
    /// [`INFEASIBLE_MERIT`], which the optimiser never keeps over a feasible one.
    pub fn evaluate(&self, params: &[f64]) -> Evaluation {
        let Ok(camera) = self.candidate(params) else {
            return Evaluation::infeasible();
        };
        let mask = &camera.mask().expect("a candidate has a mask").phase;
        let m = &self.cfg;
        let curves = self.field_otfs(&camera);
        let h: Vec<Vec<Complex64>> = curves.iter().map(|c| c[0].clone()).collect();
        let g = self.filters(&h);
        let dec = self.decoded_curves(&curves, &g);

        let band: Vec<f64> = curves
            .iter()
            .flatten()
            .flat_map(|hk| self.band.iter().map(move |&i| hk[i].norm()))
            .collect();
        let min_mtf = band.iter().cloned().fold(f64::INFINITY, f64::min);
        let softmin_mtf = if m.softmin_temperature > 0.0 {
            let t = m.softmin_temperature;
            let mean =
                band.iter().map(|v| (-(v - min_mtf) / t).exp()).sum::<f64>() / band.len() as f64;
            min_mtf - t * mean.ln()
        } else {
            min_mtf
        };

        let (mut excess, mut count, mut max_phase, mut max_residual) =
            (0.0, 0usize, 0.0f64, 0.0f64);
        for dk in &dec {
            let residual = self.phase_residual(dk, m.phase_remove_shift);
            for (i, r) in residual {
                max_phase = max_phase.max(dk[i].arg().abs());
                max_residual = max_residual.max(r.abs());
                excess += (r.abs() - m.phase_limit_rad).max(0.0).powi(2);
                count += 1;
            }
        }
        let phase_excess = excess / count.max(1) as f64;

        let noise_gain = g
            .iter()
            .map(|gg| gg.iter().map(|v| v.norm_sqr()).sum::<f64>() / gg.len() as f64)
            .fold(0.0, f64::max);
        let overshoot = dec
            .iter()
            .flat_map(|dk| dk.iter().map(|v| (v.norm() - 1.05).max(0.0)))
            .fold(0.0, f64::max);
        let (fno, lambda_um) = (
            self.camera.working_f_number(),
            self.camera.wavelength_nm() * 1e-3,
        );
        let max_rms_spot_um = self
            .distances_mm
            .iter()
            .zip(&self.field_mm)
            .flat_map(|(&d, points)| {
                let camera = &camera;
                std::iter::once(camera.pupil_phase(d).expect("distances checked")).chain(
                    points.iter().map(move |&xy| {
                        camera.pupil_phase_at(d, xy).expect("field points checked")
                    }),
                )
            })
            .map(|phase| PupilModel::new(phase).rms_spot_radius_um(fno, lambda_um))
            .fold(0.0, f64::max);
        let stats = mask.stats(self.sag_um_per_wave, self.camera.epd_mm() / 2.0, 101);
        let spills: Option<Vec<Spill>> = self
            .reflection_mm
            .par_iter()
            .map(|&d| {
                spill(
                    &camera,
                    self.spill_engine.as_ref(),
                    &self.detector,
                    d,
                    m.reflection_pupil_radius_mm,
                )
                .ok()
            })
            .collect();
        let Some(spills) = spills else {
            // A PSF the capture cannot sample: no camera file should hold it.
            return Evaluation::infeasible();
        };
        let max_clipped_mm2 = spills.iter().map(|s| s.clipped_mm2).fold(0.0, f64::max);
        let max_spill_mm2 = spills.iter().map(|s| s.outside_mm2).fold(0.0, f64::max);

        let over = |v: f64, limit: f64| (v / limit - 1.0).max(0.0).powi(2);
        let merit = -softmin_mtf
            + m.weight_phase * phase_excess
            + m.weight_spot * over(max_rms_spot_um, m.max_rms_spot_um)
            + m.weight_reflection * max_spill_mm2
            + m.weight_noise * noise_gain.max(1e-12).ln()
            + m.weight_overshoot * overshoot * overshoot
            + m.weight_fabrication
                * (over(stats.pv_sag_um, m.max_pv_sag_um)
                    + over(stats.max_slope_mrad, m.max_slope_mrad));
        Evaluation {
            merit,
            terms: Terms {
                min_mtf,
                softmin_mtf,
                phase_excess,
                max_phase_rad: max_phase,
                max_residual_phase_rad: max_residual,
                max_rms_spot_um,
                max_clipped_mm2,
                max_spill_mm2,
                noise_gain,
                overshoot,
                pv_sag_um: stats.pv_sag_um,
                max_slope_mrad: stats.max_slope_mrad,
            },
        }
    }
}

/// The object points (mm, frames upright) imaged at the sensor fractions `field` (of its half-width and
/// half-height) at `distance_mm`, less the axis where its PSF is the plain axis phase's; none where `camera` models
/// no field aberrations.
fn field_points_mm(
    camera: &Camera,
    distance_mm: f64,
    field: &[[f64; 2]],
) -> Result<Vec<(f64, f64)>, DesignError> {
    if !camera.has_field_model() {
        return Ok(Vec::new());
    }
    let m = camera.magnification(distance_mm)?;
    let s = camera.sensor();
    let half_mm = |px: u32| 0.5 * px as f64 * s.pitch_um * 1e-3;
    let mut out = Vec::new();
    for &[fx, fy] in field {
        // The axis is always evaluated; its field point only where the field model changes it there (a lens design's
        // Zernike table at height 0).
        if fx == 0.0
            && fy == 0.0
            && camera.pupil_phase_at(distance_mm, (0.0, 0.0))? == camera.pupil_phase(distance_mm)?
        {
            continue;
        }
        let xy = (fx * half_mm(s.width_px) / m, fy * half_mm(s.height_px) / m);
        camera.pupil_phase_at(distance_mm, xy)?;
        out.push(xy);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mask_beyond_the_camera_files_limits_is_infeasible_not_a_panic() {
        // Found by the hostile sweep: the optimiser stepped from 9999 waves past the 10,000-wave limit.
        let p = Problem::new(&DesignConfig::default()).unwrap();
        let params = [0.0, 10_050.0, 0.0, 0.0, 0.0];
        assert!(p.candidate(&params).is_err());
        assert_eq!(p.evaluate(&params).merit, INFEASIBLE_MERIT);
        assert!(p.evaluate(&[0.0, 19.6, 0.0, 0.0, 0.0]).merit < INFEASIBLE_MERIT);
        // And a start point beyond the limit is refused in the design file.
        let mut cfg = DesignConfig::default();
        let mut twice = cfg.clone();
        twice.mask.terms[1] = twice.mask.terms[0];
        assert!(twice.validate().unwrap_err().to_string().contains("twice"));
        cfg.mask.start_waves[1] = 1e6;
        assert!(cfg
            .validate()
            .unwrap_err()
            .to_string()
            .contains("mask.start_waves"));
    }

    #[test]
    fn a_pure_image_shift_leaves_no_phase_residual() {
        let p = Problem::new(&DesignConfig::default()).unwrap();
        // exp(−i2π f Δx): a shift of Δx = 20 µm, several turns of phase by half the Nyquist frequency.
        let shift_mm = 0.020;
        let decoded: Vec<Complex64> = p
            .freqs_lpmm()
            .iter()
            .map(|f| Complex64::from_polar(0.5, -std::f64::consts::TAU * f * shift_mm))
            .collect();
        let kept = p.phase_residual(&decoded, true);
        assert!(!kept.is_empty());
        assert!(kept.iter().all(|(_, r)| r.abs() < 1e-9), "{kept:?}");
        let raw = p.phase_residual(&decoded, false);
        assert!(raw.iter().any(|(_, r)| r.abs() > 2.0), "{raw:?}");
        // A quadratic phase (a distortion) survives.
        let bent: Vec<Complex64> = p
            .freqs_lpmm()
            .iter()
            .map(|f| Complex64::from_polar(0.5, 1e-3 * f * f))
            .collect();
        assert!(p
            .phase_residual(&bent, true)
            .iter()
            .any(|(_, r)| r.abs() > 0.3));
    }
}

#[cfg(test)]
mod field_tests {
    use super::*;
    use wfiris_optics::spec::FieldSpec;

    /// The default design file on `base`'s lens written to a file (the design file names its base by path).
    fn problem_on(spec: &CameraSpec, tag: &str, sensor: Option<&str>) -> Problem {
        let path =
            std::env::temp_dir().join(format!("wfiris-merit-{}-{tag}.toml", std::process::id()));
        std::fs::write(&path, spec.to_toml()).unwrap();
        let cfg = DesignConfig {
            base: path.display().to_string(),
            sensor: sensor.map(str::to_string),
            ..DesignConfig::default()
        };
        let p = Problem::new(&cfg).unwrap();
        std::fs::remove_file(&path).unwrap();
        p
    }

    #[test]
    fn the_field_is_sampled_only_where_the_lens_changes_over_it() {
        // The presets' lens is corrected over its field: the field points would repeat the axis, so none is kept,
        // and the merit is that of the axis alone.
        let corrected = Problem::new(&DesignConfig::default()).unwrap();
        assert!(corrected.field_mm.iter().all(|p| p.is_empty()));
        let cubic = [0.0, 19.6, 0.0, 0.0, 0.0];
        let curves = corrected.field_otfs(&corrected.candidate(&cubic).unwrap());
        assert!(curves.iter().all(|c| c.len() == 1), "one curve a distance");

        // A thin singlet on the 2/3-in sensor: three field points a distance besides the axis, at the sensor's
        // edges and corner (object mm = sensor mm / m), each along fx and fy.
        let mut spec = CameraSpec::traditional();
        spec.lens.field = Some(FieldSpec::thin_lens());
        let singlet = problem_on(&spec, "singlet", Some("icx285"));
        let camera = singlet.base_camera();
        assert_eq!(camera.sensor().width_px, 1392);
        let d = singlet.distances_mm[4];
        let m = camera.magnification(d).unwrap();
        let corner = singlet.field_mm[4][2];
        assert!((corner.0 * m - 0.5 * 1392.0 * 6.45e-3).abs() < 1e-9);
        assert!((corner.1 * m - 0.5 * 1040.0 * 6.45e-3).abs() < 1e-9);
        let curves = singlet.field_otfs(&singlet.candidate(&cubic).unwrap());
        assert!(curves.iter().all(|c| c.len() == 7), "{}", curves[0].len());
        // The field's astigmatism and curvature cost MTF the axis does not see: the band's minimum over the
        // field is below the axis' alone, and it is the merit's.
        let band_min = |curves: &mut dyn Iterator<Item = &Vec<Complex64>>| {
            curves
                .flat_map(|h| singlet.band.iter().map(move |&i| h[i].norm()))
                .fold(f64::INFINITY, f64::min)
        };
        let axis = band_min(&mut curves.iter().map(|c| &c[0]));
        let field = band_min(&mut curves.iter().flatten());
        assert!(field < axis - 0.01, "{field} vs {axis}");
        assert_eq!(singlet.evaluate(&cubic).terms.min_mtf, field);
    }
}
