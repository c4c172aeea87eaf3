//! `wfiris volume`: its JSON on a small grid, judged against the optics (the plain lens's depth of field, the 1/3-in
//! sensor's field of view), and bad input.

mod common;

use common::{assert_bad_input, scratch, shared_data, wfiris};

/// The JSON a successful run printed (its stderr in the failure message otherwise).
fn json_of(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// `wfiris volume --format json` through `optics` with the enrolled eye at (`x_mm`, 0) and `distances_in`, and the
/// `extra` options.
fn one_row(optics: &str, x_mm: &str, distances_in: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "volume",
        "--optics",
        optics,
        "--x-mm",
        x_mm,
        "--y-mm",
        "0",
        "--distances-in",
        distances_in,
        "--format",
        "json",
    ];
    args.extend_from_slice(extra);
    json_of(&wfiris(&args))
}

#[test]
fn the_plain_lens_recognises_the_eye_in_focus_and_in_the_field_only() {
    // traditional on its 1/3-in sensor: at 21.5 in the field is 47 × 36 mm, so an eye 40 mm off the axis is
    // outside it; at 30 in the defocus is past the plain lens's ≈ 3 in depth of field (docs/simulation.md).
    let report = std::env::temp_dir().join(format!("wfiris-volume-cli-{}", std::process::id()));
    let out = wfiris(&[
        "volume",
        "--report",
        report.to_str().unwrap(),
        "--optics",
        "traditional",
        "--x-mm",
        "0,40",
        "--y-mm",
        "0",
        "--distances-in",
        "21.5,30",
        "--trials",
        "2",
        "--impostors",
        "2",
        "--format",
        "json",
    ]);
    let v = json_of(&out);
    let cam = &v["cameras"][0];
    assert_eq!(cam["optics"], "traditional");
    let cell = |x: f64, d: f64| {
        cam["cells"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| {
                c["x_mm"].as_f64() == Some(x)
                    && (c["distance_in"].as_f64().unwrap() - d).abs() < 1e-6
            })
            .unwrap()
            .clone()
    };
    let focus = cell(0.0, 21.5);
    assert_eq!(focus["iris_inside"], true);
    assert_eq!(focus["no_eye"], 0, "{focus}");
    assert_eq!(focus["recognised"], true, "{focus}");
    // Both captures found the enrolled eye within 3 px and 5 % of where the scene put it.
    assert_eq!(focus["located"], 2, "{focus}");
    // At 30 in an eye is found, but the blur moves its limbus by more than that: located is stricter than "an eye
    // was found".
    assert_eq!(cam["located_iris_inside"], 2, "{cam}");
    let far = cell(0.0, 30.0);
    assert_eq!(far["iris_inside"], true);
    assert_eq!(far["recognised"], false, "{far}");
    for d in [21.5, 30.0] {
        let out_of_field = cell(40.0, d);
        assert_eq!(out_of_field["iris_inside"], false, "{out_of_field}");
        assert_eq!(out_of_field["recognised"], false, "{out_of_field}");
        assert_eq!(out_of_field["located"], 0, "{out_of_field}");
    }
    // Every impostor below the threshold; the volume is the one recognised cell: 40 mm × 1 mm × 8.5 in.
    for c in cam["cells"].as_array().unwrap() {
        assert!(
            c["impostor_max"]
                .as_array()
                .unwrap()
                .iter()
                .all(|s| s.as_f64().unwrap() < 0.3),
            "{c}"
        );
    }
    let cell_in3 = 40.0 / 25.4 * (1.0 / 25.4) * 8.5;
    assert!((v["cell_in3"].as_f64().unwrap() - cell_in3).abs() < 1e-9);
    assert!(
        (cam["volume_in3"].as_f64().unwrap() - cell_in3).abs() < 1e-9,
        "{cam}"
    );
    assert!((cam["field_volume_in3"].as_f64().unwrap() - 2.0 * cell_in3).abs() < 1e-9);
    assert!((cam["volume_cm3"].as_f64().unwrap() - cell_in3 * 16.387064).abs() < 1e-6);
    // The report: the page with the camera's table row and its one slice (one height), and the depth chart.
    let html = std::fs::read_to_string(report.join("volume.html")).unwrap();
    assert!(html.contains("<td>traditional</td>"), "{html}");
    for f in ["volume-camera0-y0.png", "volume-depth.png"] {
        assert!(report.join(f).is_file(), "{f}");
        assert!(html.contains(f), "{f}");
    }
    std::fs::remove_dir_all(&report).ok();
}

