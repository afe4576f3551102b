//! Baum-Welch: defaults, pseudo-counts, topology, initialisation, and its typed errors.

use imitgym_hmm::{
    BaumWelch, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE, DiscreteHmm, HmmError, Init, Parameter,
    Topology,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_sequences(seed: u64, n: usize, len: usize, m: usize) -> Vec<Vec<usize>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| (0..len).map(|_| rng.random_range(0..m)).collect())
        .collect()
}

const BAKIS: Topology = Topology::LeftRight { max_jump: 2 };

/// The bits of π, A and B.
fn model_bits(m: &DiscreteHmm) -> Vec<u64> {
    m.initial()
        .iter()
        .chain(m.transition())
        .chain(m.emission())
        .map(|v| v.to_bits())
        .collect()
}

/// The bits of a fit's log-likelihoods.
fn history_bits(r: &imitgym_hmm::FitReport) -> Vec<u64> {
    r.log_likelihood_history
        .iter()
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn defaults_converge_on_the_papers_size() {
    // What DEFAULT_TOLERANCE and DEFAULT_MAX_ITERATIONS promise: on four random sequences of
    // 7 with 7 states and 5 symbols, training stops by tolerance, within the limit, and close
    // to where a run 20 times longer ends (EM's plateaus make "close" a statement about the
    // typical run: the median gap is asserted, the largest only bounded and reported).
    let mut gaps = vec![];
    let mut most_iterations = 0;
    for seed in 0..20 {
        let seqs = random_sequences(seed, 4, 7, 5);
        for (topology, init) in [
            (BAKIS, Init::Uniform),
            (Topology::Ergodic, Init::Random { seed }),
        ] {
            let trainer = BaumWelch::new(topology);
            let (_, report) = trainer.fit(7, 5, &seqs, init).unwrap();
            assert!(report.converged, "seed {seed}: {report:?}");
            most_iterations = most_iterations.max(report.iterations);
            let long = BaumWelch {
                tolerance: None,
                max_iterations: 20 * report.iterations,
                ..trainer
            };
            let (_, long_report) = long.fit(7, 5, &seqs, init).unwrap();
            let per_sequence =
                |r: &imitgym_hmm::FitReport| *r.objective_history.last().unwrap() / 4.0;
            let gap = per_sequence(&long_report) - per_sequence(&report);
            assert!(gap >= -1e-12);
            gaps.push(gap);
        }
    }
    gaps.sort_by(f64::total_cmp);
    let median = gaps[gaps.len() / 2];
    let worst = gaps[gaps.len() - 1];
    let plateaus = gaps.iter().filter(|&&g| g > 1e-3).count();
    eprintln!(
        "tolerance {DEFAULT_TOLERANCE}: most iterations {most_iterations} of \
         {DEFAULT_MAX_ITERATIONS}; objective gap per sequence to a 20x longer run: \
         median {median:.1e}, largest {worst:.1e}, {plateaus} of {} above 1e-3",
        gaps.len()
    );
    assert!(most_iterations < DEFAULT_MAX_ITERATIONS);
    assert!(median < 1e-4, "{median}");
    assert!(plateaus <= gaps.len() / 5, "{gaps:?}");
    assert!(worst < 0.5, "{worst}");
}

#[test]
fn sequences_of_different_lengths_train_together() {
    let mut seqs = random_sequences(1, 3, 40, 4);
    seqs.push(vec![2]);
    seqs.push(vec![0, 1, 2, 3, 0, 1, 2, 3, 0]);
    let (model, report) = BaumWelch::default()
        .fit(3, 4, &seqs, Init::Random { seed: 2 })
        .unwrap();
    assert_eq!(report.log_likelihood_history.len(), report.iterations + 1);
    let total = model.total_log_likelihood(&seqs).unwrap();
    assert!((total - report.final_log_likelihood().unwrap()).abs() < 1e-9);
    assert!(report.final_log_likelihood().unwrap() > report.log_likelihood_history[0]);
}

#[test]
fn pseudo_count_keeps_unseen_symbols_finite() {
    // Symbols 3 and 4 never occur in training.
    let seqs = vec![vec![0, 1, 2, 0, 1, 2, 0], vec![0, 0, 1, 1, 2, 2, 0]];
    let unseen = [0, 1, 4, 0, 1, 3, 0];
    let with = BaumWelch::new(BAKIS);
    let without = BaumWelch {
        emission_pseudo_count: 0.0,
        ..with
    };
    let (m_with, _) = with.fit(7, 5, &seqs, Init::Uniform).unwrap();
    let (m_without, _) = without.fit(7, 5, &seqs, Init::Uniform).unwrap();
    assert!(m_with.log_likelihood(&unseen).unwrap().is_finite());
    assert_eq!(
        m_without.log_likelihood(&unseen).unwrap(),
        f64::NEG_INFINITY
    );
    // Every emission of the floored model is at least c / (visits + M c) > 0.
    assert!(m_with.emission().iter().all(|&b| b > 1e-3));
}

#[test]
fn topology_zeros_survive_training_with_pseudo_counts() {
    let seqs = random_sequences(3, 4, 12, 5);
    let trainer = BaumWelch {
        transition_pseudo_count: 0.5,
        ..BaumWelch::new(BAKIS)
    };
    let (model, _) = trainer.fit(6, 5, &seqs, Init::Random { seed: 1 }).unwrap();
    assert!(BAKIS.check(&model).is_ok());
    for i in 0..6 {
        for j in 0..6 {
            let a = model.transition_row(i).unwrap()[j];
            assert_eq!(
                a == 0.0,
                !BAKIS.allows_transition(i, j),
                "a[{i}][{j}] = {a}"
            );
        }
    }
    assert_eq!(model.initial()[0], 1.0);
}

#[test]
fn uniform_ergodic_start_is_a_fixed_point_that_left_right_breaks() {
    // As documented on Init::Uniform.
    let seqs = random_sequences(4, 4, 7, 5);
    let (ergodic, _) = BaumWelch::new(Topology::Ergodic)
        .fit(4, 5, &seqs, Init::Uniform)
        .unwrap();
    let rows: Vec<&[f64]> = (0..4).map(|i| ergodic.emission_row(i).unwrap()).collect();
    assert!(rows.iter().all(|r| r == &rows[0]));
    let (bakis, _) = BaumWelch::new(BAKIS)
        .fit(4, 5, &seqs, Init::Uniform)
        .unwrap();
    assert_ne!(bakis.emission_row(0), bakis.emission_row(3));
}

#[test]
fn random_initialisation_is_seeded() {
    let seqs = random_sequences(5, 4, 7, 5);
    let trainer = BaumWelch::default();
    let a = trainer.fit(7, 5, &seqs, Init::Random { seed: 11 }).unwrap();
    let b = trainer.fit(7, 5, &seqs, Init::Random { seed: 11 }).unwrap();
    let c = trainer.fit(7, 5, &seqs, Init::Random { seed: 12 }).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
}

#[test]
fn fixed_iteration_count_without_tolerance() {
    let seqs = random_sequences(6, 4, 7, 5);
    let trainer = BaumWelch {
        max_iterations: 50,
        tolerance: None,
        ..BaumWelch::default()
    };
    let (_, report) = trainer.fit(7, 5, &seqs, Init::Random { seed: 0 }).unwrap();
    assert_eq!(report.iterations, 50);
    assert!(!report.converged);
    let none = BaumWelch {
        max_iterations: 0,
        ..trainer
    };
    let start = Init::Random { seed: 0 }
        .model(Topology::Ergodic, 7, 5)
        .unwrap();
    let (same, report) = none.fit_from(&start, &seqs).unwrap();
    assert_eq!((same, report.iterations), (start, 0));
}

#[test]
fn training_input_errors_are_typed() {
    let t = BaumWelch::default();
    let init = Init::Uniform;
    assert_eq!(
        t.fit::<Vec<usize>>(2, 2, &[], init),
        Err(HmmError::NoSequences)
    );
    assert_eq!(
        t.fit(2, 2, &[vec![0, 1], vec![]], init),
        Err(HmmError::EmptySequence { sequence: 1 })
    );
    assert_eq!(
        t.fit(2, 2, &[vec![0, 1], vec![1, 2]], init),
        Err(HmmError::SymbolOutOfRange {
            sequence: 1,
            position: 1,
            symbol: 2,
            n_symbols: 2
        })
    );
    assert_eq!(t.fit(0, 2, &[vec![0]], init), Err(HmmError::ZeroStates));
    assert_eq!(t.fit(2, 0, &[vec![0]], init), Err(HmmError::ZeroSymbols));
}

#[test]
fn bad_settings_are_typed_errors() {
    let seqs = [vec![0, 1]];
    for (trainer, name) in [
        (
            BaumWelch {
                emission_pseudo_count: -0.1,
                ..BaumWelch::default()
            },
            "emission_pseudo_count",
        ),
        (
            BaumWelch {
                transition_pseudo_count: f64::NAN,
                ..BaumWelch::default()
            },
            "transition_pseudo_count",
        ),
        (
            BaumWelch {
                tolerance: Some(f64::NAN),
                ..BaumWelch::default()
            },
            "tolerance",
        ),
        (
            BaumWelch {
                tolerance: Some(-1.0),
                ..BaumWelch::default()
            },
            "tolerance",
        ),
        (
            BaumWelch::new(Topology::LeftRight { max_jump: 0 }),
            "max_jump",
        ),
    ] {
        match trainer.fit(2, 2, &seqs, Init::Uniform) {
            Err(HmmError::InvalidSetting { name: got, .. }) => assert_eq!(got, name),
            other => panic!("{name}: {other:?}"),
        }
    }
}

#[test]
fn starting_model_outside_the_topology_is_an_error() {
    let ergodic = Init::Random { seed: 1 }
        .model(Topology::Ergodic, 3, 2)
        .unwrap();
    let result = BaumWelch::new(BAKIS).fit_from(&ergodic, &[vec![0, 1]]);
    assert!(matches!(
        result,
        Err(HmmError::TopologyViolation {
            parameter: Parameter::Initial,
            ..
        })
    ));
}

#[test]
fn sequence_impossible_under_the_start_is_an_error() {
    let start = DiscreteHmm::new(
        vec![1.0, 0.0],
        vec![vec![0.5, 0.5], vec![0.5, 0.5]],
        vec![vec![1.0, 0.0], vec![0.5, 0.5]],
    )
    .unwrap();
    let result = BaumWelch::default().fit_from(&start, &[vec![0, 1], vec![1, 1]]);
    assert_eq!(result, Err(HmmError::ZeroLikelihood { sequence: 1 }));
}

/// The process-wide switches of the forms (`use_sequential_e_step`, `use_portable_kernels`),
/// held by one test at a time: the tests of this binary run in parallel, and another test's
/// switch set back during a "sequential" fit would make it compare a form with itself.
static SWITCHES: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn switches() -> std::sync::MutexGuard<'static, ()> {
    SWITCHES
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// A sequence impossible under the start is named, whichever it is of several, in the
/// general form (more than 8 states, two sequences' forward passes at once) and in the
/// parallel form (on a pool of 3 threads, so that it runs on a machine of any number of
/// cores).
#[test]
fn an_impossible_sequence_among_many_is_named() {
    let _switches = switches();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let n = 12;
    let row = |k: usize, i: usize| -> Vec<f64> {
        let v: Vec<f64> = (0..k).map(|j| 1.0 + ((i * 7 + j * 3) % 5) as f64).collect();
        let s: f64 = v.iter().sum();
        v.iter().map(|x| x / s).collect()
    };
    // Symbol 3 is impossible in every state.
    let start = DiscreteHmm::new(
        row(n, 0),
        (0..n).map(|i| row(n, i + 1)).collect(),
        (0..n)
            .map(|i| {
                let mut r = row(3, i + 2);
                r.push(0.0);
                r
            })
            .collect(),
    )
    .unwrap();
    for sequential in [true, false] {
        imitgym_hmm::use_sequential_e_step(sequential);
        for bad in 0..5 {
            let mut seqs = random_sequences(9 + bad as u64, 5, 3000, 3);
            seqs[bad][1777] = 3;
            let result = pool.install(|| BaumWelch::default().fit_from(&start, &seqs));
            assert_eq!(
                result,
                Err(HmmError::ZeroLikelihood { sequence: bad }),
                "sequential {sequential}"
            );
        }
    }
    imitgym_hmm::use_sequential_e_step(false);
}

/// The AVX2 form of the recursions (where the CPU has it) and the portable form give the same
/// bits: every parameter of models trained both ways, at the paper's size and at a size where
/// every inner loop runs whole groups of four and a remainder (21 states), with pseudo-counts.
#[test]
fn portable_and_avx2_kernels_give_the_same_bits() {
    let _switches = switches();
    #[cfg(target_arch = "x86_64")]
    eprintln!(
        "AVX2 {}",
        if std::arch::is_x86_feature_detected!("avx2") {
            "present: both forms compared"
        } else {
            "absent: the portable form ran twice"
        }
    );
    for (n, m, seqs) in [
        (7, 5, random_sequences(5, 4, 7, 5)),
        (21, 16, random_sequences(6, 3, 400, 16)),
    ] {
        let fit = |portable| {
            imitgym_hmm::use_portable_kernels(portable);
            let out = BaumWelch {
                max_iterations: 15,
                tolerance: None,
                ..BaumWelch::new(Topology::Ergodic)
            }
            .fit(n, m, &seqs, Init::Random { seed: 9 })
            .unwrap();
            imitgym_hmm::use_portable_kernels(false);
            out
        };
        let ((a, ra), (b, rb)) = (fit(true), fit(false));
        assert_eq!(model_bits(&a), model_bits(&b), "{n} states");
        assert_eq!(history_bits(&ra), history_bits(&rb));
    }
}

#[test]
fn the_parallel_e_step_gives_the_sequential_bits() {
    let _switches = switches();
    // On a pool of 3 threads (so that the parallel form runs even on a one-core machine, and
    // the states split into uneven blocks), every fit above PARALLEL_E_STEP_WORK equals the
    // sequential one bit for bit: parameters, log-likelihoods, and the impossible sequence's
    // index.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let mut uneven = random_sequences(12, 5, 500, 9);
    for (k, s) in uneven.iter_mut().enumerate() {
        s.truncate(100 + 80 * k);
    }
    let cases = [
        (20, 16, random_sequences(3, 4, 1000, 16), Topology::Ergodic),
        (21, 16, random_sequences(6, 3, 400, 16), Topology::Ergodic),
        (9, 9, uneven, BAKIS),
    ];
    for (n, m, seqs, topology) in cases {
        let work: usize = seqs.iter().map(|s| s.len() * n * n).sum();
        assert!(
            work >= imitgym_hmm::PARALLEL_E_STEP_WORK,
            "{n} states: {work}"
        );
        let trainer = BaumWelch {
            max_iterations: 12,
            tolerance: None,
            ..BaumWelch::new(topology)
        };
        let init = if topology == Topology::Ergodic {
            Init::Random { seed: 4 }
        } else {
            Init::Uniform
        };
        let fit = |sequential| {
            imitgym_hmm::use_sequential_e_step(sequential);
            let out = pool.install(|| trainer.fit(n, m, &seqs, init).unwrap());
            imitgym_hmm::use_sequential_e_step(false);
            out
        };
        let ((a, ra), (b, rb)) = (fit(true), fit(false));
        assert_eq!(model_bits(&a), model_bits(&b), "{n} states");
        assert_eq!(history_bits(&ra), history_bits(&rb), "{n} states");
        assert_eq!(ra.iterations, 12);
    }

    // A symbol that no state emits makes the one sequence that shows it impossible; both
    // forms name that sequence.
    let n = 12;
    let mut seqs = random_sequences(8, 4, 200, 3);
    seqs[2][150] = 3;
    let start = DiscreteHmm::new(
        vec![1.0 / n as f64; n],
        vec![vec![1.0 / n as f64; n]; n],
        vec![vec![0.5, 0.25, 0.25, 0.0]; n],
    )
    .unwrap();
    for (k, s) in seqs.iter().enumerate() {
        assert_eq!(s.contains(&3), k == 2);
    }
    for sequential in [true, false] {
        imitgym_hmm::use_sequential_e_step(sequential);
        let err = pool
            .install(|| BaumWelch::new(Topology::Ergodic).fit_from(&start, &seqs))
            .unwrap_err();
        imitgym_hmm::use_sequential_e_step(false);
        assert_eq!(
            err,
            HmmError::ZeroLikelihood { sequence: 2 },
            "{sequential}"
        );
    }
}
