//! The camera as a device (issue 13): frames written by `capture`, read back by the recognition commands through
//! the camera's decoder, give the simulation's scores exactly; frames that are not the camera's are refused.

mod common;

use common::{assert_bad_input, scratch, wfiris};

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(
        out.status.success() || out.status.code() == Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn captured_frames_verified_through_the_decoder_give_the_simulations_scores() {
    let dir = scratch("frames-verify");
    let series = dir.join("series");
    let s = series.to_str().unwrap();
    let out = wfiris(&[
        "capture",
        "--optics",
        "wfc-cubic",
        "--distances-in",
        "25",
        "--trials",
        "2",
        "--eye",
        "enrolled",
        "--out",
        s,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(series.join("manifest.json")).unwrap()).unwrap();
    let frames = manifest["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 2);
    // The synthetic eye's true iris diameter: the simulation's bank3 estimate assumes it (an oracle of size, noted
    // in issue 11); the frame decoder is given the same.
    let iris_mm = manifest["truth_iris_diameter_mm"]["001L"].as_f64().unwrap();
    let db = dir.join("g.db");
    let db = db.to_str().unwrap();
    let enrol = series.join("enrolment.png");
    let out = wfiris(&[
        "enroll",
        "--db",
        db,
        "--id",
        "e",
        "--eye",
        "left",
        enrol.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let iris = iris_mm.to_string();
    let scores: Vec<f64> = frames
        .iter()
        .map(|f| {
            let frame = series.join(f["path"].as_str().unwrap());
            let v = json(&wfiris(&[
                "verify",
                "--db",
                db,
                "--id",
                "e",
                "--optics",
                "wfc-cubic",
                "--decode",
                "bank3",
                "--iris-diameter-mm",
                &iris,
                frame.to_str().unwrap(),
            ]));
            v["score"].as_f64().unwrap()
        })
        .collect();
    // The simulation at 25 in with two trials, its filters designed over the default design range as the capture's
    // are (a sweep's distances do not change the bank, and each capture's noise depends on its distance, not on the
    // sweep's other distances).
    let sim = json(&wfiris(&[
        "simulate",
        "--optics",
        "wfc-cubic",
        "--distances-in",
        "25",
        "--trials",
        "2",
        "--format",
        "json",
    ]));
    let row = sim["cameras"][0]["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["distance_in"].as_f64() == Some(25.0))
        .unwrap()
        .clone();
    let mean = (scores[0] + scores[1]) / 2.0;
    assert_eq!(
        mean,
        row["enrolled_mean"].as_f64().unwrap(),
        "{scores:?} vs {row}"
    );
    assert_eq!(
        scores[0].min(scores[1]),
        row["enrolled_min"].as_f64().unwrap()
    );
    // The gallery records which camera and decoding each enrolment's templates came from.
    let frame = series.join(frames[0]["path"].as_str().unwrap());
    ok(wfiris(&[
        "enroll",
        "--db",
        db,
        "--id",
        "f",
        "--eye",
        "left",
        "--optics",
        "wfc-cubic",
        "--iris-diameter-mm",
        &iris,
        frame.to_str().unwrap(),
    ]));
    let list = json(&ok(wfiris(&["gallery", "list", "--db", db])));
    assert_eq!(list[0]["captured_by"][0], "image", "{list}");
    let by = list[1]["captured_by"][0].as_str().unwrap();
    assert!(
        by.starts_with("wfc-cubic, bank3 (3 filters; distance: iris diameter"),
        "{by}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn decode_writes_a_frame_that_segments_and_refuses_frames_not_of_the_camera() {
    let dir = scratch("frames-decode");
    let frame = dir.join("raw.png");
    let f = frame.to_str().unwrap();
    let out = wfiris(&[
        "capture",
        "--optics",
        "wfc-cubic",
        "--distances-in",
        "22",
        "--eye",
        "enrolled",
        "--out",
        f,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let decoded = dir.join("decoded.png");
    let d = decoded.to_str().unwrap();
    let v = json(&wfiris(&["decode", "--optics", "wfc-cubic", "--out", d, f]));
    assert_eq!(v["decode"], "bank3");
    // The estimate from the iris diameter (11 mm assumed) lands near the true 22 in: the corneal reflection, which the
    // cubic spreads into a clipped L, is fitted and taken out before (docs/simulation.md, "The corneal reflection").
    let est = v["distance_estimate_in"].as_f64().unwrap();
    assert!((est - 22.0).abs() < 2.0, "{est}");
    let seg = json(&wfiris(&["segment", d]));
    assert!(seg[0]["limbus"]["r"].as_f64().unwrap() > 20.0, "{seg}");
    // A 10-bit frame read as a 12-bit camera's; a frame larger than the sensor.
    assert_bad_input(
        &wfiris(&[
            "decode",
            "--optics",
            "wfc-cubic",
            "--adc-bits",
            "12",
            "--out",
            d,
            f,
        ]),
        "10-bit frame",
    );
    let big = dir.join("big.png");
    image::GrayImage::from_pixel(1100, 50, image::Luma([100]))
        .save(&big)
        .unwrap();
    assert_bad_input(
        &wfiris(&[
            "decode",
            "--optics",
            "wfc-cubic",
            "--out",
            d,
            big.to_str().unwrap(),
        ]),
        "larger than the 1024×768 px sensor",
    );
    // A camera named like a path writes inside the series all the same.
    let cam = dir.join("evil.toml");
    let shown = wfiris(&["optics", "show", "wfc-cubic"]);
    std::fs::write(
        &cam,
        String::from_utf8(shown.stdout).unwrap().replacen(
            "name = \"wfc-cubic\"",
            "name = \"../../escaped\"",
            1,
        ),
    )
    .unwrap();
    let series = dir.join("series");
    let out = wfiris(&[
        "capture",
        "--optics",
        cam.to_str().unwrap(),
        "--distances-in",
        "22",
        "--eye",
        "enrolled",
        "--out",
        series.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(series.join(".._.._escaped/001L/22in_0.png").is_file());
    assert!(!dir.parent().unwrap().join("escaped").exists());
    // One .png cannot hold a series.
    assert_bad_input(
        &wfiris(&[
            "capture",
            "--optics",
            "wfc-cubic",
            "--distances-in",
            "20:22:1",
            "--out",
            f,
        ]),
        "give a folder",
    );
    std::fs::remove_dir_all(&dir).ok();
}

fn ok(out: std::process::Output) -> std::process::Output {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn a_capture_series_scored_by_simulate_captures_is_the_in_memory_sweep_and_evaluate_decodes_it() {
    let dir = scratch("frames-series");
    let series = dir.join("series");
    let s = series.to_str().unwrap();
    let sweep = ["--distances-in", "20:26:3", "--trials", "2"];
    let optics = ["--optics", "traditional,wfc-cubic"];
    ok(wfiris(
        &[&["capture", "--out", s][..], &optics, &sweep].concat(),
    ));
    // The same JSON, byte for byte, for the bank (the distance estimated from each frame) and the oracle.
    for mode in ["bank3", "oracle"] {
        let from_files = ok(wfiris(&[
            "simulate",
            "--captures",
            s,
            "--decode",
            mode,
            "--format",
            "json",
        ]));
        let in_memory = ok(wfiris(
            &[
                &["simulate", "--decode", mode, "--format", "json"][..],
                &optics,
                &sweep,
            ]
            .concat(),
        ));
        assert_eq!(
            String::from_utf8_lossy(&from_files.stdout),
            String::from_utf8_lossy(&in_memory.stdout),
            "{mode}"
        );
    }
    // The series' frames of one camera are the evaluate layout (a folder per eye): decoded through the camera's
    // bank, every frame encodes and the two eyes separate.
    let cubic = series.join("wfc-cubic");
    let r = json(&ok(wfiris(&[
        "evaluate",
        cubic.to_str().unwrap(),
        "--optics",
        "wfc-cubic",
        "--decode",
        "bank3",
        "--format",
        "json",
    ])));
    assert_eq!(r["images"], 12);
    assert_eq!(r["failed_to_enroll"], 0);
    assert_eq!(
        (r["genuine_pairs"].as_u64(), r["impostor_pairs"].as_u64()),
        (Some(30), Some(36))
    );
    assert!(
        r["genuine_mean"].as_f64().unwrap() > r["threshold"].as_f64().unwrap(),
        "{r}"
    );
    assert!(
        r["impostor_mean"].as_f64().unwrap() < r["threshold"].as_f64().unwrap(),
        "{r}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_capture_series_that_is_not_whole_or_not_the_cameras_is_refused() {
    let dir = scratch("frames-series-bad");
    let series = dir.join("series");
    let s = series.to_str().unwrap();
    ok(wfiris(&[
        "capture",
        "--optics",
        "wfc-cubic",
        "--distances-in",
        "25",
        "--trials",
        "1",
        "--out",
        s,
    ]));
    let manifest_path = series.join("manifest.json");
    let original = std::fs::read_to_string(&manifest_path).unwrap();
    let simulate = || wfiris(&["simulate", "--captures", s]);
    let with = |text: &str| std::fs::write(&manifest_path, text).unwrap();

    with(&original.replacen("\"wfc-cubic/001L/25in_0.png\"", "\"../outside.png\"", 1));
    assert_bad_input(&simulate(), "not a relative path inside the series");
    with(&original.replacen("\"wfc-cubic\"", "\"my-prototype\"", 2));
    assert_bad_input(&simulate(), "give its camera file with --optics");
    with(&original.replacen("\"role\": \"impostor\"", "\"role\": \"enrolled\"", 1));
    assert_bad_input(&simulate(), "but that eye is");
    with(&original.replace("\"version\": 1", "\"version\": 9"));
    assert_bad_input(&simulate(), "not 'wfiris-captures' version 1");
    with("{ not json");
    assert_bad_input(&simulate(), "manifest.json");

    // Only the enrolled eye: no impostor to bound the depth of field.
    with(&original);
    let v: serde_json::Value = serde_json::from_str(&original).unwrap();
    let mut only = v.clone();
    only["frames"] = serde_json::Value::Array(
        v["frames"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|f| f["role"] == "enrolled")
            .cloned()
            .collect(),
    );
    with(&only.to_string());
    assert_bad_input(&simulate(), "no frame of the impostor eye '001R'");

    // A camera of the series that is not a preset is given by its camera file.
    with(&original.replace("\"wfc-cubic\"", "\"my-prototype\""));
    let cam = dir.join("proto.toml");
    let shown = wfiris(&["optics", "show", "wfc-cubic"]);
    std::fs::write(
        &cam,
        String::from_utf8(shown.stdout).unwrap().replacen(
            "name = \"wfc-cubic\"",
            "name = \"my-prototype\"",
            1,
        ),
    )
    .unwrap();
    let r = json(&ok(wfiris(&[
        "simulate",
        "--captures",
        s,
        "--optics",
        cam.to_str().unwrap(),
        "--format",
        "json",
    ])));
    assert_eq!(r["cameras"][0]["optics"], "my-prototype");
    assert_eq!(r["cameras"][0]["rows"][0]["distance_in"], 25.0);

    // A frame larger than the camera's sensor: named, exit 2.
    with(&original);
    let frame = series.join("wfc-cubic/001R/25in_0.png");
    image::GrayImage::from_pixel(1100, 50, image::Luma([100]))
        .save(&frame)
        .unwrap();
    let out = simulate();
    assert_bad_input(&out, "wfc-cubic/001R/25in_0.png");
    assert_bad_input(&out, "larger than the 1024×768 px sensor");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn capture_takes_an_eye_image_at_the_scale_its_iris_diameter_gives() {
    let dir = scratch("frames-image");
    let eyes = dir.join("eyes");
    ok(wfiris(&[
        "synth",
        "--identities",
        "1",
        "--images-per-eye",
        "1",
        "--out",
        eyes.to_str().unwrap(),
    ]));
    let image = eyes.join("001L/001L_1.png");
    let frame = dir.join("one.png");
    // Thin lens at best focus (21.5 in, efl 50 mm): m = 50/(546.1 − 50); the iris spans D·m/4.65 µm pixels.
    let m = 50.0 / (21.5 * 25.4 - 50.0);
    for iris_mm in [10.0, 12.0] {
        ok(wfiris(&[
            "capture",
            "--optics",
            "traditional",
            "--distances-in",
            "21.5",
            "--iris-diameter-mm",
            &iris_mm.to_string(),
            "--out",
            frame.to_str().unwrap(),
            image.to_str().unwrap(),
        ]));
        let seg = json(&ok(wfiris(&[
            "segment",
            "--format",
            "json",
            frame.to_str().unwrap(),
        ])));
        let r = seg[0]["limbus"]["r"].as_f64().unwrap();
        let want = iris_mm * m / 4.65e-3 / 2.0;
        assert!(
            (r / want - 1.0).abs() < 0.02,
            "{iris_mm} mm: r {r} px, want {want}"
        );
        // The ISO/IEC 29794-6 iris radius is the limbus circle's, in every format.
        assert_eq!(seg[0]["iso_quality"]["iris_radius_px"].as_f64(), Some(r));
        let csv = String::from_utf8(
            ok(wfiris(&[
                "segment",
                "--format",
                "csv",
                frame.to_str().unwrap(),
            ]))
            .stdout,
        )
        .unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 2, "{csv}");
        let col = lines[0].split(',').position(|c| c == "iris_r_px").unwrap();
        let csv_r: f64 = lines[1].split(',').nth(col).unwrap().parse().unwrap();
        assert!((csv_r - r).abs() < 1e-3, "{csv_r} vs {r}");
    }
    // One eye has no impostor, and a file that is not an eye is named.
    assert_bad_input(
        &wfiris(&[
            "capture",
            "--eye",
            "impostor",
            "--out",
            frame.to_str().unwrap(),
            image.to_str().unwrap(),
        ]),
        "has no impostor",
    );
    let not_eye = dir.join("flat.png");
    image::GrayImage::from_pixel(200, 150, image::Luma([128]))
        .save(&not_eye)
        .unwrap();
    assert_bad_input(
        &wfiris(&[
            "capture",
            "--distances-in",
            "25",
            "--out",
            frame.to_str().unwrap(),
            not_eye.to_str().unwrap(),
        ]),
        "flat.png: not usable as an eye image",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_camera_files_adc_depth_and_black_level_are_its_frames() {
    let dir = scratch("frames-adc");
    // wfc-cubic with a 12-bit ADC and a 64 DN pedestal.
    let shown = String::from_utf8(wfiris(&["optics", "show", "wfc-cubic"]).stdout).unwrap();
    assert!(shown.contains("adc_bits = 10") && shown.contains("black_level_dn = 0"));
    let cam = dir.join("cam12.toml");
    std::fs::write(
        &cam,
        shown
            .replacen("name = \"wfc-cubic\"", "name = \"cam12\"", 1)
            .replacen("adc_bits = 10", "adc_bits = 12", 1)
            .replacen("black_level_dn = 0", "black_level_dn = 64", 1),
    )
    .unwrap();
    let c = cam.to_str().unwrap();
    let series = dir.join("series");
    let s = series.to_str().unwrap();
    let sweep = ["--optics", c, "--distances-in", "21:25:4", "--trials", "1"];
    ok(wfiris(&[&["capture", "--out", s][..], &sweep].concat()));
    // The frames hold the pedestal (read as a 12-bit frame, every DN is at least 64 above 0 …).
    let frame = series.join("cam12/001L/21in_0.png");
    let img = image::open(&frame).unwrap().into_luma16();
    let least = img.pixels().map(|p| p.0[0]).min().unwrap() as f64 * 4095.0 / 65535.0;
    assert!(least.round() >= 64.0, "{least}");
    // … and read back through the camera file they give the in-memory sweep, byte for byte.
    let from_files = ok(wfiris(&[
        "simulate",
        "--captures",
        s,
        "--optics",
        c,
        "--format",
        "json",
    ]));
    let in_memory = ok(wfiris(
        &[&["simulate", "--format", "json"][..], &sweep].concat(),
    ));
    assert_eq!(
        String::from_utf8_lossy(&from_files.stdout),
        String::from_utf8_lossy(&in_memory.stdout)
    );
    // A 12-bit frame is not a 10-bit camera's.
    assert_bad_input(
        &wfiris(&[
            "decode",
            "--optics",
            "wfc-cubic",
            "--out",
            dir.join("d.png").to_str().unwrap(),
            frame.to_str().unwrap(),
        ]),
        "a 12-bit frame, but the camera's ADC has 10 bits",
    );
    std::fs::remove_dir_all(&dir).ok();
}
