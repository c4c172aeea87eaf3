//! Hostile and careless input (issue 12): every case is one line on stderr with the documented exit code — 2 for
//! bad input, 3 for I/O and storage, 1 for a valid non-match — never a panic, an abort, Debug text or raw SQL, and
//! nothing stored is lost or rewritten.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{assert_bad_input, assert_error, scratch, wfiris};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn synth(dir: &Path, identities: &str, images: &str) {
    ok(&wfiris(&[
        "synth",
        "--identities",
        identities,
        "--images-per-eye",
        images,
        "--out",
        s(dir),
    ]));
}

/// A camera file: the preset `traditional` with `edit` applied to its text.
fn camera_file(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> String {
    let out = wfiris(&["optics", "show", "traditional"]);
    ok(&out);
    let path = dir.join(name);
    std::fs::write(&path, edit(String::from_utf8(out.stdout).unwrap())).unwrap();
    path.display().to_string()
}

fn running_as_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

#[test]
fn sizes_beyond_their_limits_are_refused_before_any_allocation() {
    let dir = scratch("limits");
    // Ranges that overflow any count, or exceed the number of planes one request images.
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--optics",
            "traditional",
            "--distances-in",
            "1:1e20:1",
            "--trials",
            "1",
        ]),
        "--distances-in",
    );
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--optics",
            "traditional",
            "--distances-in",
            "20",
            "--trials",
            "18446744073709551615",
        ]),
        "--trials",
    );
    // The design range is read, and bounded, as the sweep's is.
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--optics",
            "wfc-cubic",
            "--distances-in",
            "20",
            "--design-distances-in",
            "1:1e20:1",
            "--trials",
            "1",
        ]),
        "--design-distances-in",
    );
    for range in ["1:1e20:1", "18:28:0.000125"] {
        assert_bad_input(
            &wfiris(&[
                "optics",
                "mtf",
                "--optics",
                "traditional",
                "--distances-in",
                range,
                "--freqs-lpmm",
                "10",
            ]),
            "distances",
        );
    }
    // Each inside its own range, together 137 GB of FFT: refused against the memory budget.
    let big = camera_file(&dir, "big.toml", |t| {
        t.replace("pupil_samples = 512", "pupil_samples = 8192")
            .replace("oversampling = 2.0", "oversampling = 16.0")
    });
    let t = Instant::now();
    assert_bad_input(
        &wfiris(&[
            "optics",
            "mtf",
            "--optics",
            &big,
            "--distances-in",
            "20",
            "--freqs-lpmm",
            "10",
        ]),
        "memory budget",
    );
    assert!(
        t.elapsed() < Duration::from_secs(10),
        "refused before working"
    );
    // A tighter budget refuses the default sampling too; a budget that is not an amount is bad input.
    assert_bad_input(
        &wfiris(&[
            "--memory-budget",
            "1MB",
            "optics",
            "mtf",
            "--optics",
            "traditional",
            "--distances-in",
            "20",
            "--freqs-lpmm",
            "10",
        ]),
        "needs about",
    );
    assert_bad_input(
        &wfiris(&["optics", "list", "--memory-budget", "lots"]),
        "--memory-budget",
    );
    // A lens no one can make.
    let fast = camera_file(&dir, "fast.toml", |t| {
        t.replace("f_number = 3.5", "f_number = 1e-300")
    });
    assert_bad_input(
        &wfiris(&[
            "optics",
            "mtf",
            "--optics",
            &fast,
            "--distances-in",
            "20",
            "--freqs-lpmm",
            "10",
        ]),
        "lens.f_number",
    );
    // Simulation counts.
    assert_bad_input(&wfiris(&["simulate", "--sources", "0"]), "--sources");
    assert_bad_input(
        &wfiris(&["simulate", "--iris-diameter-mm", "0"]),
        "--iris-diameter-mm",
    );
    assert_bad_input(
        &wfiris(&["simulate", "--population", "100000"]),
        "--population",
    );
    assert_bad_input(
        &wfiris(&[
            "synth",
            "--identities",
            "100000",
            "--images-per-eye",
            "1000",
            "--out",
            s(&dir.join("s")),
        ]),
        "images",
    );
    assert!(
        !dir.join("s").exists(),
        "nothing written for a refused request"
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn settings_that_would_weaken_a_decision_are_refused() {
    let dir = scratch("settings");
    synth(&dir.join("eyes"), "1", "2");
    let probe = dir.join("eyes/001L/001L_2.png");
    let db = dir.join("g.db");
    ok(&wfiris(&[
        "enroll",
        "--db",
        s(&db),
        "--id",
        "a",
        "--eye",
        "left",
        s(&dir.join("eyes/001L/001L_1.png")),
    ]));
    for (text, needle) in [
        (
            "[matching]\nthreshhold = 0.99\n",
            "line 2 (matching.threshhold)",
        ),
        ("[matching]\nthreshold = -1.0\n", "matching.threshold"),
        ("[matching]\nthreshold = nan\n", "matching.threshold"),
        ("[matching]\nthreshold = 1.5\n", "matching.threshold"),
        ("[bogus]\nx = 1\n", "bogus"),
        ("[normalize]\nradial = 100000000\n", "normalize.radial"),
        (
            "[segment]\nworking_side_px = 100000\n",
            "segment.working_side_px",
        ),
        ("[encoder]\nkind = \"wavelet\"\n", "encoder.kind"),
    ] {
        let cfg = dir.join("r.toml");
        std::fs::write(&cfg, text).unwrap();
        assert_bad_input(
            &wfiris(&[
                "verify",
                "--db",
                s(&db),
                "--id",
                "a",
                "--config",
                s(&cfg),
                s(&probe),
            ]),
            needle,
        );
    }
    // The settings in force can be shown, and read back as they are.
    let out = wfiris(&[
        "verify",
        "--db",
        s(&db),
        "--id",
        "a",
        s(&probe),
        "--print-config",
    ]);
    ok(&out);
    let shown = String::from_utf8(out.stdout).unwrap();
    assert!(shown.contains("threshold = 0.3"), "{shown}");
    let cfg = dir.join("shown.toml");
    std::fs::write(&cfg, &shown).unwrap();
    let out = wfiris(&[
        "verify",
        "--db",
        s(&db),
        "--id",
        "a",
        "--config",
        s(&cfg),
        s(&probe),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn read_commands_never_write_the_gallery_and_refuse_what_is_not_one() {
    let dir = scratch("readonly");
    synth(&dir.join("eyes"), "2", "2");
    let img = |e: &str, k: u32| dir.join("eyes").join(e).join(format!("{e}_{k}.png"));
    let db = dir.join("g.db");
    ok(&wfiris(&[
        "enroll",
        "--db",
        s(&db),
        "--id",
        "a",
        "--eye",
        "left",
        s(&img("001L", 1)),
    ]));
    let before = std::fs::read(&db).unwrap();
    ok(&wfiris(&["gallery", "list", "--db", s(&db)]));
    assert_eq!(
        wfiris(&["verify", "--db", s(&db), "--id", "a", s(&img("001L", 2))])
            .status
            .code(),
        Some(0)
    );
    // A valid comparison that does not match exits 1, with its verdict on stdout.
    let out = wfiris(&["verify", "--db", s(&db), "--id", "a", s(&img("002L", 2))]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("\"decision\": \"reject\""));
    assert!(out.stderr.is_empty());
    assert_eq!(
        wfiris(&["identify", "--db", s(&db), s(&img("002R", 2))])
            .status
            .code(),
        Some(1)
    );
    assert_eq!(
        std::fs::read(&db).unwrap(),
        before,
        "read commands wrote the gallery"
    );

    // A missing gallery is not created by a read; an empty file is not turned into one.
    let missing = dir.join("missing.db");
    assert_bad_input(
        &wfiris(&["gallery", "list", "--db", s(&missing)]),
        "no such gallery",
    );
    assert!(!missing.exists());
    let empty = dir.join("empty.db");
    std::fs::write(&empty, b"").unwrap();
    assert_error(
        &wfiris(&["gallery", "list", "--db", s(&empty)]),
        3,
        "not a wfiris gallery",
    );
    assert_eq!(std::fs::metadata(&empty).unwrap().len(), 0);
    // A folder, a device.
    assert_bad_input(&wfiris(&["gallery", "list", "--db", s(&dir)]), "folder");
    assert_bad_input(
        &wfiris(&[
            "verify",
            "--db",
            "/dev/null",
            "--id",
            "a",
            s(&img("001L", 2)),
        ]),
        "regular file",
    );
    assert_bad_input(
        &wfiris(&[
            "enroll",
            "--db",
            "/dev/null",
            "--id",
            "a",
            "--eye",
            "left",
            s(&img("001L", 2)),
        ]),
        "regular file",
    );
    // A schema damaged in place: named, no raw SQL, the file left as it was.
    let damaged = dir.join("damaged.db");
    std::fs::copy(&db, &damaged).unwrap();
    {
        let c = rusqlite::Connection::open(&damaged).unwrap();
        c.execute_batch("ALTER TABLE templates RENAME COLUMN source TO src")
            .unwrap();
    }
    let bytes = std::fs::read(&damaged).unwrap();
    for args in [
        vec!["gallery", "list", "--db", s(&damaged)],
        vec![
            "verify",
            "--db",
            s(&damaged),
            "--id",
            "a",
            s(&img("001L", 2)),
        ],
        vec![
            "enroll",
            "--db",
            s(&damaged),
            "--id",
            "b",
            "--eye",
            "left",
            s(&img("002L", 1)),
        ],
    ] {
        let out = wfiris(&args);
        assert_error(&out, 3, "no column 'source'");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("SELECT"));
    }
    assert_eq!(std::fs::read(&damaged).unwrap(), bytes);
    // Read-only files and folders: only meaningful when not root (root writes through file modes).
    if running_as_root() {
        println!("skipped the file-mode part: running as root, which file modes do not stop");
    } else {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("ro");
        std::fs::create_dir_all(&ro).unwrap();
        let rodb = ro.join("g.db");
        std::fs::copy(&db, &rodb).unwrap();
        std::fs::set_permissions(&rodb, std::fs::Permissions::from_mode(0o444)).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        ok(&wfiris(&["gallery", "list", "--db", s(&rodb)]));
        assert_eq!(
            wfiris(&["verify", "--db", s(&rodb), "--id", "a", s(&img("001L", 2))])
                .status
                .code(),
            Some(0)
        );
        assert_error(
            &wfiris(&[
                "enroll",
                "--db",
                s(&rodb),
                "--id",
                "b",
                "--eye",
                "left",
                s(&img("002L", 1)),
            ]),
            3,
            "",
        );
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn enrolment_refuses_copies_and_serialises_concurrent_writers() {
    let dir = scratch("enrol-policy");
    synth(&dir.join("eyes"), "2", "3");
    let img = |e: &str, k: u32| dir.join("eyes").join(e).join(format!("{e}_{k}.png"));
    let db = dir.join("g.db");
    let enroll = |extra: &[&str], images: &[&Path]| {
        let mut args = vec!["enroll", "--db", s(&db), "--id", "a", "--eye", "left"];
        args.extend(extra);
        args.extend(images.iter().map(|p| s(p)));
        wfiris(&args)
    };
    let count = || -> i64 {
        rusqlite::Connection::open(&db)
            .unwrap()
            .query_row("SELECT count(*) FROM templates", [], |r| r.get(0))
            .unwrap()
    };
    ok(&enroll(&[], &[&img("001L", 1)]));
    assert_bad_input(&enroll(&[], &[&img("001L", 2)]), "enrolled already");
    assert_bad_input(&enroll(&["--append"], &[&img("001L", 1)]), "same image");
    assert_bad_input(
        &enroll(&[], &[&img("002L", 1), &img("002L", 1)]),
        "same image",
    );
    assert_eq!(count(), 1);
    ok(&enroll(&["--append"], &[&img("001L", 2)]));
    assert_eq!(count(), 2);
    ok(&enroll(&["--replace"], &[&img("001L", 3)]));
    assert_eq!(count(), 1);
    // Six concurrent first enrolments of one new eye: one stores it, the others are refused (or find it locked).
    let spawned: Vec<_> = (0..6)
        .map(|_| {
            Command::new(env!("CARGO_BIN_EXE_wfiris"))
                .args(["enroll", "--db", s(&db), "--id", "d", "--eye", "right"])
                .args([s(&img("002R", 1)), s(&img("002R", 2))])
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let codes: Vec<Option<i32>> = spawned
        .into_iter()
        .map(|c| c.wait_with_output().unwrap().status.code())
        .collect();
    assert_eq!(
        codes.iter().filter(|c| **c == Some(0)).count(),
        1,
        "{codes:?}"
    );
    assert!(
        codes.iter().all(|c| matches!(c, Some(0 | 2 | 3))),
        "{codes:?}"
    );
    let d: i64 = rusqlite::Connection::open(&db)
        .unwrap()
        .query_row(
            "SELECT count(*) FROM templates WHERE subject = 'd'",
            [],
            |r| r.get(0),
        )
        .unwrap();
    assert_eq!(d, 2, "one enrolment's two templates, no copies");
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn an_enrolment_killed_at_any_moment_stores_all_of_itself_or_nothing() {
    let dir = scratch("kill");
    synth(&dir.join("eyes"), "1", "30");
    let db = dir.join("g.db");
    let files: Vec<String> = (1..=30)
        .map(|k| s(&dir.join(format!("eyes/001L/001L_{k}.png"))).to_string())
        .collect();
    ok(&wfiris(&[
        "enroll",
        "--db",
        s(&db),
        "--id",
        "earlier",
        "--eye",
        "left",
        &files[0],
    ]));
    for (i, delay_ms) in [5u64, 40, 120, 250, 400, 700].into_iter().enumerate() {
        let id = format!("k{i}");
        let mut child = Command::new(env!("CARGO_BIN_EXE_wfiris"))
            .args(["enroll", "--db", s(&db), "--id", &id, "--eye", "right"])
            .args(&files[1..])
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill(); // SIGKILL
        let _ = child.wait();
        let c = rusqlite::Connection::open(&db).unwrap();
        let n: i64 = c
            .query_row(
                "SELECT count(*) FROM templates WHERE subject = ?1",
                [&id],
                |r| r.get(0),
            )
            .unwrap();
        assert!(
            n == 0 || n == 29,
            "{id} killed after {delay_ms} ms left {n} templates"
        );
        let earlier: i64 = c
            .query_row(
                "SELECT count(*) FROM templates WHERE subject = 'earlier'",
                [],
                |r| r.get(0),
            )
            .unwrap();
        assert_eq!(earlier, 1);
    }
    ok(&wfiris(&["gallery", "list", "--db", s(&db)]));
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn outputs_are_checked_before_the_work_and_paths_stay_inside_their_folders() {
    let dir = scratch("outputs");
    let file = dir.join("a-file");
    std::fs::write(&file, b"x").unwrap();
    // A plot under a file: refused at once, although the run asked for would take minutes.
    let t = Instant::now();
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--trials",
            "1000",
            "--plot",
            s(&file.join("s.png")),
        ]),
        "not a folder",
    );
    assert!(
        t.elapsed() < Duration::from_secs(20),
        "checked before the work"
    );
    assert_bad_input(&wfiris(&["demo", "--out", s(&file)]), "not a folder");
    assert_bad_input(
        &wfiris(&["evaluate", s(&dir), "--plot-dir", s(&file)]),
        "not a folder",
    );
    assert_bad_input(
        &wfiris(&[
            "optics",
            "plot",
            "--optics",
            "wfc-cubic",
            "--kind",
            "mtf",
            "--out",
            s(&dir),
        ]),
        "folder",
    );
    if !running_as_root() {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.join("ro");
        std::fs::create_dir_all(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        assert_error(
            &wfiris(&[
                "simulate",
                "--trials",
                "1000",
                "--plot",
                s(&ro.join("s.png")),
            ]),
            3,
            "cannot write",
        );
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    // Eyes: names inside --eyes, and not one eye as its own impostor.
    synth(&dir.join("eyes"), "2", "2");
    let eyes = s(&dir.join("eyes")).to_string();
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--eyes",
            &eyes,
            "--enrolled",
            "001L",
            "--impostor",
            "001L",
        ]),
        "own impostor",
    );
    for name in ["../eyes/001L", "/etc", "001L/..", ".."] {
        assert_bad_input(
            &wfiris(&[
                "simulate",
                "--eyes",
                &eyes,
                "--enrolled",
                name,
                "--impostor",
                "002L",
            ]),
            "not the name of an eye folder",
        );
    }
    std::fs::remove_dir_all(dir).ok();
}

#[test]
fn failures_are_each_named_and_an_empty_evaluation_is_an_error() {
    let dir = scratch("names");
    synth(&dir.join("eyes"), "1", "1");
    let good = dir.join("eyes/001L/001L_1.png");
    let zero = dir.join("zero.png");
    std::fs::write(&zero, b"").unwrap();
    let text = dir.join("random.png");
    std::fs::write(&text, b"not a png at all").unwrap();
    let out = wfiris(&["segment", s(&zero), s(&good), s(&text)]);
    assert_bad_input(&out, "2 of 3 images failed");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("zero.png") && stderr.contains("random.png"),
        "{stderr}"
    );
    let rows: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 3);
    assert!(rows[0]["error"].as_str().unwrap().contains("empty"));
    assert!(rows[1]["pupil"].is_object());
    // Every image of the folder fails: no rates of nothing.
    let bad = dir.join("bad");
    for eye in ["a", "b"] {
        std::fs::create_dir_all(bad.join(eye)).unwrap();
        std::fs::write(bad.join(eye).join("1.png"), b"junk").unwrap();
    }
    assert_bad_input(&wfiris(&["evaluate", s(&bad)]), "too few to compare");
    std::fs::remove_dir_all(dir).ok();
}

/// The second hostile sweep (issue 12): pipes, devices and endless files, a design that steps past the camera
/// file's limits, gallery blobs of any size, settings that made impostors match or compared codes of other
/// normalisations, mixed-encoder galleries, one-eye evaluations, cameras the detector cannot sample, and argument
/// errors — each one line with its exit code.
#[test]
fn pipes_devices_oversized_blobs_and_mismatched_codes_are_refused() {
    let dir = scratch("second-sweep");
    synth(&dir.join("eyes"), "2", "2");
    let img = |e: &str, k: u32| dir.join("eyes").join(e).join(format!("{e}_{k}.png"));
    // A FIFO would block a reader forever, /dev/zero never ends: both refused unread, at once.
    let fifo = dir.join("fifo.png");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    let mut unreadable = vec!["/dev/zero".to_string()];
    if made {
        unreadable.push(s(&fifo).to_string());
    } else {
        println!("skipped the FIFO case: mkfifo is not available");
    }
    for path in &unreadable {
        let t = Instant::now();
        let out = wfiris(&["segment", path]);
        assert_error(&out, 2, "not a regular file");
        assert_bad_input(&wfiris(&["optics", "show", path]), "not a regular file");
        assert_bad_input(
            &wfiris(&["segment", "--config", path, s(&img("001L", 1))]),
            "not a regular file",
        );
        assert!(t.elapsed() < Duration::from_secs(30), "{path} was read");
    }
    // A device is never replaced by an output file.
    assert_bad_input(
        &wfiris(&[
            "optics",
            "psf",
            "--optics",
            "traditional",
            "--distance-in",
            "21.5",
            "--out",
            "/dev/null",
        ]),
        "not a regular file",
    );
    assert!(!Path::new("/dev/null").is_file());

    // A gallery row with a blob of 400 MB is not loaded to be refused.
    let db = dir.join("g.db");
    ok(&wfiris(&[
        "enroll",
        "--db",
        s(&db),
        "--id",
        "a",
        "--eye",
        "left",
        s(&img("001L", 1)),
    ]));
    let copy = dir.join("blob.db");
    std::fs::copy(&db, &copy).unwrap();
    {
        let c = rusqlite::Connection::open(&copy).unwrap();
        c.execute("UPDATE templates SET template = zeroblob(400000000)", [])
            .unwrap();
    }
    assert_error(
        &wfiris(&[
            "--memory-budget",
            "100MiB",
            "verify",
            "--db",
            s(&copy),
            "--id",
            "a",
            s(&img("001L", 2)),
        ]),
        3,
        "a blob of 400000000 bytes, not a template",
    );
    // A template column holding text, a source holding bytes: named as damage, not as SQL.
    for (name, update, needle) in [
        (
            "text.db",
            "UPDATE templates SET template = 'x'",
            "a text of 1 bytes, not a template",
        ),
        (
            "bytes.db",
            "UPDATE templates SET source = x'ff'",
            "column source holds a Blob value",
        ),
    ] {
        let damaged = dir.join(name);
        std::fs::copy(&db, &damaged).unwrap();
        rusqlite::Connection::open(&damaged)
            .unwrap()
            .execute(update, [])
            .unwrap();
        assert_error(
            &wfiris(&[
                "verify",
                "--db",
                s(&damaged),
                "--id",
                "a",
                s(&img("001L", 2)),
            ]),
            3,
            needle,
        );
    }

    // Daugman's normalisation with a reference of 1 bit made an impostor match: refused.
    let cfg = dir.join("norm.toml");
    std::fs::write(
        &cfg,
        "[matching]\nnormalise_bits = true\nreference_bits = 1.0\n",
    )
    .unwrap();
    assert_bad_input(
        &wfiris(&[
            "verify",
            "--db",
            s(&db),
            "--id",
            "a",
            "--config",
            s(&cfg),
            s(&img("002L", 1)),
        ]),
        "matching.reference_bits",
    );
    // Codes of another normalisation are not compared; codes of another encoder are not enrolled beside others.
    let radial = dir.join("radial.toml");
    std::fs::write(&radial, "[normalize]\nradial = 2\n").unwrap();
    assert_bad_input(
        &wfiris(&[
            "verify",
            "--db",
            s(&db),
            "--id",
            "a",
            "--config",
            s(&radial),
            s(&img("001L", 1)),
        ]),
        "radial=2",
    );
    assert_bad_input(
        &wfiris(&[
            "enroll",
            "--db",
            s(&db),
            "--id",
            "b",
            "--eye",
            "left",
            "--encoder",
            "hilbert",
            s(&img("002L", 1)),
        ]),
        "the gallery holds codes made with",
    );
    ok(&wfiris(&["identify", "--db", s(&db), s(&img("001L", 2))]));

    // One eye has no impostors: no rates to report.
    let one = dir.join("one");
    std::fs::create_dir_all(one.join("001L")).unwrap();
    for k in 1..=2 {
        std::fs::copy(img("001L", k), one.join("001L").join(format!("{k}.png"))).unwrap();
    }
    assert_bad_input(&wfiris(&["evaluate", s(&one)]), "0 impostor comparisons");

    // A camera whose PSF the detector's sub-pixels cannot sample: bad input, not a failure.
    let cam = camera_file(&dir, "fine-pitch.toml", |t| {
        t.replace("pitch = \"4.65 um\"", "pitch = \"0.1 um\"")
    });
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--optics",
            &cam,
            "--trials",
            "1",
            "--distances-in",
            "21.5",
            "--sources",
            "1",
        ]),
        "cannot be sampled",
    );
    // Argument errors are one line too.
    assert_bad_input(
        &wfiris(&["synth", "--identities", "-1", "--out", s(&dir)]),
        "--help",
    );
    assert_bad_input(&wfiris(&["segment"]), "<IMAGES>");
    std::fs::remove_dir_all(&dir).ok();
}

