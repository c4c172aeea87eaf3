//! Monte Carlo tolerancing: the design's depth of field when the mask's sag is scaled (fabrication), the mask is
//! decentred (assembly) and the focus is off (set-up), drawn per seed, each sample run through the same
//! experiment as `wfiris simulate`.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;
use wfiris_optics::range::parse_distances_mm;
use wfiris_optics::spec::CameraSpec;
use wfiris_optics::units::{format_length, parse_length_mm, LengthUnit, MM_PER_IN};
use wfiris_optics::Camera;

use crate::config::ToleranceConfig;
use crate::error::DesignError;
use crate::optimize::sample_normal;
use crate::progress::Progress;
use crate::task::{Task, TaskSummary};

/// One perturbed camera and its result.
#[derive(Debug, Clone, Serialize)]
pub struct Sample {
    pub sag_scale: f64,
    pub decenter_um: (f64, f64),
    pub focus_error_in: f64,
    pub result: TaskSummary,
}

#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The unperturbed design in the same experiment.
    pub nominal: TaskSummary,
    pub samples: Vec<Sample>,
    pub dof_median_in: f64,
    pub dof_min_in: f64,
    /// Share of samples whose depth of field is at least 90 % of the nominal one.
    pub yield_90: f64,
}

/// The spec with its mask's sag scaled, the mask decentred and the focus distance moved.
pub fn perturb(
    spec: &CameraSpec,
    sag_scale: f64,
    decenter_um: (f64, f64),
    focus_error_in: f64,
) -> Result<CameraSpec, DesignError> {
    let mut s = spec.clone();
    if let Some(m) = s.mask.as_mut() {
        m.coefficients.iter_mut().for_each(|c| *c *= sag_scale);
        m.decenter = vec![
            format!("{} um", decenter_um.0),
            format!("{} um", decenter_um.1),
        ];
    }
    let focus_mm = parse_length_mm("lens.focus_distance", &s.lens.focus_distance, None)?;
    s.lens.focus_distance = format_length(
        focus_mm + focus_error_in * MM_PER_IN,
        LengthUnit::Millimetre,
    );
    Ok(s)
}

pub fn run(
    spec: &CameraSpec,
    cfg: &ToleranceConfig,
    task: &Task,
    seed: u64,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Report, DesignError> {
    let distances = parse_distances_mm("tolerance.distances", &cfg.distances, LengthUnit::Inch)?;
    let nominal = TaskSummary::of(&task.run(&Camera::from_spec(spec)?, &distances, cfg.trials)?);
    let mut rng = Pcg64::seed_from_u64(seed ^ 0x70_1E_8A_4C);
    let mut samples = Vec::with_capacity(cfg.samples);
    for i in 0..cfg.samples {
        progress(Progress {
            stage: "tolerancing",
            done: i,
            total: cfg.samples,
            best_merit: f64::NAN,
        });
        let sag_scale = 1.0 + cfg.sag_scale * rng.gen_range(-1.0..=1.0);
        let decenter_um = (
            cfg.decenter_um * sample_normal(&mut rng),
            cfg.decenter_um * sample_normal(&mut rng),
        );
        let focus_error_in = cfg.focus_in * rng.gen_range(-1.0..=1.0);
        let camera = Camera::from_spec(&perturb(spec, sag_scale, decenter_um, focus_error_in)?)?;
        samples.push(Sample {
            sag_scale,
            decenter_um,
            focus_error_in,
            result: TaskSummary::of(&task.run(&camera, &distances, cfg.trials)?),
        });
    }
    let mut dofs: Vec<f64> = samples.iter().map(|s| s.result.dof_in).collect();
    dofs.sort_by(f64::total_cmp);
    let dof_median_in = if dofs.is_empty() {
        nominal.dof_in
    } else {
        dofs[dofs.len() / 2]
    };
    let yield_90 = dofs.iter().filter(|&&d| d >= 0.9 * nominal.dof_in).count() as f64
        / dofs.len().max(1) as f64;
    Ok(Report {
        dof_min_in: dofs.first().copied().unwrap_or(nominal.dof_in),
        dof_median_in,
        yield_90,
        nominal,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perturbed_camera_has_the_scaled_moved_mask_and_the_shifted_focus() {
        let spec = CameraSpec::wfc_cubic();
        let p = perturb(&spec, 1.05, (30.0, -10.0), 0.5).unwrap();
        let camera = Camera::from_spec(&p).unwrap();
        let nominal = Camera::from_spec(&spec).unwrap();
        assert!((camera.focus_distance_mm() - nominal.focus_distance_mm() - 12.7).abs() < 1e-6);
        // The sag at a point equals the nominal sag ×1.05 at the point moved back by the decentre.
        let r_mm = nominal.epd_mm() / 2.0;
        let (x, y) = (0.4, -0.3);
        let moved = camera.mask_sag_um(x, y);
        let want = 1.05 * nominal.mask_sag_um(x - 0.030 / r_mm, y + 0.010 / r_mm);
        assert!((moved - want).abs() < 1e-6, "{moved} vs {want}");
    }
}
