//! Property tests: Baum-Welch never lowers its objective (the likelihood, without
//! pseudo-counts), rows stay stochastic and the topology's zeros stay zero, and Viterbi, the
//! most likely sequence and the forward pass agree with brute force on small models.

use imitgym_hmm::{BaumWelch, DiscreteHmm, Init, Topology};
use proptest::prelude::*;

/// A topology for `n` states.
fn topology() -> impl Strategy<Value = Topology> {
    prop_oneof![
        Just(Topology::Ergodic),
        (1usize..=2).prop_map(|max_jump| Topology::LeftRight { max_jump }),
    ]
}

/// Up to `max_n` sequences of length 1..=`max_len` over `m` symbols.
fn sequences(m: usize, max_n: usize, max_len: usize) -> impl Strategy<Value = Vec<Vec<usize>>> {
    prop::collection::vec(prop::collection::vec(0..m, 1..=max_len), 1..=max_n)
}

/// (n, m, topology, seed of the random model, sequences).
fn training_problem() -> impl Strategy<Value = (usize, usize, Topology, u64, Vec<Vec<usize>>)> {
    (1usize..=4, 1usize..=4, topology(), any::<u64>()).prop_flat_map(|(n, m, t, seed)| {
        (Just(n), Just(m), Just(t), Just(seed), sequences(m, 4, 9))
    })
}

fn all_paths(n: usize, len: usize) -> impl Iterator<Item = Vec<usize>> {
    (0..n.pow(len as u32)).map(move |code| (0..len).map(|t| code / n.pow(t as u32) % n).collect())
}

/// Allowed slack for a "never decreases" comparison: rounding of a sum of logs.
fn slack(x: f64) -> f64 {
    1e-10 * x.abs().max(1.0)
}

