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

#[test]
fn off_axis_reports_the_thin_lens_astigmatism_and_the_cos4_fall_off() {
    let dir = scratch("off-axis");
    let shown = wfiris(&["optics", "show", "traditional"]);
    assert!(shown.status.success());
    let toml = String::from_utf8(shown.stdout).unwrap().replacen(
        "\n[sensor]",
        "\n[lens.field]\nmodel = \"thin-lens\"\n\n[sensor]",
        1,
    );
    let path = dir.join("singlet.toml");
    std::fs::write(&path, toml).unwrap();
    let out = wfiris(&[
        "optics",
        "off-axis",
        "--optics",
        path.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let (centre, corner) = (&rows[0], &rows[3]);
    assert_eq!(centre["relative_illumination"], 1.0);
    assert_eq!(centre["w222_waves"], 0.0);
    // By hand at 21.5 in: the corner 2.976 mm off the axis sees an object point 29.52 mm off it (m = 0.10082); the
    // chief ray's slope 0.05406 and y = 7.1429 mm give H = 0.3862 mm, W222 = −H²K/2λ = −1.912 waves, and the
    // undeviated chief ray leaves the lens at 2.976/55.04 = 0.05406: cos⁴ = 0.99418.
    let w222 = corner["w222_waves"].as_f64().unwrap();
    assert!((w222 + 1.912).abs() < 0.005, "{w222}");
    let ri = corner["relative_illumination"].as_f64().unwrap();
    assert!((ri - 0.99418).abs() < 2e-4, "{ri}");
    // Astigmatism costs the corner's MTF; the centre keeps the lens's own.
    assert!(
        corner["mtf_tangential"].as_f64().unwrap()
            < 0.5 * centre["mtf_tangential"].as_f64().unwrap()
    );
    assert_bad_input(
        &wfiris(&["optics", "off-axis", "--distance-in", "18,28"]),
        "one distance",
    );
    assert_bad_input(
        &wfiris(&["optics", "off-axis", "--freq-lpmm", "1000"]),
        "--freq-lpmm",
    );
    std::fs::remove_dir_all(&dir).ok();
}