#[test]
fn past_its_filters_range_a_masked_camera_moves_the_eye_where_its_optics_say() {
    // wfc-designed at 29.5 in, past the 18–28 in its filters are designed for: the cubic term's defocus-dependent
    // phase slope is not undone by the far filter, so the decoded image is displaced by more than the 3 px of the
    // located criterion. The displacement predicted from the OTF phase (`system_shift_px`, optics and filter only)
    // is the one the search sees, and located judges the search against the truth so moved. (Until 2026-12-24 this
    // was 30.5 in and x = −15 mm with the 2026-12-14 design; the re-derived one's shift there is 6.3 px, which the
    // search follows in x but not in y, the coarse search's y error of docs/volume.md.)
    let out = wfiris(&[
        "volume",
        "--optics",
        "wfc-designed",
        "--x-mm",
        "15",
        "--y-mm",
        "0",
        "--distances-in",
        "29.5",
        "--trials",
        "2",
        "--impostors",
        "1",
        "--format",
        "json",
    ]);
    let v = json_of(&out);
    let cam = &v["cameras"][0];
    let cell = &cam["cells"][0];
    assert_eq!(cell["iris_inside"], true, "{cell}");
    let xy = |p: &serde_json::Value| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    for (shift, found) in cell["system_shift_px"]
        .as_array()
        .unwrap()
        .iter()
        .zip(cell["found_offset_px"].as_array().unwrap())
    {
        let (s, f) = (xy(shift), xy(found));
        assert!(s.0.hypot(s.1) > 3.0, "{cell}");
        assert!((f.0 - s.0).hypot(f.1 - s.1) < 2.0, "{cell}");
    }
    assert_eq!(cell["located"], 2, "{cell}");
    assert_eq!(cell["located_unshifted"], 0, "{cell}");
    assert_eq!(cam["located_iris_inside"], 2, "{cam}");
    assert_eq!(cam["located_unshifted_iris_inside"], 0, "{cam}");
}

#[test]
fn a_population_is_recognised_where_its_fnmr_at_the_fmr_is_low() {
    // Three people through the plain lens, on the axis: at focus every capture of every person clears the
    // distance's threshold (FNMR 0); at 30 in, past its depth of field, they do not.
    let run = [
        "volume",
        "--optics",
        "traditional",
        "--people",
        "3",
        "--x-mm",
        "0",
        "--y-mm",
        "0",
        "--distances-in",
        "21.5,30",
        "--trials",
        "2",
        "--impostors",
        "2",
        "--format",
    ];
    let out = wfiris(&[&run[..], &["json"]].concat());
    let v = json_of(&out);
    assert_eq!(v["people"], 3);
    assert_eq!(v["criteria"]["fmr"], 1e-3);
    let cam = &v["cameras"][0];
    let cells = cam["cells"].as_array().unwrap();
    let (focus, far) = (&cells[0], &cells[1]);
    // Every person's captures, and each capture scored against the 2 other people and the 2 further impostors.
    for c in [focus, far] {
        assert_eq!(c["genuine"].as_array().unwrap().len(), 6, "{c}");
    }
    let thresholds = cam["threshold_at_fmr_per_distance"].as_array().unwrap();
    assert_eq!(thresholds.len(), 2);
    // 24 impostor comparisons a distance: the threshold for 1e-3 is just above the highest of them.
    let t = thresholds[0].as_f64().unwrap();
    assert!(
        focus["impostor_max"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s.as_f64().unwrap() < t),
        "{focus}"
    );
    assert_eq!(focus["fnmr_at_fmr"], 0.0, "{focus}");
    assert_eq!(focus["recognised"], true, "{focus}");
    let ci = &focus["fnmr_ci95"];
    assert_eq!(ci["lo"], 0.0);
    // Clopper–Pearson for 0 of 6: 1 − 0.025^(1/6).
    assert!(
        (ci["hi"].as_f64().unwrap() - (1.0 - 0.025f64.powf(1.0 / 6.0))).abs() < 1e-6,
        "{ci}"
    );
    assert!(far["fnmr_at_fmr"].as_f64().unwrap() > 0.01, "{far}");
    assert_eq!(far["recognised"], false, "{far}");
    assert_eq!(cam["recognised_per_distance"], serde_json::json!([1, 0]));
    let iv = &cam["volume_interval_in3"];
    assert!(
        iv["lo"].as_f64().unwrap() <= cam["volume_in3"].as_f64().unwrap(),
        "{cam}"
    );
    // The CSV carries the same cells: one row each, with the captures, located counts and FNMR.
    let csv = wfiris(&[&run[..], &["csv"]].concat());
    let text = String::from_utf8(csv.stdout).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3, "{text}");
    let col = |name: &str| rows[0].iter().position(|h| *h == name).unwrap();
    for (row, cell) in rows[1..].iter().zip(cells) {
        assert_eq!(row[col("captures")], "6", "{text}");
        assert_eq!(row[col("located")], cell["located"].to_string(), "{text}");
        let fnmr: f64 = row[col("fnmr_at_fmr")].parse().unwrap();
        assert!(
            (fnmr - cell["fnmr_at_fmr"].as_f64().unwrap()).abs() < 1e-4,
            "{text}"
        );
        assert_eq!(
            row[col("recognised")],
            cell["recognised"].to_string(),
            "{text}"
        );
    }
}

