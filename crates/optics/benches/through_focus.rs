//! The issue-2 workload: a through-focus stack of 21 planes (18:28:0.5 in), PSF and 2-D MTF per plane, at the
//! default sampling (512 pupil samples, Q = 2, 1024² FFTs). `benches/prysm/compare.py` times prysm on the same
//! workload and reports the ratio.

use criterion::{criterion_group, criterion_main, Criterion};
use wfiris_optics::units::MM_PER_IN;
use wfiris_optics::{through_focus, Camera};

fn stack(c: &mut Criterion) {
    let distances: Vec<f64> = (0..=20)
        .map(|i| (18.0 + 0.5 * i as f64) * MM_PER_IN)
        .collect();
    let mut group = c.benchmark_group("through_focus_21");
    group.sample_size(20);
    for name in ["traditional", "wfc-cubic"] {
        let camera = Camera::preset(name).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                let planes = through_focus(&camera, &distances, true).unwrap();
                let mtf_sum: f32 = planes
                    .iter()
                    .map(|p| p.otf.as_ref().unwrap().mtf()[1])
                    .sum();
                criterion::black_box(mtf_sum)
            })
        });
    }
    group.finish();
    let camera = Camera::preset("wfc-cubic").unwrap();
    let engine = camera.psf_engine();
    let phase = camera.pupil_phase(18.0 * MM_PER_IN).unwrap();
    let mut ws = wfiris_optics::PsfWorkspace::default();
    c.bench_function("single_plane_psf_1024", |b| {
        b.iter(|| criterion::black_box(engine.psf_with(&phase, &mut ws)))
    });
}

criterion_group!(benches, stack);

fn otf_only(c: &mut Criterion) {
    let camera = Camera::preset("wfc-cubic").unwrap();
    let psf = camera.psf(18.0 * MM_PER_IN).unwrap();
    let engine = wfiris_optics::OtfEngine::new(psf.size());
    let mut ws = wfiris_optics::otf::OtfWorkspace::default();
    c.bench_function("single_plane_otf_1024", |b| {
        b.iter(|| criterion::black_box(engine.otf_with(&psf, &mut ws)))
    });
}

criterion_group!(otf, otf_only);
criterion_main!(benches, otf);
