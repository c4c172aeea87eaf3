//! Fuzz targets for every parser of user input (issue 12): camera files, recognition settings, design files,
//! distance ranges, templates, gallery rows and image files. Each target mutates valid seeds — bit flips, overwritten, inserted and
//! deleted bytes, repeated and cut runs, and numbers replaced by extreme ones (NaN, ±∞, 1e308, 2⁶⁴) — and checks
//! that the parser returns a value or an error, never a panic, and that whatever it accepts is sane.
//!
//! `WFIRIS_FUZZ_CASES` sets the cases per target (default 500, CI's bounded run); the long run of
//! docs/benchmarks.md is
//!
//! ```sh
//! WFIRIS_FUZZ_CASES=1000000 cargo test --release -p wfiris --test fuzz -- --nocapture --test-threads 1
//! ```

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn cases() -> u32 {
    std::env::var("WFIRIS_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(500)
}

/// Numbers a hostile file might hold.
const EXTREMES: [&str; 14] = [
    "0",
    "-1",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e-300",
    "4294967296",
    "18446744073709551616",
    "99999999999",
    "0.5",
    "1e20",
    "\"\"",
];

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Set(usize, u8),
    Insert(usize, u8),
    Delete(usize),
    Repeat(usize, usize),
    Cut(usize),
    /// Replace the number (or word) at this position by an extreme value.
    Extreme(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, v)| Mutation::Set(i, v)),
        (any::<usize>(), any::<u8>()).prop_map(|(i, v)| Mutation::Insert(i, v)),
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), 1usize..64).prop_map(|(i, n)| Mutation::Repeat(i, n)),
        any::<usize>().prop_map(Mutation::Cut),
        (any::<usize>(), 0..EXTREMES.len()).prop_map(|(i, k)| Mutation::Extreme(i, k)),
    ]
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 0..6)
}

/// `seed` with `muts` applied in turn (positions taken modulo the current length).
fn apply(seed: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for m in muts {
        let n = b.len().max(1);
        match *m {
            Mutation::Flip(i, bit) if !b.is_empty() => b[i % n] ^= 1 << bit,
            Mutation::Set(i, v) if !b.is_empty() => b[i % n] = v,
            Mutation::Insert(i, v) => b.insert(i % (b.len() + 1), v),
            Mutation::Delete(i) if !b.is_empty() => {
                b.remove(i % n);
            }
            Mutation::Repeat(i, len) if !b.is_empty() => {
                let start = i % n;
                let run: Vec<u8> = b[start..(start + len).min(b.len())].to_vec();
                b.splice(start..start, run);
            }
            Mutation::Cut(i) => b.truncate(i % (b.len() + 1)),
            Mutation::Extreme(i, k) if !b.is_empty() => {
                // The token (digits, letters, dots, signs) around position i.
                let is_tok = |c: u8| c.is_ascii_alphanumeric() || b".-+_".contains(&c);
                let mut s = i % n;
                while s > 0 && is_tok(b[s - 1]) {
                    s -= 1;
                }
                let mut e = s;
                while e < b.len() && is_tok(b[e]) {
                    e += 1;
                }
                b.splice(s..e, EXTREMES[k].bytes());
            }
            _ => {}
        }
    }
    b
}