/// The light options reach every frame: the plain lens in focus on the axis recognises the eye in the default
/// light (1 mW/cm²), and not with 2 % of it, where the photon noise swamps the iris' texture.
#[test]
fn the_light_options_reach_the_frames() {
    let run = |extra: &[&str]| {
        let mut args = vec![
            "volume",
            "--optics",
            "traditional",
            "--x-mm",
            "0",
            "--y-mm",
            "0",
            "--distances-in",
            "21.5",
            "--trials",
            "2",
            "--impostors",
            "1",
            "--format",
            "json",
        ];
        args.extend_from_slice(extra);
        let out = wfiris(&args);
        let v = json_of(&out);
        let cell = v["cameras"][0]["cells"][0].clone();
        let genuine: Vec<f64> = cell["genuine"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g.as_f64().unwrap())
            .collect();
        (
            cell["recognised"] == true,
            genuine.iter().sum::<f64>() / 2.0,
        )
    };
    let (lit, lit_mean) = run(&[]);
    let (dim, dim_mean) = run(&["--irradiance-mw-per-cm2", "0.02"]);
    assert!(lit && lit_mean > 0.5, "default light: {lit_mean}");
    assert!(!dim && dim_mean < lit_mean - 0.3, "2 % of it: {dim_mean}");
}

#[test]
fn a_turned_head_keeps_the_enrolled_eye_where_the_grid_puts_it_and_recognised() {
    // The plain lens in focus, the enrolled (left) eye on the axis. Turned by 40°, the face's IPD foreshortens to
    // cos 40° = 0.77 of itself (the right eye comes 15 mm nearer in the frame, `wfiris_synth::periocular`'s test);
    // the enrolled eye stays on the axis, looking at the camera, and is found there and recognised.
    let run = |yaw: &str| one_row("traditional", "0", "21.5", &["--yaw-deg", yaw]);
    for yaw in ["0", "40", "-40"] {
        let v = run(yaw);
        assert_eq!(v["yaw_deg"].as_f64().unwrap(), yaw.parse::<f64>().unwrap());
        let cell = &v["cameras"][0]["cells"][0];
        assert!(cell["iris_inside"].as_bool().unwrap(), "{yaw}: {cell}");
        assert_eq!(cell["located"].as_u64().unwrap(), 2, "{yaw}: {cell}");
        assert!(cell["recognised"].as_bool().unwrap(), "{yaw}: {cell}");
    }
}

/// An enrolment of three captures holds the single capture's template (capture 0 is the same capture) and two more,
/// and every score is the best over them: no frame's genuine or impostor score can fall, and with two more templates
/// some genuine score rises.
#[test]
fn more_enrolment_captures_never_lower_a_score() {
    let run = |captures: &str| {
        one_row(
            "traditional",
            "0",
            "21.5,24.5",
            &[
                "--trials",
                "2",
                "--impostors",
                "2",
                "--enrol-captures",
                captures,
            ],
        )
    };
    let (one, three) = (run("1"), run("3"));
    assert_eq!(one["enrol_captures"], 1);
    assert_eq!(three["enrol_captures"], 3);
    let cells = |v: &serde_json::Value| v["cameras"][0]["cells"].as_array().unwrap().clone();
    let scores = |c: &serde_json::Value, key: &str| -> Vec<f64> {
        c[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_f64().unwrap())
            .collect()
    };
    let mut rose = 0;
    for (a, b) in cells(&one).iter().zip(&cells(&three)) {
        for key in ["genuine", "impostor_max"] {
            let (sa, sb) = (scores(a, key), scores(b, key));
            assert_eq!(sa.len(), 2, "{a}");
            for (x, y) in sa.iter().zip(&sb) {
                assert!(y >= x, "{key}: {y} < {x} with more templates\n{a}\n{b}");
                if key == "genuine" && y > x {
                    rose += 1;
                }
            }
        }
    }
    assert!(rose > 0, "no genuine score rose with two more templates");
}

