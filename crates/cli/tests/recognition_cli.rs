//! Recognition end to end through the CLI: synthetic eyes enrol, verify and identify; bad input of every kind is a
//! one-line error with exit code 2 and leaves the gallery as it was; `evaluate --folds` splits by eye and refuses a
//! number of folds outside 2..=eyes; and, where the data is present, the CASIA-IrisV1 evaluation meets issue 3's
//! figures (its 5-fold cross-validation, with CI=true, the held-out targets).

mod common;

use common::{assert_bad_input, assert_error, in_ci, scratch, shared_data, wfiris};

use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn enroll(db: &Path, id: &str, eye: &str, images: &[&Path]) -> std::process::Output {
    let mut args = vec!["enroll", "--db", s(db), "--id", id, "--eye", eye];
    args.extend(images.iter().map(|p| s(p)));
    wfiris(&args)
}

fn synth(dir: &Path, identities: &str, images: &str) {
    let out = wfiris(&[
        "synth",
        "--identities",
        identities,
        "--images-per-eye",
        images,
        "--out",
        s(dir),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn gallery_subjects(db: &Path) -> usize {
    let out = wfiris(&["gallery", "list", "--db", s(db)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice::<serde_json::Value>(&out.stdout)
        .unwrap()
        .as_array()
        .unwrap()
        .len()
}

#[test]
fn enrol_verify_identify_on_synthetic_eyes() {
    let dir = scratch("flow");
    synth(&dir.join("eyes"), "3", "4");
    let db = dir.join("g.db");
    let img = |eye: &str, k: u32| dir.join("eyes").join(eye).join(format!("{eye}_{k}.png"));
    for (id, eye, folder) in [
        ("p1", "left", "001L"),
        ("p1", "right", "001R"),
        ("p2", "left", "002L"),
    ] {
        let out = wfiris(&[
            "enroll",
            "--db",
            s(&db),
            "--id",
            id,
            "--eye",
            eye,
            s(&img(folder, 1)),
            s(&img(folder, 2)),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        // Two templates are stored as given, with the advice to enrol three.
        let said = String::from_utf8_lossy(&out.stderr);
        assert!(said.contains("it holds 2: enrol at least 3"), "{said}");
    }
    // A third, appended, meets the recommendation: no advice.
    let out = wfiris(&[
        "enroll",
        "--db",
        s(&db),
        "--id",
        "p1",
        "--eye",
        "left",
        "--append",
        s(&img("001L", 4)),
    ]);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{said}");
    assert_eq!(said.trim(), "enrolled 1 template(s) of p1 (left)");
    let verify = |id: &str, probe: &Path| -> serde_json::Value {
        let out = wfiris(&["verify", "--db", s(&db), "--id", id, s(probe)]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        // Exit 0 for a match, 1 for a valid non-match: scripts can branch on it.
        let want = if v["decision"] == "accept" { 0 } else { 1 };
        assert_eq!(
            out.status.code(),
            Some(want),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        v
    };
    assert_eq!(verify("p1", &img("001L", 3))["decision"], "accept");
    assert_eq!(verify("p2", &img("001L", 3))["decision"], "reject");
    // Left and right of one person are different eyes.
    let v = verify("p2", &img("002L", 3));
    assert_eq!(v["decision"], "accept");
    let out = wfiris(&["identify", "--db", s(&db), s(&img("001R", 3)), "--top", "3"]);
    let ranked: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(ranked[0]["id"], "p1");
    assert_eq!(ranked[0]["eye"], "right");
    assert_eq!(ranked[1]["accepted"], false);
    let out = wfiris(&["gallery", "remove", "--db", s(&db), "--id", "p2"]);
    assert!(out.status.success());
    assert_eq!(gallery_subjects(&db), 2);
    std::fs::remove_dir_all(dir).ok();
}

/// A gallery written by a newer wfiris (a schema above the one this binary reads) is refused by every command that
/// opens it, in one line with exit code 2, and left byte for byte as it was.
#[test]
fn a_gallery_of_a_newer_schema_is_refused_and_left_as_it_was() {
    let dir = scratch("newer-schema");
    synth(&dir.join("eyes"), "1", "2");
    let (first, second) = (
        dir.join("eyes/001L/001L_1.png"),
        dir.join("eyes/001L/001L_2.png"),
    );
    let db = dir.join("g.db");
    assert!(enroll(&db, "p1", "left", &[&first]).status.success());
    {
        // What a later version would write: the same file, a higher schema number.
        let c = rusqlite::Connection::open(&db).unwrap();
        let version: i32 = c
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .unwrap();
        c.execute_batch(&format!("PRAGMA user_version = {};", version + 1))
            .unwrap();
    }
    let before = std::fs::read(&db).unwrap();
    for out in [
        wfiris(&["gallery", "list", "--db", s(&db)]),
        wfiris(&["verify", "--db", s(&db), "--id", "p1", s(&second)]),
        wfiris(&["identify", "--db", s(&db), s(&second)]),
        enroll(&db, "p2", "left", &[&second]),
        wfiris(&["gallery", "remove", "--db", s(&db), "--id", "p1"]),
    ] {
        assert_bad_input(&out, "newer wfiris");
    }
    assert_eq!(
        std::fs::read(&db).unwrap(),
        before,
        "the gallery was written to"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn bad_images_are_refused_and_the_gallery_keeps_its_enrolments() {
    let dir = scratch("bad");
    synth(&dir.join("eyes"), "1", "1");
    let good = dir.join("eyes/001L/001L_1.png");
    let db = dir.join("g.db");
    assert!(enroll(&db, "p1", "left", &[&good]).status.success());

    let blank = dir.join("blank.png");
    image::GrayImage::from_pixel(320, 280, image::Luma([128]))
        .save(&blank)
        .unwrap();
    let noise = dir.join("noise.png");
    let mut x = 12345u32;
    image::GrayImage::from_fn(320, 280, |_, _| {
        x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
        image::Luma([(x >> 24) as u8])
    })
    .save(&noise)
    .unwrap();
    let gradient = dir.join("gradient.png");
    image::GrayImage::from_fn(320, 280, |i, j| image::Luma([((i + j) / 3) as u8]))
        .save(&gradient)
        .unwrap();
    let jpeg = dir.join("eye.jpg");
    image::open(&good).unwrap().to_luma8().save(&jpeg).unwrap();
    let bytes = std::fs::read(&jpeg).unwrap();
    let truncated = dir.join("truncated.jpg");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let empty = dir.join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    let text = dir.join("notes.png");
    std::fs::write(&text, b"not an image at all").unwrap();

    for (file, needle) in [
        (&blank, "blank image"),
        (&noise, "not usable as an eye image"),
        (&gradient, "not usable as an eye image"),
        (&truncated, "truncated JPEG"),
        (&empty, "empty file"),
        (&text, "not an image"),
        (&dir.join("missing.png"), "missing.png"),
    ] {
        assert_bad_input(
            &wfiris(&[
                "enroll",
                "--db",
                s(&db),
                "--id",
                "p2",
                "--eye",
                "left",
                s(file),
            ]),
            needle,
        );
        assert_bad_input(
            &wfiris(&["verify", "--db", s(&db), "--id", "p1", s(file)]),
            needle,
        );
    }
    // A bad image among good ones refuses the whole enrolment.
    assert_bad_input(
        &wfiris(&[
            "enroll",
            "--db",
            s(&db),
            "--id",
            "p3",
            "--eye",
            "left",
            s(&good),
            s(&blank),
        ]),
        "blank",
    );
    assert_eq!(gallery_subjects(&db), 1);
    assert_bad_input(
        &wfiris(&[
            "enroll",
            "--db",
            s(&db),
            "--id",
            "p3",
            "--eye",
            "middle",
            s(&good),
        ]),
        "eye",
    );
    assert_bad_input(
        &wfiris(&["verify", "--db", s(&db), "--id", "nobody", s(&good)]),
        "no enrolment for 'nobody'",
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn locked_damaged_and_tampered_galleries_are_clear_errors() {
    let dir = scratch("db");
    synth(&dir.join("eyes"), "1", "2");
    let good = dir.join("eyes/001L/001L_1.png");
    let probe = dir.join("eyes/001L/001L_2.png");
    let db = dir.join("g.db");
    assert!(enroll(&db, "p1", "left", &[&good]).status.success());

    // Locked by another writer: a storage condition (exit 3), to retry.
    let other = rusqlite::Connection::open(&db).unwrap();
    other.execute_batch("BEGIN EXCLUSIVE").unwrap();
    assert_error(
        &wfiris(&[
            "enroll",
            "--db",
            s(&db),
            "--id",
            "p2",
            "--eye",
            "left",
            s(&good),
        ]),
        3,
        "locked",
    );
    other.execute_batch("ROLLBACK").unwrap();
    drop(other);
    assert_eq!(gallery_subjects(&db), 1);

    // A stored template damaged in place.
    let raw = rusqlite::Connection::open(&db).unwrap();
    raw.execute("UPDATE templates SET template = zeroblob(64)", [])
        .unwrap();
    drop(raw);
    assert_error(
        &wfiris(&["verify", "--db", s(&db), "--id", "p1", s(&probe)]),
        3,
        "unreadable",
    );

    // Not a database at all.
    let junk = dir.join("junk.db");
    std::fs::write(&junk, vec![0x42u8; 8192]).unwrap();
    assert_error(
        &wfiris(&["gallery", "list", "--db", s(&junk)]),
        3,
        "damaged or not a wfiris gallery",
    );
    assert_eq!(std::fs::read(&junk).unwrap(), vec![0x42u8; 8192]);
    std::fs::remove_dir_all(dir).ok();
}

/// The open-iris sample (another camera than CASIA's, 640 × 480, lashes and a specular spot) is sharp, and its
/// boundaries were checked on the overlay (docs/recognition.md: pupil radius ≈ 63 px, iris radius ≈ 119 px). A blur
/// measured past the pupil's rise, into the limbus', once read its edge as σ ≈ 25 px and took the limbus for the
/// pupil (pupil radius 109 px).
#[test]
fn the_open_iris_sample_is_segmented_on_its_boundaries() {
    let Some(image) = shared_data("open-iris-sample/anonymized.png", "the open-iris sample") else {
        return;
    };
    let out = wfiris(&["segment", s(&image), "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let seg = &r[0];
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let (pupil_r, limbus_r) = (f(&seg["pupil"]["r"]), f(&seg["limbus"]["r"]));
    assert!(
        (57.0..=69.0).contains(&pupil_r),
        "pupil radius {pupil_r} px"
    );
    assert!(
        (112.0..=126.0).contains(&limbus_r),
        "iris radius {limbus_r} px"
    );
    assert!(
        f(&seg["quality"]["edge_blur_px"]) < 3.0,
        "{}",
        seg["quality"]
    );
    assert!(
        f(&seg["quality"]["usable_iris_fraction"]) > 0.7,
        "{}",
        seg["quality"]
    );
}

#[test]
fn casia_iris_v1_evaluation_meets_the_targets() {
    let Some(data) = shared_data("casia-iris-v1", "CASIA-IrisV1") else {
        return;
    };
    let out = wfiris(&["evaluate", s(&data), "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["images"], 420);
    assert_eq!(r["genuine_pairs"], 1260);
    assert_eq!(r["impostor_pairs"], 86730);
    let eer = r["eer"].as_f64().unwrap();
    let fnmr = r["fnmr_at_fmr"]["0.001"].as_f64().unwrap();
    let fte = r["failed_to_enroll"].as_f64().unwrap() / 420.0;
    println!("CASIA-IrisV1: EER {eer:.4}, FNMR@1e-3 {fnmr:.4}, FTE {fte:.4}");
    assert!(eer <= 0.01, "EER {eer}");
    assert!(fnmr <= 0.03, "FNMR at FMR 1e-3: {fnmr}");
    assert!(fte <= 0.01, "failed to enroll {fte}");
}

#[test]
fn evaluate_folds_are_checked_before_any_work_and_split_by_eye() {
    let dir = scratch("folds");
    // 2 people: 4 eyes of 2 images.
    synth(&dir.join("eyes"), "2", "2");
    let eyes = dir.join("eyes");
    for k in ["0", "1000", "5"] {
        assert_bad_input(
            &wfiris(&["evaluate", s(&eyes), "--folds", k]),
            &format!("--folds: must be in 2..=4 (the number of eyes), got {k}"),
        );
    }
    assert_bad_input(&wfiris(&["evaluate", s(&eyes), "--folds=-2"]), "--folds");
    assert_bad_input(
        &wfiris(&[
            "evaluate",
            s(&eyes),
            "--folds",
            "2",
            "--plot-dir",
            s(&dir.join("plots")),
        ]),
        "--plot-dir",
    );
    // --folds 1 is the plain evaluation.
    let json = |args: &[&str]| -> serde_json::Value {
        let out = wfiris(args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let mut plain = json(&["evaluate", s(&eyes), "--format", "json"]);
    let mut one = json(&["evaluate", s(&eyes), "--format", "json", "--folds", "1"]);
    for r in [&mut plain, &mut one] {
        r.as_object_mut().unwrap().remove("seconds_per_image");
    }
    assert_eq!(plain, one);
    // Two folds of two eyes: each held-out fold has its 2 genuine pairs and the 4 pairs across its two eyes.
    let r = json(&["evaluate", s(&eyes), "--format", "json", "--folds", "2"]);
    assert_eq!(r["folds"], 2);
    assert_eq!(r["eyes"], 4);
    let folds = r["per_fold"].as_array().unwrap();
    assert_eq!(folds[0]["eyes"], serde_json::json!(["001L", "001R"]));
    assert_eq!(folds[1]["eyes"], serde_json::json!(["002L", "002R"]));
    for f in folds {
        assert_eq!(f["held_out"]["genuine_pairs"], 2, "{f}");
        assert_eq!(f["held_out"]["impostor_pairs"], 4, "{f}");
        assert_eq!(f["training"]["eyes"], 2, "{f}");
        assert!(f["chosen"]["max_shift"].is_u64(), "{f}");
    }
    assert_eq!(r["pooled"]["impostor_pairs"], 8);
    // The table names the folds' eyes and the note on resolution.
    let out = wfiris(&["evaluate", s(&eyes), "--folds", "2"]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("001L–001R"), "{table}");
    assert!(table.contains("4 impostor pairs"), "{table}");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn casia_iris_v1_cross_validation_meets_the_targets() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/casia-iris-v1");
    if !in_ci() {
        println!(
            "skipped: the 5-fold cross-validation of CASIA-IrisV1 (all 420 images, 60 grid points a fold) runs with CI=true"
        );
        return;
    }
    assert!(
        data.is_dir(),
        "CI must have ../shared/data/casia-iris-v1 ({})",
        data.display()
    );
    let start = std::time::Instant::now();
    let out = wfiris(&["evaluate", s(&data), "--folds", "5", "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["images"], 420);
    let folds = r["per_fold"].as_array().unwrap();
    assert_eq!(folds.len(), 5);
    for f in folds {
        // 12 eyes of 7 images: 12·C(7,2) genuine pairs and C(84,2) − 252 impostor pairs.
        assert_eq!(f["eyes"].as_array().unwrap().len(), 12);
        assert_eq!(f["held_out"]["genuine_pairs"], 252);
        assert_eq!(f["held_out"]["impostor_pairs"], 3234);
    }
    let mean = |key: &str| r["mean"][key]["mean"].as_f64().unwrap();
    let fnmr = |fmr: &str| r["mean"]["fnmr_at_fmr"][fmr]["mean"].as_f64().unwrap();
    let (eer, fnmr3, fnmr4, fte) = (mean("eer"), fnmr("0.001"), fnmr("0.0001"), mean("fte"));
    println!(
        "CASIA-IrisV1, 5-fold held-out means: EER {eer:.4}, FNMR@1e-3 {fnmr3:.4}, FNMR@1e-4 {fnmr4:.4}, FTE {fte:.4} \
         ({:.0} s)",
        start.elapsed().as_secs_f64()
    );
    assert!(eer <= 0.007, "held-out mean EER {eer}");
    assert!(fnmr3 <= 0.015, "held-out mean FNMR at FMR 1e-3: {fnmr3}");
    assert!(fnmr4 <= 0.025, "held-out mean FNMR at FMR 1e-4: {fnmr4}");
    assert!(fte <= 0.01, "held-out mean FTE {fte}");
}

#[test]
fn segment_reports_iso_quality_and_a_quality_policy_refuses_captures() {
    let dir = scratch("iso-quality");
    synth(&dir.join("eyes"), "1", "2");
    let img = |k: u32| dir.join("eyes").join("001L").join(format!("001L_{k}.png"));
    // segment prints JSON: every ISO/IEC 29794-6 metric of every image, next to the existing quality.
    let out = wfiris(&["segment", s(&img(1))]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let row = &rows[0];
    assert!(row["quality"]["usable_iris_fraction"].is_number(), "{row}");
    let iso = &row["iso_quality"];
    for key in [
        "usable_iris_area_pct",
        "iris_sclera_contrast_pct",
        "iris_pupil_contrast_pct",
        "pupil_boundary_circularity_pct",
        "grey_scale_utilisation_bits",
        "iris_radius_px",
        "pupil_iris_ratio_pct",
        "iris_pupil_concentricity_pct",
        "margin_adequacy_pct",
        "sharpness_pct",
    ] {
        let v = iso[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} in {iso}"));
        assert!(v.is_finite() && v >= 0.0, "{key} = {v}");
    }
    assert!(iso["motion_blur"].is_null(), "{iso}");
    // Without a policy there is no verdict in the row.
    assert!(row.get("quality_failures").is_none(), "{row}");

    // An impossible minimum: enrol and verify refuse the capture, one line naming the metric, value and limit.
    let strict = dir.join("strict.toml");
    std::fs::write(
        &strict,
        "[quality]\nrecommended = false\nmin_iris_radius_px = 10000\n",
    )
    .unwrap();
    let db = dir.join("g.db");
    let out = wfiris(&[
        "enroll",
        "--db",
        s(&db),
        "--id",
        "p1",
        "--eye",
        "left",
        "--config",
        s(&strict),
        s(&img(1)),
    ]);
    assert_bad_input(&out, "refused by the quality policy: iris_radius_px ");
    assert_bad_input(&out, "is below the minimum 10000");
    assert!(String::from_utf8_lossy(&out.stderr).contains("001L_1.png"));
    assert!(enroll(&db, "p1", "left", &[&img(1)]).status.success());
    let out = wfiris(&[
        "verify",
        "--db",
        s(&db),
        "--id",
        "p1",
        "--config",
        s(&strict),
        s(&img(2)),
    ]);
    assert_bad_input(&out, "refused by the quality policy: iris_radius_px ");
    let out = wfiris(&[
        "identify",
        "--db",
        s(&db),
        "--config",
        s(&strict),
        s(&img(2)),
    ]);
    assert_bad_input(&out, "iris_radius_px");
    // segment reports the verdict instead of refusing.
    let out = wfiris(&["segment", "--config", s(&strict), s(&img(2))]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let failures = &rows[0]["quality_failures"];
    assert_eq!(failures[0]["metric"], "iris_radius_px", "{failures}");
    assert_eq!(failures[0]["bound"], "minimum");
    assert_eq!(failures[0]["limit"], 10000.0);
    // A threshold out of range is a settings error naming the key.
    std::fs::write(&strict, "[quality]\nmin_sharpness_pct = 120\n").unwrap();
    let out = wfiris(&[
        "verify",
        "--db",
        s(&db),
        "--id",
        "p1",
        "--config",
        s(&strict),
        s(&img(2)),
    ]);
    assert_bad_input(&out, "quality.min_sharpness_pct");
    std::fs::remove_dir_all(dir).ok();
}
