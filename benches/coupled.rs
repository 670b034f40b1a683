//! One coupled step of the canopy-air system as the coupled drop builds it at line stretch
//! (the folded canopy, O falling at 40 m/s, the inflation's first steps), on the coarse case
//! and on the default grid, and the fluid step alone on the same grid: the difference is the
//! structure (membranes, subcycled lines) and the coupling. Issue 12's speed figures (the
//! default hybrid drop within 10 minutes) are in docs/performance.md.
//! `cargo bench --bench coupled`.

use criterion::{criterion_group, criterion_main, Criterion};
use paradyn_sim::config::{load, ConfigSource};
use paradyn_sim::fsi::FsiSystem;
use paradyn_sim::params::PayloadMode;
use paradyn_sim::setup::read_flight_inputs;
use paradyn_sim::Config;

fn system(file: Option<&str>) -> FsiSystem {
    let loaded = load::<Config>(&ConfigSource {
        file: file.map(Into::into),
        sets: Vec::new(),
    })
    .unwrap();
    let inputs = read_flight_inputs(&loaded).unwrap();
    let cfg = &loaded.config;
    let mesh = paradyn_canopy::CanopyMesh::generate(&cfg.canopy, &cfg.lines);
    let folded = mesh.folded.clone();
    FsiSystem::new(
        cfg,
        &cfg.fsi,
        &inputs,
        mesh,
        &folded,
        [0.0, 0.0, 1000.0],
        [0.0, 0.0, -40.0],
        [0.0; 3],
        PayloadMode::Free,
        &[],
        &paradyn_core::frames::world_from_descent(),
    )
    .unwrap()
}

fn coupled_step(c: &mut Criterion) {
    for (name, file) in [
        ("coarse", Some("solver-configs/fsi-coarse.toml")),
        ("default", None),
    ] {
        let mut sys = system(file);
        // Past the start-up (the first step starts the structure's leapfrog).
        for _ in 0..5 {
            sys.step(1e-3);
        }
        let mut g = c.benchmark_group(format!("coupled_{name}"));
        g.sample_size(10);
        g.bench_function("coupled_step", |b| b.iter(|| sys.step(1e-3).dt_s));
        let w = sys.v_o_mps;
        g.bench_function("fluid_step", |b| {
            b.iter(|| sys.fluid.step_stable(w, 1e-3).dt_s)
        });
        g.finish();
    }
}

criterion_group!(benches, coupled_step);
criterion_main!(benches);
