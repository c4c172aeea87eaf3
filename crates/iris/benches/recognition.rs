//! Issue 3's speed figures: segment + normalise + encode one 320×280 image on one core (a synthetic eye, and a
//! CASIA-IrisV1 image when ../shared is present), the same from the image file (JPEG decoding included, the
//! "Recognition that generalises" issue's end-to-end figure), and 1:N matching of 2048-bit masked codes, without and
//! with ±8 shifts; and issue 15's whole-frame eye search (`locate_eyes`) on a face in a 1/3-in and a 2/3-in frame.
//! `WFIRIS_BENCH_IMAGES=DIR` adds file → code over every image of DIR (the interleaved run beside the Masek port).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use wfiris_iris::code::compare_words;
use wfiris_iris::locate::{locate_eyes, LocateConfig};
use wfiris_iris::{GreyImage, IrisCode, IrisConfig, MatchConfig, Pipeline, Probe};
use wfiris_synth::periocular::{render_face, Face, FaceFrame, HeadPose};
use wfiris_synth::{render, EyeIdentity, SceneConfig, Side};

/// The CLI's allocator, so that the figures are what `wfiris` runs.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn pipeline(c: &mut Criterion) {
    let p = Pipeline::new(IrisConfig::default()).unwrap();
    let scene = SceneConfig::default();
    let (img, _) = render(&EyeIdentity::new(scene.seed, 1, Side::Left), 1, &scene);
    c.bench_function("encode_320x280_synthetic", |b| {
        b.iter(|| black_box(p.encode(&img).unwrap()))
    });
    let casia = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/casia-iris-v1/001/001_1_1.jpg");
    if let Ok(img) = GreyImage::open(&casia) {
        c.bench_function("encode_320x280_casia_001_1_1", |b| {
            b.iter(|| black_box(p.encode(&img).unwrap()))
        });
        c.bench_function("file_to_code_casia_001_1_1", |b| {
            b.iter(|| black_box(p.encode(&GreyImage::open(&casia).unwrap()).unwrap()))
        });
    }
    // The same for every image of a folder (`WFIRIS_BENCH_IMAGES`), one iteration encoding them all: with
    // `Throughput::Elements` criterion reports images per second, whose inverse is the mean time per image. For
    // timing the peer on the same images interleaved with it (docs/benchmarks.md).
    if let Ok(dir) = std::env::var("WFIRIS_BENCH_IMAGES") {
        let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)
            .expect("WFIRIS_BENCH_IMAGES is a folder")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "jpg" || x == "png"))
            .collect();
        files.sort();
        let mut group = c.benchmark_group("file_to_code_folder");
        group.throughput(Throughput::Elements(files.len() as u64));
        group.bench_function("images", |b| {
            b.iter(|| {
                for f in &files {
                    // An image the pipeline refuses still costs its time; the peer times those too.
                    let _ = black_box(GreyImage::open(f).map(|img| p.encode(&img)));
                }
            })
        });
        group.finish();
    }
}

fn random_code(seed: u64) -> IrisCode {
    let mut code = IrisCode::new(8, 128, 2);
    let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    for r in 0..8 {
        for col in 0..128 {
            for bit in 0..2 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                code.set(r, col, bit, x & 1 == 1, x & 6 != 0);
            }
        }
    }
    code
}

fn matching(c: &mut Criterion) {
    let gallery: Vec<IrisCode> = (0..10_000).map(random_code).collect();
    let probe_code = random_code(999_999);
    let mut group = c.benchmark_group("match_2048bit_1toN");
    group.throughput(Throughput::Elements(gallery.len() as u64));
    group.bench_function("no_shift", |b| {
        b.iter(|| {
            let mut acc = 0u32;
            for g in &gallery {
                let r = compare_words(
                    probe_code.code_words(),
                    probe_code.mask_words(),
                    g.code_words(),
                    g.mask_words(),
                );
                acc = acc.wrapping_add(r.differing);
            }
            black_box(acc)
        })
    });
    let cfg = MatchConfig::default();
    let probe = Probe::new(&probe_code, 8);
    group.bench_function("shifts_pm8", |b| {
        b.iter(|| {
            let mut best = f64::MAX;
            for g in &gallery {
                best = best.min(probe.compare(g, &cfg).unwrap().hamming_distance);
            }
            black_box(best)
        })
    });
    group.finish();
}

/// A face at 21.5 in through the presets' 50 mm lens (m = 0.1008): on the 1/3-in sensor (4.65 µm, 21.7 px/mm at
/// the eye) its right eye at the frame's centre, on the 2/3-in one (6.45 µm, 15.6 px/mm) both eyes. The search is
/// for the human limbus radii, 0.9 × 5.3 mm to 1.1 × 6.4 mm, as the whole-frame test's.
fn locate(c: &mut Criterion) {
    let face = Face::new(2005, 1);
    for (name, width, height, px_per_mm, x_mm) in [
        (
            "locate_1024x768_one_eye",
            1024,
            768,
            0.1008 / 4.65e-3,
            0.5 * face.ipd_mm,
        ),
        (
            "locate_1392x1040_two_eyes",
            1392,
            1040,
            0.1008 / 6.45e-3,
            0.0,
        ),
    ] {
        let frame = FaceFrame {
            width,
            height,
            px_per_mm,
        };
        let pose = HeadPose {
            x_mm,
            ..HeadPose::default()
        };
        let (img, truth) = render_face(&face, 1, &pose, &frame, &SceneConfig::default());
        let r = |mm: f64| (0.5 * mm * px_per_mm) as f32;
        let cfg = LocateConfig::for_iris_radius_px(0.9 * r(10.6), 1.1 * r(12.8));
        let inside = truth.eyes.iter().filter(|e| e.iris_inside).count();
        assert_eq!(locate_eyes(&img, &cfg).unwrap().len(), inside, "{name}");
        c.bench_function(name, |b| {
            b.iter(|| black_box(locate_eyes(&img, &cfg).unwrap()))
        });
    }
}

criterion_group!(benches, pipeline, matching, locate);
criterion_main!(benches);
