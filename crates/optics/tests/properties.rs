//! Properties of the text the optics reads, against facts independent of the parser: an inclusive range
//! start:stop:step with stop = start + n·step has n + 1 values from start to stop, strictly increasing; numbers
//! printed with Rust's `{}` (the shortest text that reads back as the same f64) parse back exactly; inches are
//! 25.4 mm by definition; garbage is an error naming the field, never a panic. Camera files: a preset edited within
//! the valid ranges and written with `to_toml` reads back as the same spec, and the camera built from it has the
//! defocus of the thin-lens formula W020 = EPD²/8·(1/d − 1/d_focus) / λ for the edited lens.

use proptest::prelude::*;
use wfiris_optics::range::{parse_distances_mm, parse_number_list, MAX_RANGE_LEN};
use wfiris_optics::spec::PRESETS;
use wfiris_optics::units::{LengthUnit, MM_PER_IN};
use wfiris_optics::{Camera, CameraSpec};

const FIELD: &str = "--distances";

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn ranges_have_the_expected_values(
        start in -1000.0f64..1000.0,
        step in 0.001f64..100.0,
        intervals in 0usize..500,
    ) {
        let stop = start + step * intervals as f64;
        let text = format!("{start}:{stop}:{step}");
        let v = parse_number_list(FIELD, &text).unwrap();
        prop_assert_eq!(v.len(), intervals + 1, "{}", text);
        prop_assert_eq!(v[0], start);
        let last = v[v.len() - 1];
        let tolerance = 1e-9 * (stop.abs() + step);
        prop_assert!(last <= stop + tolerance && last > stop - step, "{}: last {}", text, last);
        prop_assert!((last - stop).abs() <= tolerance, "{}: last {}", text, last);
        prop_assert!(v.windows(2).all(|w| w[1] > w[0]), "{}: not increasing", text);
        // Evenly spaced.
        for (i, x) in v.iter().enumerate() {
            prop_assert!((x - (start + step * i as f64)).abs() <= tolerance);
        }
    }

    #[test]
    fn descending_ranges_mirror_ascending_ones(
        start in -1000.0f64..1000.0,
        step in 0.001f64..100.0,
        intervals in 0usize..200,
    ) {
        let stop = start + step * intervals as f64;
        let up = parse_number_list(FIELD, &format!("{start}:{stop}:{step}")).unwrap();
        let down = parse_number_list(FIELD, &format!("{stop}:{start}:{}", -step)).unwrap();
        prop_assert_eq!(up.len(), down.len());
        let tolerance = 1e-9 * (stop.abs() + start.abs() + step);
        for (a, b) in up.iter().zip(down.iter().rev()) {
            prop_assert!((a - b).abs() <= tolerance, "{} vs {}", a, b);
        }
    }

    #[test]
    fn ranges_whose_step_does_not_divide_are_refused(
        start in -1000.0f64..1000.0,
        step in 0.01f64..100.0,
        intervals in 1usize..200,
        fraction in 0.05f64..0.95,
    ) {
        let stop = start + step * (intervals as f64 + fraction);
        let e = parse_number_list(FIELD, &format!("{start}:{stop}:{step}")).unwrap_err();
        prop_assert!(e.to_string().starts_with(FIELD), "{}", e);
    }

    #[test]
    fn printed_number_lists_parse_back_exactly(
        values in prop::collection::vec(
            prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
            1..20,
        ),
        spaced in any::<bool>(),
    ) {
        let sep = if spaced { ", " } else { "," };
        let text = values.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(sep);
        let back = parse_number_list(FIELD, &text).unwrap();
        prop_assert_eq!(back, values);
    }

    #[test]
    fn printed_distances_parse_back_in_their_unit(
        values in prop::collection::vec(1e-3f64..1e4, 1..20),
        unit in prop::sample::select(vec![("", 1.0), (" mm", 1.0), ("mm", 1.0), (" in", MM_PER_IN), (" cm", 10.0), (" m", 1000.0)]),
    ) {
        let text = values.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(",") + unit.0;
        let back = parse_distances_mm(FIELD, &text, LengthUnit::Millimetre).unwrap();
        prop_assert_eq!(back.len(), values.len());
        for (got, v) in back.iter().zip(&values) {
            prop_assert!((got - v * unit.1).abs() <= 1e-12 * v * unit.1, "{}: {} vs {}", text, got, v * unit.1);
        }
    }

    #[test]
    fn garbage_is_an_error_naming_the_field_or_a_list_of_finite_numbers(
        text in prop_oneof![
            any::<String>(),
            // Mostly the characters numbers, ranges and units are made of.
            "[0-9.:,eE+ \\-a-z\"µ]{0,24}",
        ],
    ) {
        for result in [
            parse_number_list(FIELD, &text),
            parse_distances_mm(FIELD, &text, LengthUnit::Inch),
        ] {
            match result {
                Ok(v) => {
                    prop_assert!(!v.is_empty(), "'{}' gave an empty list", text);
                    prop_assert!(v.len() <= MAX_RANGE_LEN);
                    prop_assert!(v.iter().all(|x| x.is_finite()), "'{}': {:?}", text, v);
                }
                Err(e) => prop_assert!(e.to_string().starts_with(FIELD), "'{}': {}", text, e),
            }
        }
    }
}