#[test]
fn bad_grids_are_one_line_and_exit_2() {
    for (args, needle) in [
        (&["volume", "--x-mm", "0,5,7"][..], "evenly spaced"),
        (&["volume", "--y-mm", "nan"][..], "--y-mm"),
        (
            &["volume", "--x-mm", "0:999:1", "--y-mm", "0:999:1"][..],
            "more than",
        ),
        (&["volume", "--sensor", "icx999"][..], "icx999"),
        (&["volume", "--trials", "0"][..], "--trials"),
        (&["volume", "--impostors", "0"][..], "--impostors"),
        (&["volume", "--people", "0"][..], "--people"),
        (&["volume", "--people", "2", "--fmr", "1.5"][..], "--fmr"),
        (
            &["volume", "--people", "100", "--trials", "20"][..],
            "more than",
        ),
        (&["volume", "--decode", "magic"][..], "--decode"),
        // The light options are simulate's, checked as a camera file is.
        (&["volume", "--full-well-e=-5"][..], "full_well_e"),
        (&["volume", "--exposure-ms", "0"][..], "exposure_ms"),
        (
            &["volume", "--irradiance-mw-per-cm2", "nan"][..],
            "irradiance_mw_per_cm2",
        ),
        (&["volume", "--falloff", "sideways"][..], "sideways"),
        // A head turned past the eyes' range to look back at the camera.
        (&["volume", "--yaw-deg", "60"][..], "--yaw-deg"),
        (&["volume", "--pitch-deg", "-50"][..], "--pitch-deg"),
        (&["volume", "--yaw-deg", "nan"][..], "--yaw-deg"),
        // A report folder that is a file is refused before any work.
        (&["volume", "--report", "Cargo.toml"][..], "not a folder"),
        (
            &["volume", "--field-decoding", "magic"][..],
            "--field-decoding",
        ),
        // Real eyes from a folder that is not there.
        (&["volume", "--eyes", "no/such/eyes"][..], "no/such/eyes"),
        (&["volume", "--enrol-captures", "0"][..], "--enrol-captures"),
        (
            &["volume", "--enrol-captures", "17"][..],
            "--enrol-captures",
        ),
    ] {
        assert_bad_input(&wfiris(args), needle);
    }
    // A folder of eye folders none of whose files is an eye image: how many eyes the run needs, and how many it has.
    let dir = scratch("volume-eyes");
    for eye in ["001", "002", "003"] {
        std::fs::create_dir_all(dir.join(eye)).unwrap();
        std::fs::write(dir.join(eye).join("001_1_1.bmp"), b"not an image").unwrap();
    }
    let out = wfiris(&["volume", "--eyes", dir.to_str().unwrap()]);
    assert_bad_input(&out, "needs 7 eye folders with segmentable images, has 0");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_field_dependent_decoding_changes_nothing_for_a_lens_corrected_over_its_field() {
    // The presets model no field aberrations: every field point's PSF is the axis', so the filters designed at the
    // eye's field point are the axis' and the frames decode as before.
    let run = |mode: &str| {
        let mut v = one_row(
            "wfc-designed",
            "15",
            "24.5",
            &[
                "--trials",
                "1",
                "--impostors",
                "1",
                "--field-decoding",
                mode,
            ],
        );
        assert_eq!(v["field_decoding"], mode);
        v["field_decoding"] = serde_json::Value::Null;
        v
    };
    let axis = run("axis");
    assert!(axis["cameras"][0]["cells"][0]["captured"]
        .as_bool()
        .unwrap());
    assert_eq!(run("oracle"), axis);
}

#[test]
fn real_eyes_set_into_the_face_are_recognised_in_focus_only() {
    let Some(casia) = shared_data("casia-iris-v1", "CASIA-IrisV1") else {
        return;
    };
    // CASIA's eye 001 as person 1's left eye, 002 as its right, 003–007 the impostors; the plain lens on its 1/3-in
    // sensor, the eye on the axis: in focus at 21.5 in, and 3 in past its 3-in depth of field at 24.5 in.
    let v = one_row(
        "traditional",
        "0",
        "21.5,24.5",
        &["--eyes", casia.to_str().unwrap()],
    );
    let eyes = v["eyes"].as_str().unwrap();
    assert!(
        eyes.contains("enrolled 001–001") && eyes.contains("impostors 003–007"),
        "{eyes}"
    );
    let cells = v["cameras"][0]["cells"].as_array().unwrap();
    let (focus, past) = (&cells[0], &cells[1]);
    assert!(focus["iris_inside"].as_bool().unwrap(), "{focus}");
    // In focus the real eye is found within a tenth of its radius (≈ 130 px here) of where its segmented circle was
    // put (an estimate: a real image holds no truth), and recognised well above the threshold.
    for offset in focus["found_offset_px"].as_array().unwrap() {
        let (dx, dy) = (offset[0].as_f64().unwrap(), offset[1].as_f64().unwrap());
        assert!(dx.hypot(dy) < 13.0, "{focus}");
    }
    assert!(focus["recognised"].as_bool().unwrap(), "{focus}");
    assert!(focus["genuine_mean"].as_f64().unwrap() > 0.5, "{focus}");
    assert!(!past["recognised"].as_bool().unwrap(), "{past}");
}
