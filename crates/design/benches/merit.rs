//! One merit evaluation of the default design problem (14 distances × 25 frequencies of integrated OTF, the three
//! filters, spot, fabrication), on both cores; and of the same problem over the field, for a thin singlet on the
//! 2/3-in sensor (the axis and three field points, each along fx and fy: 7 OTF curves a distance).

use criterion::{criterion_group, criterion_main, Criterion};
use wfiris_design::{DesignConfig, Problem};
use wfiris_optics::spec::{CameraSpec, FieldSpec};

fn merit(c: &mut Criterion) {
    let cfg = DesignConfig::default();
    let problem = Problem::new(&cfg).unwrap();
    let start = cfg.mask.start_waves.clone();
    c.bench_function("merit/default", |b| {
        b.iter(|| problem.evaluate(&start).merit)
    });
    let mut singlet = CameraSpec::traditional();
    singlet.lens.field = Some(FieldSpec::thin_lens());
    let path =
        std::env::temp_dir().join(format!("wfiris-bench-singlet-{}.toml", std::process::id()));
    std::fs::write(&path, singlet.to_toml()).unwrap();
    let field = Problem::new(&DesignConfig {
        base: path.display().to_string(),
        sensor: Some("icx285".into()),
        ..cfg.clone()
    })
    .unwrap();
    std::fs::remove_file(&path).unwrap();
    c.bench_function("merit/singlet-icx285-field", |b| {
        b.iter(|| field.evaluate(&start).merit)
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = merit
}
criterion_main!(benches);