#[test]
fn ranges_too_long_to_count_are_refused() {
    // Far more values than MAX_RANGE_LEN — more than a usize can count, or infinitely many — must be refused, not
    // wrapped round to a short (or empty) list.
    for text in [
        "0:1e300:1",
        "0:1e20:1",
        "-1e308:1e308:1",
        "0:1e308:1e-300",
        "1:2:1e-7",
    ] {
        match parse_number_list(FIELD, text) {
            Ok(v) => panic!("'{text}' gave {} values", v.len()),
            Err(e) => assert!(e.to_string().starts_with(FIELD), "{text}: {e}"),
        }
    }
}

/// A preset with random, valid edits.
#[derive(Debug, Clone)]
struct Edit {
    preset: &'static str,
    f_number: f64,
    /// (number, unit symbol, mm per unit)
    efl: (f64, &'static str, f64),
    pitch_um: f64,
    fill_factor: f64,
    coefficients: Option<Vec<f64>>,
    pupil_samples: usize,
}

fn edit_strategy() -> impl Strategy<Value = Edit> {
    (
        prop::sample::select(PRESETS.to_vec()),
        1.0f64..22.0,
        (
            20.0f64..200.0,
            prop::sample::select(vec![("mm", 1.0), ("cm", 10.0), ("in", MM_PER_IN)]),
        ),
        1.0f64..20.0,
        0.01f64..=1.0,
        prop::option::of(prop::collection::vec(-60.0f64..60.0, 0..9)),
        (8usize..=64).prop_map(|n| 2 * n),
    )
        .prop_map(
            |(
                preset,
                f_number,
                (efl_mm, unit),
                pitch_um,
                fill_factor,
                coefficients,
                pupil_samples,
            )| Edit {
                preset,
                f_number,
                efl: (efl_mm / unit.1, unit.0, unit.1),
                pitch_um,
                fill_factor,
                coefficients,
                pupil_samples,
            },
        )
}

impl Edit {
    fn apply(&self) -> CameraSpec {
        let mut spec = CameraSpec::preset(self.preset).unwrap();
        spec.lens.f_number = self.f_number;
        spec.lens.efl = format!("{} {}", self.efl.0, self.efl.1);
        spec.sensor.pitch = format!("{} um", self.pitch_um);
        spec.sensor.fill_factor = self.fill_factor;
        // Few pupil samples keep building the camera cheap; the spec must still carry them.
        spec.sampling.pupil_samples = self.pupil_samples;
        if let (Some(mask), Some(c)) = (spec.mask.as_mut(), &self.coefficients) {
            mask.coefficients = c.clone();
        }
        spec
    }

    fn efl_mm(&self) -> f64 {
        self.efl.0 * self.efl.2
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn edited_camera_files_round_trip(edit in edit_strategy()) {
        let spec = edit.apply();
        let text = spec.to_toml();
        let back = CameraSpec::from_toml(&text, "test").unwrap();
        prop_assert_eq!(&back, &spec, "{}", text);
        // The text is stable: writing what was read gives the same file.
        prop_assert_eq!(back.to_toml(), text);

        let a = Camera::from_spec(&spec).unwrap();
        let b = Camera::from_spec(&back).unwrap();
        let epd_mm = edit.efl_mm() / edit.f_number;
        let lambda_mm = spec.lens.wavelength_nm * 1e-6;
        let focus_mm = 21.5 * MM_PER_IN;
        for d_in in [18.0, 21.5, 25.0, 28.0] {
            let d_mm = d_in * MM_PER_IN;
            let (wa, wb) = (a.w020_waves(d_mm).unwrap(), b.w020_waves(d_mm).unwrap());
            prop_assert_eq!(wa, wb);
            let want = epd_mm * epd_mm / 8.0 * (1.0 / d_mm - 1.0 / focus_mm) / lambda_mm;
            prop_assert!((wa - want).abs() <= 1e-9 * want.abs().max(1.0), "{} in: {} vs {}", d_in, wa, want);
            prop_assert_eq!(a.w040_waves(d_mm).unwrap(), b.w040_waves(d_mm).unwrap());
        }
        prop_assert_eq!(a.sensor(), b.sensor());
        prop_assert!((a.sensor().pitch_um - edit.pitch_um).abs() <= 1e-12 * edit.pitch_um);
        prop_assert_eq!(a.sensor().fill_factor, edit.fill_factor);
        prop_assert_eq!(a.mask(), b.mask());
        prop_assert_eq!(a.mask().is_some(), spec.mask.is_some());
    }
}