/// The second sweep's smaller findings: arrays with extra elements, names that inject lines or escapes, a figure
/// format checked only after the work, an unreadable budget in the environment, `--top 0`, overlays of two images
/// of one name.
#[test]
fn lenient_parsing_and_late_checks_are_gone() {
    let dir = scratch("lenient");
    let cfg = dir.join("range.toml");
    std::fs::write(&cfg, "[normalize]\nradial_range = [0.1, 0.5, 0.9]\n").unwrap();
    assert_bad_input(
        &wfiris(&["segment", "--config", s(&cfg), "--print-config", "x.png"]),
        "exactly two values",
    );
    let cam = camera_file(&dir, "inject.toml", |t| {
        t.replacen(
            "name = \"traditional\"",
            "name = \"a\\n[lens]\\nefl = \\\"1 mm\\\"\"",
            1,
        )
    });
    assert_bad_input(
        &wfiris(&["optics", "show", &cam]),
        "name: must be at most 100 printable",
    );
    let t = Instant::now();
    assert_bad_input(
        &wfiris(&[
            "simulate",
            "--optics",
            "traditional",
            "--trials",
            "1",
            "--plot",
            s(&dir.join("s.pdf")),
        ]),
        ".png or .svg",
    );
    assert!(t.elapsed() < Duration::from_secs(20), "the sweep ran first");
    let out = Command::new(env!("CARGO_BIN_EXE_wfiris"))
        .args(["optics", "list"])
        .env("WFIRIS_MEMORY_BUDGET", "garbage")
        .output()
        .unwrap();
    assert_bad_input(&out, "WFIRIS_MEMORY_BUDGET");
    synth(&dir.join("eyes"), "1", "2");
    let a = dir.join("eyes/001L/001L_1.png");
    let b = dir.join("b");
    std::fs::create_dir_all(&b).unwrap();
    std::fs::copy(&a, b.join("001L_1.png")).unwrap();
    assert_bad_input(
        &wfiris(&[
            "segment",
            "--debug-dir",
            s(&dir.join("dbg")),
            s(&a),
            s(&b.join("001L_1.png")),
        ]),
        "same overlay files",
    );
    assert_bad_input(
        &wfiris(&[
            "identify",
            "--db",
            s(&dir.join("g.db")),
            "--top",
            "0",
            s(&a),
        ]),
        "--top",
    );
    // Options of another mode are refused, not ignored; CSV is CSV.
    assert_bad_input(&wfiris(&["simulate", "--fmr", "0.01"]), "--population");
    assert_bad_input(&wfiris(&["simulate", "--enrolled", "001"]), "--eyes");
    let out = wfiris(&[
        "simulate",
        "--optics",
        "traditional",
        "--trials",
        "1",
        "--distances-in",
        "20:21:1",
        "--format",
        "csv",
    ]);
    ok(&out);
    let csv = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[0].starts_with("optics,decode,distance_in,enrolled_mean"));
    assert!(lines[1].starts_with("traditional,none,20,"), "{csv}");
    assert_bad_input(
        &wfiris(&["evaluate", s(&dir), "--format", "csv"]),
        "table or json",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_photometry_in_a_camera_file_or_on_the_command_line_is_one_line() {
    // Negative full well, zero exposure, NaN irradiance: in the camera file (`optics show` reads and checks it) and
    // as `simulate` overrides, each refused before any work, naming the field.
    let dir = scratch("photometry");
    for (from, to, field) in [
        (
            "full_well_e = 20000.0",
            "full_well_e = -1.0",
            "sensor.full_well_e",
        ),
        (
            "exposure_ms = 10.0",
            "exposure_ms = 0.0",
            "illumination.exposure_ms",
        ),
        (
            "irradiance_mw_per_cm2 = 1.0",
            "irradiance_mw_per_cm2 = nan",
            "illumination.irradiance_mw_per_cm2",
        ),
        (
            "quantum_efficiency = 0.18",
            "quantum_efficiency = 2.0",
            "sensor.quantum_efficiency",
        ),
        (
            "falloff = \"inverse-square\"",
            "falloff = \"cubic\"",
            "falloff",
        ),
        (
            "cornea_radius = \"7.8 mm\"",
            "cornea_radius = \"-7.8 mm\"",
            "illumination.cornea_radius",
        ),
        (
            "source_diameter = \"5 mm\"",
            "source_diameter = \"0 mm\"",
            "illumination.source_diameter",
        ),
    ] {
        let cam = camera_file(&dir, "light.toml", |t| {
            assert!(t.contains(from), "{from} not in the preset's file");
            t.replacen(from, to, 1)
        });
        assert_bad_input(&wfiris(&["optics", "show", &cam]), field);
    }
    for (arg, field) in [
        ("--full-well-e=-1", "sensor.full_well_e"),
        ("--exposure-ms=0", "illumination.exposure_ms"),
        (
            "--irradiance-mw-per-cm2=nan",
            "illumination.irradiance_mw_per_cm2",
        ),
        ("--read-noise-e=-2", "sensor.read_noise_e"),
        (
            "--cornea-reflectance=nan",
            "illumination.cornea_reflectance",
        ),
        (
            "--cornea-reflectance=0.7",
            "illumination.cornea_reflectance",
        ),
    ] {
        let t = Instant::now();
        assert_bad_input(
            &wfiris(&["simulate", "--optics", "traditional", "--trials", "1", arg]),
            field,
        );
        assert!(
            t.elapsed() < Duration::from_secs(20),
            "{arg}: the sweep ran first"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