/// Runs `check` on `cases()` mutations of each seed; prints the count, how many inputs were accepted (`check`
/// returns whether the parser took the input: a fuzz that only ever reaches the first error tests little) and time.
fn fuzz(name: &str, seeds: &[Vec<u8>], check: impl Fn(&[u8]) -> bool) {
    let t = std::time::Instant::now();
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    });
    let seed_count = seeds.len();
    let accepted = std::cell::Cell::new(0u64);
    runner
        .run(&(0..seed_count, mutations()), |(k, muts)| {
            if check(&apply(&seeds[k], &muts)) {
                accepted.set(accepted.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    println!(
        "{name}: {} cases ({} accepted) in {:.1} s",
        cases(),
        accepted.get(),
        t.elapsed().as_secs_f64()
    );
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn camera_files() {
    use wfiris_optics::spec::{CameraSpec, PRESETS};
    use wfiris_optics::Camera;
    // Small sampling, so that a case that passes validation costs microseconds, not an FFT plan of 1024.
    let seeds: Vec<Vec<u8>> = PRESETS
        .iter()
        .map(|p| {
            let mut spec = CameraSpec::preset(p).unwrap();
            spec.sampling.pupil_samples = 32;
            spec.to_toml().into_bytes()
        })
        .collect();
    fuzz("camera files", &seeds, |b| {
        if let Ok(spec) = CameraSpec::from_toml(&text(b), "fuzz") {
            if let Ok(camera) = Camera::from_spec(&spec) {
                let d = camera.focus_distance_mm() * 1.1;
                if let (Ok(w020), Ok(w040)) = (camera.w020_waves(d), camera.w040_waves(d)) {
                    assert!(w020.is_finite() && w040.is_finite(), "{spec:?}");
                }
                assert!(camera.cutoff_lpmm().is_finite() && camera.cutoff_lpmm() > 0.0);
                // A PSF where it is cheap (the sampling is also fuzzed): finite, and an MTF in [0, 1].
                let sampling = &spec.sampling;
                if sampling.pupil_samples <= 64 && sampling.oversampling <= 4.0 {
                    if let Ok(psf) = camera.psf(d) {
                        let mtf = psf.mtf_x(&[0.0, 10.0, camera.cutoff_lpmm() * 0.5]);
                        assert!(
                            mtf.iter()
                                .all(|m| m.is_finite() && *m <= 1.0 + 1e-6 && *m >= 0.0),
                            "{mtf:?} for {spec:?}"
                        );
                    }
                }
                return true;
            }
        }
        false
    });
}

#[test]
fn recognition_settings() {
    use wfiris_iris::{IrisConfig, Pipeline};
    let mut all = IrisConfig::default().to_toml();
    all.push('\n');
    let seeds = vec![
        all.into_bytes(),
        b"[matching]\nthreshold = 0.3\nmax_shift = 8\n".to_vec(),
        b"[normalize]\nangular = 512\nradial = 64\n[encoder]\ncode_bits = 2048\nkind = \"hilbert\"\n".to_vec(),
    ];
    fuzz("recognition settings", &seeds, |b| {
        if let Ok(cfg) = IrisConfig::from_toml(&text(b), "fuzz") {
            if let Ok(p) = Pipeline::new(cfg) {
                let m = &p.config().matching;
                assert!(m.threshold > 0.0 && m.threshold <= 1.0);
                assert!(p.config().normalize.radial <= wfiris_iris::pipeline::MAX_RADIAL);
                return true;
            }
        }
        false
    });
}

#[test]
fn design_files() {
    use wfiris_design::config::{DesignConfig, DEFAULT_CONFIG};
    let seeds = vec![
        DEFAULT_CONFIG.as_bytes().to_vec(),
        b"[optimizer]\nrestarts = 2\nmax_evaluations = 100\n[mask]\nterms = [4, 6]\nstart_waves = [1.0, 0.0]\nstep_waves = [1.0, 1.0]\n".to_vec(),
    ];
    fuzz("design files", &seeds, |b| {
        if let Ok(cfg) = DesignConfig::from_toml(&text(b), "fuzz") {
            // Whatever parses is within the documented limits.
            assert!(cfg.validate().is_ok());
            assert!((1..=16).contains(&cfg.mask.terms.len()));
            assert!(cfg.optimizer.max_evaluations <= 1_000_000 && cfg.optimizer.restarts <= 1000);
            return true;
        }
        false
    });
}

#[test]
fn distance_ranges() {
    use wfiris_optics::range::{parse_distances_mm, parse_number_list, MAX_RANGE_LEN};
    use wfiris_optics::units::LengthUnit;
    let seeds: Vec<Vec<u8>> = [
        "18:28:0.5",
        "18,21.5,28",
        "460:710:10mm",
        "1e3:2e3:1 m",
        "20",
        "-5:5:0.25",
    ]
    .iter()
    .map(|s| s.as_bytes().to_vec())
    .collect();
    fuzz("distance ranges", &seeds, |b| {
        let t = text(b);
        let distances = parse_distances_mm("fuzz", &t, LengthUnit::Inch);
        if let Ok(d) = &distances {
            assert!(
                d.len() <= MAX_RANGE_LEN && d.iter().all(|v| v.is_finite() && *v > 0.0),
                "{t}"
            );
        }
        if let Ok(v) = parse_number_list("fuzz", &t) {
            assert!(
                v.len() <= MAX_RANGE_LEN && v.iter().all(|x| x.is_finite()),
                "{t}"
            );
        }
        distances.is_ok()
    });
}

fn a_code(rows: usize, cols: usize) -> wfiris_iris::IrisCode {
    let mut code = wfiris_iris::IrisCode::new(rows, cols, 2);
    for r in 0..rows {
        for c in 0..cols {
            code.set(r, c, 0, (r * 7 + c * 3) % 5 < 2, c % 9 != 0);
            code.set(r, c, 1, (r + c) % 3 == 0, true);
        }
    }
    code
}

/// `bytes` with its last four bytes replaced by the CRC-32 of the rest, as a forger would.
fn forge_checksum(bytes: &[u8]) -> Vec<u8> {
    let mut forged = bytes.to_vec();
    if forged.len() >= 4 {
        let body = forged.len() - 4;
        let crc = crc32fast::hash(&forged[..body]);
        forged[body..].copy_from_slice(&crc.to_le_bytes());
    }
    forged
}

#[test]
fn templates() {
    use wfiris_iris::template::Template;
    let seeds: Vec<Vec<u8>> = [(8, 128), (16, 512)]
        .iter()
        .map(|&(r, c)| {
            Template {
                encoder: "log-gabor;f0=16".into(),
                code: a_code(r, c),
            }
            .to_bytes()
        })
        .collect();
    fuzz("templates", &seeds, |b| {
        // As mutated (the checksum refuses almost all of them), then with the checksum made right again, so that
        // the header and length checks behind it are reached too (a forged template).
        let forged = forge_checksum(b);
        let mut accepted = false;
        for bytes in [b, &forged[..]] {
            if let Ok(t) = Template::from_bytes(bytes) {
                // Whatever is accepted is exactly what the bytes say.
                assert_eq!(t.to_bytes(), bytes);
                accepted = true;
            }
        }
        accepted
    });
}

#[test]
fn gallery_rows() {
    use wfiris_gallery::{EnrolPolicy, Eye, Gallery};
    use wfiris_iris::template::Template;
    let dir = std::env::temp_dir().join(format!("wfiris-fuzz-gallery-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let db = dir.join("g.db");
    let t = Template {
        encoder: "log-gabor;f0=16".into(),
        code: a_code(8, 128),
    };
    Gallery::open(&db)
        .unwrap()
        .enroll(
            "a",
            Eye::Left,
            &[("seed".into(), t.clone())],
            EnrolPolicy::New,
        )
        .unwrap();
    let raw = rusqlite::Connection::open(&db).unwrap();
    // This connection only scribbles on the file: no need to wait for the disk.
    raw.pragma_update(None, "synchronous", "OFF").unwrap();
    let g = Gallery::open_read_only(&db).unwrap();
    let seeds = vec![
        t.to_bytes(),
        b"left".to_vec(),
        "a subject".as_bytes().to_vec(),
    ];
    fuzz("gallery rows", &seeds, |b| {
        // The same bytes as a stored template (checksum forged), then as an eye (which the table's CHECK may refuse) and a subject:
        // the gallery reads them back or says which row is damaged.
        raw.execute_batch("BEGIN").unwrap();
        raw.execute("UPDATE templates SET template = ?1", [forge_checksum(b)])
            .unwrap();
        raw.execute("UPDATE templates SET eye = ?1", [text(b)]).ok();
        raw.execute("UPDATE templates SET subject = ?1", [text(b)])
            .unwrap();
        raw.execute_batch("COMMIT").unwrap();
        let read = g.templates(None, None);
        let _ = g.list();
        read.is_ok()
    });
    drop(g);
    drop(raw);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn image_files() {
    use wfiris_image::GreyImage;
    let img = image::DynamicImage::ImageLuma8(image::GrayImage::from_fn(24, 20, |x, y| {
        image::Luma([(x * 10 + y * 3) as u8])
    }));
    let seeds: Vec<Vec<u8>> = [
        image::ImageFormat::Png,
        image::ImageFormat::Jpeg,
        image::ImageFormat::Bmp,
        image::ImageFormat::Tiff,
        image::ImageFormat::Pnm,
    ]
    .iter()
    .map(|&f| {
        let mut out = std::io::Cursor::new(Vec::new());
        img.write_to(&mut out, f).unwrap();
        out.into_inner()
    })
    .collect();
    fuzz("image files", &seeds, |b| {
        if let Ok(g) = GreyImage::decode(b) {
            assert!(g.width() > 0 && g.height() > 0);
            assert!((g.width() * g.height()) as u64 <= wfiris_image::io::MAX_PIXELS);
            assert!(g.data().iter().all(|v| v.is_finite()));
            return true;
        }
        false
    });
}
