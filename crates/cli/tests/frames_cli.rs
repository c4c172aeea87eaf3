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
    // The simulation over the default range (the bank's design range) with two trials: its 25 in row.
    let sim = json(&wfiris(&[
        "simulate",
        "--optics",
        "wfc-cubic",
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
    // The estimate from the iris diameter (11 mm assumed) lands near the true 22 in.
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
