//! Issue 3's speed figures: segment + normalise + encode one 320×280 image on one core (a synthetic eye, and a
//! CASIA-IrisV1 image when ../shared is present), the same from the image file (JPEG decoding included, the
//! "Recognition that generalises" issue's end-to-end figure), and 1:N matching of 2048-bit masked codes, without and
//! with ±8 shifts.

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use wfiris_iris::code::compare_words;
use wfiris_iris::{GreyImage, IrisCode, IrisConfig, MatchConfig, Pipeline, Probe};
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

criterion_group!(benches, pipeline, matching);
criterion_main!(benches);
