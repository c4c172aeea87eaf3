//! The integrated OTF against the FFT optics model (two independent computations of the same physics).

use wfiris_design::otf::PupilModel;
use wfiris_optics::spec::{CameraSpec, FieldSpec, MaskKind, MaskSpec, MaskUnit};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

fn check(camera: &Camera, distances_in: &[f64]) {
    let freqs = [5.0, 10.0, 20.0, 40.0, 60.0, 100.0];
    let fc = camera.cutoff_lpmm();
    for &d_in in distances_in {
        let d = d_in * MM_PER_IN;
        let fft = camera.psf(d).unwrap().otf_x(&freqs);
        let model = PupilModel::new(camera.pupil_phase(d).unwrap());
        for (f, want) in freqs.iter().zip(fft) {
            let got = model.otf_x(2.0 * f / fc);
            assert!(
                (got - want).norm() < 0.005,
                "{} at {d_in} in, {f} lp/mm: {got} vs FFT {want}",
                camera.name()
            );
        }
    }
}

#[test]
fn integrated_otf_matches_the_fft_model_for_the_presets() {
    for name in ["traditional", "wfc-cubic"] {
        check(
            &Camera::preset(name).unwrap(),
            &[18.0, 20.0, 21.5, 24.0, 28.0],
        );
    }
}

#[test]
fn integrated_otf_matches_the_fft_model_for_a_decentred_cubic() {
    let mut spec = CameraSpec::wfc_cubic();
    spec.mask.as_mut().unwrap().decenter = vec!["150 um".into(), "-80 um".into()];
    let camera = Camera::from_spec(&spec).unwrap();
    // The decentre turns f(x) + f(y) into f(x − dx) + f(y − dy): different x and y polynomials.
    let phase = &camera.mask().unwrap().phase;
    let sep = phase.separable().unwrap();
    assert_ne!(sep.coefficients_waves(), sep.y_coefficients_waves());
    check(&camera, &[18.0, 21.5, 28.0]);
    // Its OTF along fy is the transposed phase's along fx: the y polynomial's.
    let fc = camera.cutoff_lpmm();
    let freqs = [5.0, 20.0, 40.0];
    for d_in in [18.0, 24.0] {
        let d = d_in * MM_PER_IN;
        let want = camera.psf(d).unwrap().otf_along([0.0, 1.0], &freqs);
        let model = PupilModel::new(camera.pupil_phase(d).unwrap());
        assert!(model.is_anisotropic());
        for (f, want) in freqs.iter().zip(want) {
            let got = model.otf_y(2.0 * f / fc);
            assert!(
                (got - want).norm() < 0.005,
                "{d_in} in, {f} lp/mm along fy: {got} vs FFT {want}"
            );
        }
    }
}

#[test]
fn integrated_otf_matches_the_fft_model_for_a_zernike_mask() {
    let mut spec = CameraSpec::traditional();
    spec.name = "zernike-test".into();
    // Coma, trefoil and secondary astigmatism: no symmetry for the integration to lean on.
    let mut coefficients = vec![0.0; 13];
    coefficients[7] = 3.0;
    coefficients[9] = -2.0;
    coefficients[12] = 1.5;
    spec.mask = Some(MaskSpec {
        kind: MaskKind::Zernike,
        coefficients,
        unit: MaskUnit::Waves,
        reference_wavelength_nm: None,
        material: "PMMA".into(),
        decenter: Vec::new(),
    });
    check(&Camera::from_spec(&spec).unwrap(), &[19.0, 21.5, 26.0]);
}

/// A thin singlet (`[lens.field] model = "thin-lens"`, stop at the lens) with `mask`, on the 2/3-in sensor.
fn singlet(mask: Option<MaskSpec>) -> Camera {
    let mut spec = CameraSpec::traditional();
    spec.name = "singlet-test".into();
    spec.lens.field = Some(FieldSpec::thin_lens());
    spec.mask = mask;
    Camera::from_spec(&spec)
        .unwrap()
        .on_sensor_preset("icx285")
        .unwrap()
}

/// The integrated OTF along fx and fy at object points off the axis against the FFT PSF's (`Camera::psf_at`,
/// `Psf::otf_along`): astigmatism makes the two directions differ, coma makes them complex.
fn check_field(camera: &Camera, distances_in: &[f64], points: &[(f64, f64)]) -> f64 {
    let freqs = [5.0, 10.0, 20.0, 40.0, 60.0];
    let fc = camera.cutoff_lpmm();
    let mut anisotropy = 0.0f64;
    for &d_in in distances_in {
        let d = d_in * MM_PER_IN;
        for &xy in points {
            let psf = camera.psf_at(d, xy).unwrap();
            let model = PupilModel::new(camera.pupil_phase_at(d, xy).unwrap());
            for (dir, want) in [
                ([1.0, 0.0], psf.otf_along([1.0, 0.0], &freqs)),
                ([0.0, 1.0], psf.otf_along([0.0, 1.0], &freqs)),
            ] {
                for (f, want) in freqs.iter().zip(want) {
                    let s = 2.0 * f / fc;
                    let got = if dir[0] == 1.0 {
                        model.otf_x(s)
                    } else {
                        model.otf_y(s)
                    };
                    assert!(
                        (got - want).norm() < 0.01,
                        "{d_in} in, {xy:?} mm, along {dir:?}, {f} lp/mm: {got} vs FFT {want}"
                    );
                }
            }
            for f in freqs {
                let s = 2.0 * f / fc;
                anisotropy = anisotropy.max((model.otf_x(s) - model.otf_y(s)).norm());
            }
        }
    }
    anisotropy
}

#[test]
fn integrated_otf_off_the_axis_matches_the_fft_model_in_both_directions() {
    // The 2/3-in sensor's edge-x, edge-y and corner at 21.5 in (89 × 67 mm of field there): several waves of
    // astigmatism and field curvature (docs/volume.md), along x, y and the diagonal.
    let points = [(40.0, 0.0), (0.0, -30.0), (-40.0, 30.0)];
    let plain = check_field(&singlet(None), &[18.0, 21.5, 28.0], &points);
    assert!(plain > 0.05, "astigmatism must tell fx from fy: {plain}");
    let cubic = CameraSpec::wfc_cubic().mask;
    check_field(&singlet(cubic), &[18.0, 24.0], &points);
}
