//! Criterion benchmarks: the paper's size and a large case, with seeded inputs. The same cases,
//! next to hmmlearn in the same run, are `imitgym bench hmm --json`.

use criterion::{Criterion, criterion_group, criterion_main};
use imitgym_hmm::{BaumWelch, DiscreteHmm, Init, Topology};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn sequences(seed: u64, n: usize, len: usize, m: usize) -> Vec<Vec<usize>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| (0..len).map(|_| rng.random_range(0..m)).collect())
        .collect()
}

/// `iterations` re-estimations exactly, from a seeded random ergodic start, without
/// pseudo-counts: the work hmmlearn does in `imitgym bench hmm`.
fn baum_welch_case(n: usize, m: usize, iterations: usize) -> (DiscreteHmm, BaumWelch) {
    let start = Init::Random { seed: 1 }
        .model(Topology::Ergodic, n, m)
        .unwrap();
    let trainer = BaumWelch {
        max_iterations: iterations,
        tolerance: None,
        emission_pseudo_count: 0.0,
        transition_pseudo_count: 0.0,
        ..BaumWelch::new(Topology::Ergodic)
    };
    (start, trainer)
}

fn paper_size(c: &mut Criterion) {
    let seqs = sequences(7, 4, 7, 5);
    let (start, trainer) = baum_welch_case(7, 5, 50);
    c.bench_function("baum_welch/7x5/4x7/50it", |b| {
        b.iter(|| {
            trainer
                .fit_from(black_box(&start), black_box(&seqs))
                .unwrap()
        })
    });
    let (model, _) = trainer.fit_from(&start, &seqs).unwrap();
    let seq = &seqs[0];
    c.bench_function("viterbi_and_score/7x5/T7", |b| {
        b.iter(|| {
            let v = model.viterbi(black_box(seq)).unwrap();
            let l = model.log_likelihood(black_box(seq)).unwrap();
            (v, l)
        })
    });
}

fn large(c: &mut Criterion) {
    let seqs = sequences(8, 4, 1000, 16);
    let (start, trainer) = baum_welch_case(20, 16, 20);
    let mut group = c.benchmark_group("large");
    group.sample_size(20);
    group.bench_function("baum_welch/20x16/4x1000/20it", |b| {
        b.iter(|| {
            trainer
                .fit_from(black_box(&start), black_box(&seqs))
                .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, paper_size, large);
criterion_main!(benches);
