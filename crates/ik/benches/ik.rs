//! Criterion benches of one IK tick on the DB chains (7, 10 and 17 DOF): the QP with in-place
//! updates, the QP rebuilt every tick, and the pseudo-inverse, each over the same seeded
//! states (every tick of reaching 50 random targets from rest). `imitgym bench ik --json`
//! reports medians and p99 of the same ticks, iterations to 1 mm and mink's figures.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use imitgym_ik::db::DbChain;
use imitgym_ik::workload::{reach_ticks, target_sets};
use imitgym_ik::{
    DEFAULT_DT, DEFAULT_MAX_ITERATIONS, PseudoInverseIk, PseudoInverseOptions, QpIk, QpIkOptions,
    UpdateMode,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const SEED: u64 = 2004;
const N_TARGETS: usize = 50;

fn ticks(c: &mut Criterion) {
    for kind in DbChain::ALL {
        let mut rng = ChaCha8Rng::seed_from_u64(SEED);
        let sets = target_sets(kind, N_TARGETS, &mut || rng.random()).expect("targets");
        let ticks = reach_ticks(kind, &sets, DEFAULT_MAX_ITERATIONS).expect("ticks");
        let mut chain = kind.chain();
        let problem = kind.reach_problem();
        let mut group = c.benchmark_group(format!("tick_{}dof", kind.dof()));
        for (name, update) in [
            ("qp_in_place", UpdateMode::InPlace),
            ("qp_rebuild", UpdateMode::Rebuild),
        ] {
            let options = QpIkOptions {
                update,
                ..QpIkOptions::default()
            };
            let mut ik = QpIk::new(&mut chain, problem.clone(), options).expect("qp");
            let mut i = 0;
            group.bench_function(BenchmarkId::from_parameter(name), |b| {
                b.iter(|| {
                    let t = &ticks[i % ticks.len()];
                    i += 1;
                    black_box(
                        ik.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)
                            .expect("step"),
                    )
                })
            });
        }
        let mut pinv = PseudoInverseIk::new(&mut chain, &problem, PseudoInverseOptions::default())
            .expect("pinv");
        let mut i = 0;
        group.bench_function(BenchmarkId::from_parameter("pseudo_inverse"), |b| {
            b.iter(|| {
                let t = &ticks[i % ticks.len()];
                i += 1;
                black_box(
                    pinv.step(&mut chain, &t.q, &t.targets, DEFAULT_DT)
                        .expect("step"),
                )
            })
        });
        group.finish();
    }
}

criterion_group!(benches, ticks);
criterion_main!(benches);