proptest! {
    #[test]
    fn baum_welch_never_lowers_the_likelihood((n, m, topology, seed, seqs) in training_problem()) {
        let trainer = BaumWelch {
            topology,
            max_iterations: 15,
            tolerance: None,
            emission_pseudo_count: 0.0,
            transition_pseudo_count: 0.0,
        };
        let (_, report) = trainer.fit(n, m, &seqs, Init::Random { seed }).unwrap();
        prop_assert_eq!(report.log_likelihood_history.len(), 16);
        prop_assert_eq!(&report.objective_history, &report.log_likelihood_history);
        for w in report.log_likelihood_history.windows(2) {
            prop_assert!(w[1] >= w[0] - slack(w[0]), "{:?}", report.log_likelihood_history);
        }
    }

    #[test]
    fn baum_welch_with_pseudo_counts_never_lowers_its_objective(
        (n, m, topology, seed, seqs) in training_problem(),
        pe in 0.0f64..2.0,
        pt in 0.0f64..2.0,
    ) {
        let trainer = BaumWelch {
            topology,
            max_iterations: 15,
            tolerance: None,
            emission_pseudo_count: pe,
            transition_pseudo_count: pt,
        };
        let (_, report) = trainer.fit(n, m, &seqs, Init::Random { seed }).unwrap();
        for w in report.objective_history.windows(2) {
            prop_assert!(w[1] >= w[0] - slack(w[0]), "{:?}", report.objective_history);
        }
    }

    #[test]
    fn rows_stay_stochastic_and_the_topology_holds(
        (n, m, topology, seed, seqs) in training_problem(),
        pe in 0.0f64..1.0,
        pt in 0.0f64..1.0,
        uniform in any::<bool>(),
    ) {
        let trainer = BaumWelch {
            topology,
            max_iterations: 20,
            tolerance: Some(1e-9),
            emission_pseudo_count: pe,
            transition_pseudo_count: pt,
        };
        let init = if uniform { Init::Uniform } else { Init::Random { seed } };
        let (model, report) = trainer.fit(n, m, &seqs, init).unwrap();
        prop_assert!(report.iterations <= 20);
        prop_assert_eq!(report.log_likelihood_history.len(), report.iterations + 1);
        // The model re-validates (finite, non-negative, rows summing to 1) ...
        let rebuilt = DiscreteHmm::try_from(model.to_params());
        prop_assert!(rebuilt.is_ok(), "{:?}", rebuilt);
        for row in model.transition().chunks(n).chain(model.emission().chunks(m)) {
            prop_assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // ... and keeps the zeros of the topology.
        prop_assert!(topology.check(&model).is_ok());
    }

    #[test]
    fn viterbi_equals_brute_force(
        (n, m, topology, seed) in (1usize..=3, 1usize..=4, topology(), any::<u64>()),
        len in 1usize..=6,
        symbols_seed in any::<u64>(),
    ) {
        let model = Init::Random { seed }.model(topology, n, m).unwrap();
        let seq: Vec<usize> = (0..len).map(|t| ((symbols_seed >> (3 * t)) as usize) % m).collect();
        let (path, lp) = model.viterbi(&seq).unwrap();
        let scored: Vec<(Vec<usize>, f64)> = all_paths(n, len)
            .map(|q| {
                let p = model.joint_log_probability(&q, &seq).unwrap();
                (q, p)
            })
            .collect();
        let best = scored.iter().map(|(_, p)| *p).fold(f64::NEG_INFINITY, f64::max);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        prop_assert!(close(lp, best), "{} vs {}", lp, best);
        prop_assert!(close(model.joint_log_probability(&path, &seq).unwrap(), lp));
        // Paths that use the same transitions in another order tie exactly; where the best is
        // unique, it is the path found.
        let ties: Vec<&Vec<usize>> = scored.iter().filter(|(_, p)| close(*p, best)).map(|(q, _)| q).collect();
        if ties.len() == 1 {
            prop_assert_eq!(&path, ties[0]);
        } else {
            prop_assert!(ties.contains(&&path));
        }
    }

    #[test]
    fn forward_equals_the_sum_over_paths(
        (n, m, topology, seed) in (1usize..=3, 1usize..=4, topology(), any::<u64>()),
        seq in prop::collection::vec(0usize..4, 1..=6),
    ) {
        let model = Init::Random { seed }.model(topology, n, m).unwrap();
        let seq: Vec<usize> = seq.into_iter().map(|s| s % m).collect();
        let total: f64 = all_paths(n, seq.len())
            .map(|q| model.joint_log_probability(&q, &seq).unwrap().exp())
            .sum();
        let ll = model.log_likelihood(&seq).unwrap();
        prop_assert!((ll - total.ln()).abs() <= 1e-10, "{} vs {}", ll, total.ln());
    }

    #[test]
    fn most_likely_sequence_equals_brute_force(
        (n, m, topology, seed) in (1usize..=3, 1usize..=3, topology(), any::<u64>()),
        len in 1usize..=4,
    ) {
        let model = Init::Random { seed }.model(topology, n, m).unwrap();
        let g = model.most_likely_sequence(len).unwrap();
        let mut scored = vec![];
        for q in all_paths(n, len) {
            for o in all_paths(m, len) {
                let p = model.joint_log_probability(&q, &o).unwrap();
                scored.push(((q.clone(), o), p));
            }
        }
        let best = scored.iter().map(|(_, p)| *p).fold(f64::NEG_INFINITY, f64::max);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        prop_assert!(close(g.log_probability, best), "{} vs {}", g.log_probability, best);
        prop_assert!(close(model.joint_log_probability(&g.states, &g.symbols).unwrap(), best));
        let ties: Vec<_> = scored.iter().filter(|(_, p)| close(*p, best)).map(|(qo, _)| qo.clone()).collect();
        let found = (g.states, g.symbols);
        if ties.len() == 1 {
            prop_assert_eq!(&found, &ties[0]);
        } else {
            prop_assert!(ties.contains(&found));
        }
    }
}
