//! One merit evaluation of the default design problem (14 distances × 25 frequencies of integrated OTF, the three
//! filters, spot, fabrication), on both cores.

use criterion::{criterion_group, criterion_main, Criterion};
use wfiris_design::{DesignConfig, Problem};

fn merit(c: &mut Criterion) {
    let cfg = DesignConfig::default();
    let problem = Problem::new(&cfg).unwrap();
    let start = cfg.mask.start_waves.clone();
    c.bench_function("merit/default", |b| {
        b.iter(|| problem.evaluate(&start).merit)
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = merit
}
criterion_main!(benches);
