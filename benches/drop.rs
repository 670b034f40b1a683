//! The default table-driven drop from 1000 m to landing: compute only (no output files), one
//! thread. Target: under 0.2 s (issue 2). `cargo bench --bench drop`.

use criterion::{criterion_group, criterion_main, Criterion};
use paradyn_flight::{simulate, Control};
use paradyn_sim::setup::{read_flight_inputs, FlightInputs};
use paradyn_sim::Config;
use paradyn_sim::Loaded;

fn default_inputs() -> FlightInputs {
    let config = Config::default();
    let resolved_toml = toml::to_string(&config).unwrap();
    let loaded = Loaded {
        config,
        base_dir: ".".into(),
        resolved_toml,
    };
    read_flight_inputs(&loaded).unwrap()
}

fn drop_to_landing(c: &mut Criterion) {
    let inputs = default_inputs();
    let model = inputs.model();
    let mut g = c.benchmark_group("drop");
    g.sample_size(20);
    g.bench_function("default_1000m_to_landing", |b| {
        b.iter(|| {
            let o = simulate(&model, &inputs.flight, |_| Control::Continue);
            assert!(o.landed);
            o.landing_time_s
        })
    });
    g.finish();
}

criterion_group!(benches, drop_to_landing);
criterion_main!(benches);
