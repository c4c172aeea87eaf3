//! `wfiris design` on a small budget: the camera file it writes is accepted by the other commands, the report is
//! complete, and bad design files are refused with one line.

mod common;

use common::{assert_bad_input, scratch, wfiris};

const SMALL: &str = r#"
name = "tiny-design"
[mask]
terms = [3, 5]
start_waves = [10.0, 0.0]
step_waves = [3.0, 2.0]
[range]
distances = "18:28:2"
[optimizer]
restarts = 2
max_evaluations = 60
[task]
enabled = false
[tolerance]
samples = 0
"#;

#[test]
fn a_small_design_writes_a_usable_camera_file_and_a_report() {
    let dir = scratch("design");
    let config = dir.join("design.toml");
    std::fs::write(&config, SMALL).unwrap();
    let out = dir.join("tiny.toml");
    let run = wfiris(&[
        "design",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--format",
        "json",
        "--trials",
        "1",
        "--distances-in",
        "18:28:5",
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let design = &v["design"];
    assert_eq!(design["name"], "tiny-design");
    assert!(design["evaluations"].as_u64().unwrap() <= 70);
    // The optimiser never returns something worse than where it started.
    assert!(
        design["evaluation"]["merit"].as_f64().unwrap()
            <= design["start"]["merit"].as_f64().unwrap()
    );
    assert_eq!(v["comparison"].as_array().unwrap().len(), 3);
    // The camera file is a camera file: `optics show` reads it back, with the two free terms in its mask.
    let show = wfiris(&["optics", "show", out.to_str().unwrap()]);
    assert!(
        show.status.success(),
        "{}",
        String::from_utf8_lossy(&show.stderr)
    );
    let text = String::from_utf8_lossy(&show.stdout);
    assert!(
        text.contains("name = \"tiny-design\"") && text.contains("separable-polynomial"),
        "{text}"
    );
    let report = dir.join("tiny-report");
    for f in [
        "index.html",
        "design.json",
        "mask.png",
        "mtf.png",
        "mtf-decoded.png",
        "ptf-decoded.png",
        "score.png",
    ] {
        assert!(report.join(f).is_file(), "{f} missing");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_design_files_are_refused_with_one_line() {
    let dir = scratch("design-bad");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let cases = [
        (write("kind.toml", "[mask]\nkind = \"spline\""), "mask.kind"),
        (
            write("nan.toml", "[merit]\nweight_noise = nan"),
            "merit.weight_noise",
        ),
        (
            write("range.toml", "[range]\ndistances = \"18:28:0\""),
            "range.distances",
        ),
        (
            write("base.toml", "base = \"no-such-camera\""),
            "no-such-camera",
        ),
        (write("broken.toml", "[mask\n"), "broken.toml"),
        (
            write("field.toml", "[range]\nfield = [[0.0, 1.5]]"),
            "range.field",
        ),
        (write("sensor.toml", "sensor = \"icx999\""), "icx999"),
    ];
    for (path, needle) in &cases {
        let out = dir.join("never.toml");
        assert_bad_input(
            &wfiris(&[
                "design",
                "--config",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ]),
            needle,
        );
        assert!(!out.exists());
    }
    assert_bad_input(
        &wfiris(&[
            "design",
            "--config",
            dir.join("missing.toml").to_str().unwrap(),
        ]),
        "missing.toml",
    );
    // A sensor that is no preset, on the command line: refused before any work.
    let out = dir.join("never.toml");
    assert_bad_input(
        &wfiris(&[
            "design",
            "--sensor",
            "icx999",
            "--out",
            out.to_str().unwrap(),
        ]),
        "icx999",
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_printed_default_is_the_shipped_design_file() {
    let out = wfiris(&["design", "--print-config"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("name = \"wfc-designed\"") && text.contains("max_pv_sag_um = 40.0"),
        "{text}"
    );
}
