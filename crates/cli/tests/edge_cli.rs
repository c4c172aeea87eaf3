//! A prototype's MTF from frames: `capture --target edge` writes frames of a slanted edge, `optics edge-mtf`
//! measures them (ISO 12233 e-SFR) against the camera's model; a frame without an edge is bad input.

mod common;

use common::{assert_bad_input, scratch, wfiris};

#[test]
fn captured_edge_frames_measure_within_0_03_of_the_model() {
    let dir = scratch("edge-mtf");
    let series = dir.join("series");
    let out = wfiris(&[
        "capture",
        "--target",
        "edge",
        "--optics",
        "traditional",
        "--distances-in",
        "21",
        "--trials",
        "4",
        "--out",
        series.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frames: Vec<String> = (0..4)
        .map(|t| {
            let p = series.join(format!("traditional/edge/21in_{t}.png"));
            assert!(p.is_file(), "{}", p.display());
            p.to_str().unwrap().to_string()
        })
        .collect();
    let mut args = vec![
        "optics",
        "edge-mtf",
        "--optics",
        "traditional",
        "--distance-in",
        "21",
        "--format",
        "json",
    ];
    args.extend(frames.iter().map(String::as_str));
    let out = wfiris(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["frames"], 4);
    assert!((report["angle_deg"].as_f64().unwrap() - 5.0).abs() < 0.1);
    let worst = report["max_abs_difference_to_nyquist"].as_f64().unwrap();
    assert!(worst <= 0.03, "{worst}");
    let rows = report["rows"].as_array().unwrap();
    // 0 to 0.5 cycles/px in steps of 0.025; each row's difference is measured − model.
    assert_eq!(rows.len(), 21);
    for r in rows {
        let (m, o, d) = (
            r["measured"].as_f64().unwrap(),
            r["model"].as_f64().unwrap(),
            r["difference"].as_f64().unwrap(),
        );
        assert!((m - o - d).abs() < 1e-5 && d.abs() <= worst + 1e-6);
    }
    // One frame in a .png file; CSV has a header and the same rows.
    let one = dir.join("one.png");
    let out = wfiris(&[
        "capture",
        "--target",
        "edge",
        "--optics",
        "wfc-cubic",
        "--distances-in",
        "21.5",
        "--out",
        one.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = wfiris(&[
        "optics",
        "edge-mtf",
        one.to_str().unwrap(),
        "--optics",
        "wfc-cubic",
        "--distance-in",
        "21.5",
        "--format",
        "csv",
        "--freqs-cycles-per-px",
        "0,0.25,0.5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        csv.lines().next(),
        Some("cycles_per_px,lpmm,measured,model,difference")
    );
    assert_eq!(csv.lines().count(), 4);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_frame_without_an_edge_is_a_one_line_error_with_exit_2() {
    let dir = scratch("edge-none");
    let flat = dir.join("flat.png");
    image::GrayImage::from_pixel(128, 96, image::Luma([120u8]))
        .save(&flat)
        .unwrap();
    let f = flat.to_str().unwrap();
    let out = wfiris(&[
        "optics",
        "edge-mtf",
        f,
        "--optics",
        "traditional",
        "--distance-in",
        "21.5",
    ]);
    assert_bad_input(&out, "no edge found");
    let out = wfiris(&[
        "optics",
        "edge-mtf",
        f,
        "--optics",
        "traditional",
        "--distance-in",
        "21.5",
        "--roi",
        "0,0,8,8",
    ]);
    assert_bad_input(&out, "too small");
    let out = wfiris(&[
        "optics",
        "edge-mtf",
        f,
        "--optics",
        "traditional",
        "--distance-in",
        "21.5",
        "--roi",
        "1,2,3",
    ]);
    assert_bad_input(&out, "--roi");
    let missing = dir.join("missing.png");
    let out = wfiris(&[
        "optics",
        "edge-mtf",
        missing.to_str().unwrap(),
        "--optics",
        "traditional",
        "--distance-in",
        "21.5",
    ]);
    assert_bad_input(&out, "missing.png");
    // An unbounded request is refused before any frame is written.
    let out_dir = dir.join("edges");
    let out = wfiris(&[
        "capture",
        "--target",
        "edge",
        "--trials",
        "100000",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_bad_input(&out, "--trials");
    assert!(!out_dir.exists());
    std::fs::remove_dir_all(&dir).ok();
}
