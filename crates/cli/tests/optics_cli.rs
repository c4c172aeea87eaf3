//! `wfiris optics ...` end to end: outputs checked against physics, bad input against the one-line-error contract.

mod common;

use common::{assert_bad_input, scratch, wfiris};

fn diffraction_limited(nu: f64) -> f64 {
    let phi = nu.min(1.0).acos();
    2.0 / std::f64::consts::PI * (phi - phi.cos() * phi.sin())
}

#[test]
fn mtf_json_has_the_documented_shape_and_physics() {
    let out = wfiris(&[
        "optics",
        "mtf",
        "--optics",
        "traditional",
        "--distances-in",
        "18:28:0.5",
        "--freqs-lpmm",
        "0,20,100",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["optics"], "traditional");
    assert_eq!(v["freqs_lpmm"].as_array().unwrap().len(), 3);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 21);
    assert_eq!(rows[0]["distance_in"], 18.0);
    assert!((rows[0]["w020_waves"].as_f64().unwrap() - 11.645).abs() < 0.001);
    let focus = rows.iter().find(|r| r["distance_in"] == 21.5).unwrap();
    let mtf: Vec<f64> = focus["mtf"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!((mtf[0] - 1.0).abs() < 1e-6);
    // The preset lens, corrected at infinity, has −0.25 wave of spherical aberration at 21.5 in (docs/optics.md):
    // in focus its MTF is a little under the diffraction limit, more so at higher frequencies.
    assert!((focus["w040_waves"].as_f64().unwrap() + 0.252).abs() < 0.001);
    let fc = 1.0 / (780e-6 * 3.5);
    let below: Vec<f64> = mtf
        .iter()
        .zip([0.0, 20.0, 100.0])
        .map(|(m, f)| diffraction_limited(f / fc) - m)
        .collect();
    assert!(below[0].abs() < 1e-6);
    assert!(below[1] > 0.0 && below[1] < 0.04, "{below:?}");
    assert!(below[2] > below[1] && below[2] < 0.15, "{below:?}");
}

#[test]
fn pixel_flag_multiplies_in_the_pixel_sinc() {
    let get = |pixel: bool| {
        let mut args = vec![
            "optics",
            "mtf",
            "--optics",
            "traditional",
            "--distances-in",
            "21.5",
            "--freqs-lpmm",
            "107.5",
            "--format",
            "json",
        ];
        if pixel {
            args.push("--pixel");
        }
        let v: serde_json::Value = serde_json::from_slice(&wfiris(&args).stdout).unwrap();
        v["rows"][0]["mtf"][0].as_f64().unwrap()
    };
    // At Nyquist, sinc(π/2) = 2/π.
    let ratio = get(true) / get(false);
    assert!((ratio - 2.0 / std::f64::consts::PI).abs() < 2e-3, "{ratio}");
}

#[test]
fn shown_preset_is_a_camera_file_that_gives_the_same_mtf() {
    let dir = scratch("show");
    let out = wfiris(&["optics", "show", "wfc-cubic"]);
    assert!(out.status.success());
    let file = dir.join("cam.toml");
    std::fs::write(&file, &out.stdout).unwrap();
    let args = |optics: &str| {
        wfiris(&[
            "optics",
            "mtf",
            "--optics",
            optics,
            "--distances-in",
            "18,28",
            "--freqs-lpmm",
            "10,60",
            "--format",
            "csv",
        ])
        .stdout
    };
    let from_file = String::from_utf8(args(file.to_str().unwrap())).unwrap();
    assert_eq!(from_file, String::from_utf8(args("wfc-cubic")).unwrap());
    assert!(from_file
        .starts_with("distance_in,distance_mm,w020_waves,w040_waves,mtf_10lpmm,mtf_60lpmm\n"));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn psf_and_plots_write_their_files() {
    let dir = scratch("plots");
    let psf_png = dir.join("psf.png");
    let out = wfiris(&[
        "optics",
        "psf",
        "--optics",
        "wfc-cubic",
        "--distance-in",
        "20",
        "--out",
        psf_png.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let size = v["size"].as_u64().unwrap() as usize;
    assert_eq!(v["psf"].as_array().unwrap().len(), size);
    assert!(image_size(&psf_png) >= 400);
    for (kind, name) in [
        ("mtf", "mtf.png"),
        ("ptf", "ptf.svg"),
        ("mask", "mask.png"),
        ("mask", "mask.svg"),
    ] {
        let path = dir.join(name);
        let out = wfiris(&[
            "optics",
            "plot",
            "--optics",
            "wfc-cubic",
            "--kind",
            kind,
            "--out",
            path.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{kind}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(std::fs::metadata(&path).unwrap().len() > 1000, "{name}");
    }
    assert_bad_input(
        &wfiris(&[
            "optics",
            "plot",
            "--optics",
            "traditional",
            "--kind",
            "mask",
            "--out",
            "x.png",
        ]),
        "no phase mask",
    );
    assert_bad_input(
        &wfiris(&[
            "optics",
            "plot",
            "--optics",
            "traditional",
            "--kind",
            "mtf",
            "--out",
            "x.gif",
        ]),
        ".png or .svg",
    );
    std::fs::remove_dir_all(dir).ok();
}

fn image_size(path: &std::path::Path) -> u32 {
    let bytes = std::fs::read(path).unwrap();
    // PNG IHDR width, big-endian at byte 16.
    u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]])
}

#[test]
fn bad_input_is_one_line_and_exit_code_2() {
    let mtf = |optics: &str, distances: &str| {
        wfiris(&[
            "optics",
            "mtf",
            "--optics",
            optics,
            "--distances-in",
            distances,
            "--freqs-lpmm",
            "10",
        ])
    };
    assert_bad_input(
        &mtf("no-such-camera", "20"),
        "unknown camera preset 'no-such-camera'",
    );
    assert_bad_input(&mtf("traditional", "-20"), "--distances-in");
    assert_bad_input(&mtf("traditional", "0"), "--distances-in");
    assert_bad_input(&mtf("traditional", "18:28:0"), "step must not be zero");
    assert_bad_input(&mtf("traditional", "18:28:0.5ft"), "unknown unit 'ft'");
    assert_bad_input(&mtf("traditional", "1"), "focal length");
    assert_bad_input(
        &wfiris(&[
            "optics",
            "mtf",
            "--optics",
            "traditional",
            "--distances-in",
            "20",
            "--freqs-lpmm",
            "-5",
        ]),
        "--freqs-lpmm",
    );
    let dir = scratch("bad");
    let good = String::from_utf8(wfiris(&["optics", "show", "traditional"]).stdout).unwrap();
    for (from, to, field) in [
        ("f_number = 3.5", "f_number = 0.0", "lens.f_number"),
        ("f_number = 3.5", "f_number = -1.0", "lens.f_number"),
        ("f_number = 3.5", "f_number = nan", "lens.f_number"),
        (
            "wavelength_nm = 780.0",
            "wavelength_nm = nan",
            "lens.wavelength_nm",
        ),
        (
            "efl = \"50 mm\"",
            "efl = \"50 ft\"",
            "lens.efl: unknown unit 'ft'",
        ),
        ("pitch = \"4.65 um\"", "pitch = \"nan um\"", "sensor.pitch"),
        (
            "fill_factor = 1.0",
            "fill_factor = 1.0\nbogus = 3",
            "unknown field `bogus`",
        ),
        ("[lens]", "[lens", "line"),
    ] {
        assert!(good.contains(from), "{from}");
        let file = dir.join("cam.toml");
        std::fs::write(&file, good.replacen(from, to, 1)).unwrap();
        assert_bad_input(&mtf(file.to_str().unwrap(), "20"), field);
    }
    assert_bad_input(
        &mtf(dir.join("missing.toml").to_str().unwrap(), "20"),
        "unknown camera preset",
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn the_field_of_view_on_either_sensor_is_its_size_over_the_magnification() {
    let fov = |sensor: &str| {
        let out = wfiris(&[
            "optics",
            "fov",
            "--optics",
            "traditional",
            "--sensor",
            sensor,
            "--distances-in",
            "28",
            "--format",
            "json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    // By hand at 28 in (m = 55.039 / 711.2 = 0.077389): 1024 × 4.65 µm / m = 61.53 mm; 1392 × 6.45 µm / m = 116.02 mm.
    for (sensor, width_mm, px) in [
        ("1/3-in", 61.53, (1024, 768)),
        ("icx285", 116.02, (1392, 1040)),
    ] {
        let v = fov(sensor);
        assert_eq!(v["sensor_px"][0], px.0);
        assert_eq!(v["sensor_px"][1], px.1);
        let w = v["rows"][0]["width_mm"].as_f64().unwrap();
        assert!((w - width_mm).abs() < 0.02, "{sensor}: {w}");
    }
    assert_bad_input(
        &wfiris(&["optics", "fov", "--sensor", "full-frame"]),
        "unknown sensor",
    );
    assert_bad_input(
        &wfiris(&["optics", "fov", "--distances-in", "1"]),
        "focal length",
    );
}
