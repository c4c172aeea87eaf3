//! The corneal reflection's clipped area against facts that do not depend on the code: the light it holds, the
//! geometric blur disc of a defocused plain lens, and a stronger mask spreading it farther.

use wfiris_capture::Detector;
use wfiris_design::spill::spill;
use wfiris_optics::spec::{CameraSpec, MaskKind, MaskSpec, MaskUnit};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::Camera;

fn cubic(waves: f64) -> Camera {
    let mut spec = CameraSpec::traditional();
    spec.mask = Some(MaskSpec {
        kind: MaskKind::SeparablePolynomial,
        coefficients: vec![0.0, 0.0, 0.0, waves],
        unit: MaskUnit::Waves,
        reference_wavelength_nm: Some(780.0),
        material: "PMMA".into(),
        decenter: Vec::new(),
    });
    Camera::from_spec(&spec).unwrap()
}

#[test]
fn the_clipped_area_never_exceeds_the_light_the_reflection_holds() {
    // Each clipped pixel holds at least the ADC's full scale (white, under the automatic gain), so the clipped area
    // at the eye is at most the reflection's flux expressed as an area of white: 3.62 mm² (soft counts start at
    // e^-0.05 of the clip level).
    let plain = Camera::preset("traditional").unwrap();
    let flux_mm2 = plain.photometry().glint_white_mm2();
    assert!((flux_mm2 - 3.62).abs() < 0.01, "{flux_mm2}");
    for camera in [plain, cubic(10.0), Camera::preset("wfc-cubic").unwrap()] {
        for d_in in [17.0, 19.0, 21.5, 24.0, 28.0] {
            let s = spill(&camera, None, &Detector::default(), d_in * MM_PER_IN, 1.75).unwrap();
            assert!(
                s.clipped_mm2 <= flux_mm2 / (-0.05f64).exp() && s.outside_mm2 <= s.clipped_mm2,
                "{} at {d_in} in: {s:?}",
                camera.name()
            );
        }
    }
}

#[test]
fn a_defocused_plain_lens_clips_only_inside_its_blur_disc_and_nothing_once_the_disc_outgrows_the_light(
) {
    let plain = Camera::preset("traditional").unwrap();
    let epd_mm = plain.epd_mm();
    let focus_mm = plain.focus_distance_mm();
    let det = Detector::default();
    for d_in in [18.0, 19.0, 24.0, 25.0] {
        let d = d_in * MM_PER_IN;
        // The geometric blur disc at the eye: the entrance pupil scaled by |d − d_focus| / d_focus.
        let radius_mm = 0.5 * epd_mm * (d - focus_mm).abs() / focus_mm;
        let s = spill(&plain, None, &det, d, 1.75).unwrap();
        assert!(
            s.clipped_mm2 <= std::f64::consts::PI * (radius_mm + 0.1).powi(2),
            "{d_in} in: {s:?} against a disc of radius {radius_mm:.2} mm"
        );
        // A pupil wider than the disc (and the reflection's offset from its centre, 0.4 mm) holds all of it.
        let wide = spill(&plain, None, &det, d, radius_mm + 0.6).unwrap();
        assert!(wide.outside_mm2 < 1e-3, "{d_in} in: {wide:?}");
    }
    // At 30 in the disc (5.6 mm across) is larger than the 3.62 mm² of white the reflection holds: its level is
    // below white everywhere but at the diffraction ripples, so next to nothing clips.
    let far = spill(&plain, None, &det, 30.0 * MM_PER_IN, 1.75).unwrap();
    assert!(far.clipped_mm2 < 0.05, "{far:?}");
}

#[test]
fn a_stronger_cubic_spills_more_of_the_reflection_into_the_iris() {
    let det = Detector::default();
    let most = |waves: f64| {
        [19.0, 21.5, 24.0, 26.5]
            .iter()
            .map(|d_in| {
                spill(&cubic(waves), None, &det, d_in * MM_PER_IN, 1.75)
                    .unwrap()
                    .outside_mm2
            })
            .fold(0.0, f64::max)
    };
    let (weak, strong) = (most(6.0), most(14.0));
    assert!(
        strong > 2.0 * weak && strong > 0.1,
        "6 waves {weak}, 14 waves {strong}"
    );
    // The plain lens in focus: a spot a few pixels across, well inside the pupil.
    let plain = Camera::preset("traditional").unwrap();
    let focus = spill(&plain, None, &det, plain.focus_distance_mm(), 1.75).unwrap();
    assert!(
        focus.outside_mm2 == 0.0 && focus.clipped_mm2 < 0.2,
        "{focus:?}"
    );
}
