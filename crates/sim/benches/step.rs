//! Criterion benchmark: one control step (5 physics steps) of the tracker vs 5 raw mj_steps.

use criterion::{Criterion, criterion_group, criterion_main};
use imitgym_sim::{Command, FRAME_SKIP, REST_POSTURE, Scene, Simulation};

fn bench(c: &mut Criterion) {
    let scene = Scene::builtin().expect("scene");
    let mut sim = Simulation::new(&scene);
    for _ in 0..10 {
        sim.step(Command::hold(&REST_POSTURE)).unwrap();
    }
    let start = sim.state();
    let mut g = c.benchmark_group("control_step");
    g.bench_function("raw_mj_step_x5", |b| {
        sim.set_state(&start).unwrap();
        b.iter(|| sim.raw_mj_steps(FRAME_SKIP))
    });
    g.bench_function("simulation_step", |b| {
        sim.set_state(&start).unwrap();
        b.iter(|| sim.step(Command::hold(&REST_POSTURE)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
