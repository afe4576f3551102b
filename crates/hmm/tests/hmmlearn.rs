//! Agreement with hmmlearn's `CategoricalHMM` (0.3.3) through the fixtures written by
//! `tests/fixtures/make_fixtures.py`: log-likelihoods and Viterbi paths to 1e-9 for fixed
//! parameters, Baum-Welch parameters to 1e-6 for a fixed start and iteration count.

use imitgym_hmm::{BaumWelch, DiscreteHmm, HmmParams, Topology};
use serde::Deserialize;

#[derive(Deserialize)]
struct Reference {
    hmmlearn: String,
    scoring: Vec<ScoringCase>,
    baum_welch: Vec<BaumWelchCase>,
}

#[derive(Deserialize)]
struct ScoringCase {
    name: String,
    model: HmmParams,
    sequences: Vec<Scored>,
}

#[derive(Deserialize)]
struct Scored {
    symbols: Vec<usize>,
    log_likelihood: f64,
    viterbi_log_probability: f64,
    viterbi_path: Vec<usize>,
}

#[derive(Deserialize)]
struct BaumWelchCase {
    name: String,
    max_jump: Option<usize>,
    iterations: usize,
    emission_pseudo_count: f64,
    transition_pseudo_count: f64,
    start: HmmParams,
    sequences: Vec<Vec<usize>>,
    fitted: HmmParams,
    log_likelihood_history: Vec<f64>,
    final_log_likelihood: f64,
}

fn reference() -> Reference {
    let text = include_str!("fixtures/hmmlearn_reference.json");
    serde_json::from_str(text).expect("the fixture parses")
}

#[test]
fn fixture_is_from_hmmlearn_0_3() {
    assert!(reference().hmmlearn.starts_with("0.3"));
}

#[test]
fn log_likelihood_matches_hmmlearn() {
    let mut checked = 0;
    for case in reference().scoring {
        let model = DiscreteHmm::try_from(case.model).unwrap();
        for s in &case.sequences {
            let ll = model.log_likelihood(&s.symbols).unwrap();
            assert!(
                (ll - s.log_likelihood).abs() <= 1e-9,
                "{}: T = {}: {ll} vs hmmlearn {}",
                case.name,
                s.symbols.len(),
                s.log_likelihood
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 19);
}

#[test]
fn viterbi_matches_hmmlearn() {
    for case in reference().scoring {
        let model = DiscreteHmm::try_from(case.model).unwrap();
        for s in &case.sequences {
            let (path, lp) = model.viterbi(&s.symbols).unwrap();
            assert_eq!(
                path,
                s.viterbi_path,
                "{}: T = {}",
                case.name,
                s.symbols.len()
            );
            assert!(
                (lp - s.viterbi_log_probability).abs() <= 1e-9,
                "{}: {lp} vs hmmlearn {}",
                case.name,
                s.viterbi_log_probability
            );
        }
    }
}

/// Asserts agreement within `tol`; returns the largest difference.
fn assert_close(name: &str, what: &str, ours: &[f64], theirs: &[f64], tol: f64) -> f64 {
    assert_eq!(ours.len(), theirs.len(), "{name}: {what}");
    let mut worst: f64 = 0.0;
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= tol,
            "{name}: {what}[{i}] = {a} vs hmmlearn {b}"
        );
        worst = worst.max((a - b).abs());
    }
    worst
}

#[test]
fn baum_welch_matches_hmmlearn() {
    let cases = reference().baum_welch;
    assert_eq!(cases.len(), 4);
    for case in cases {
        let start = DiscreteHmm::try_from(case.start).unwrap();
        let trainer = BaumWelch {
            topology: match case.max_jump {
                Some(max_jump) => Topology::LeftRight { max_jump },
                None => Topology::Ergodic,
            },
            max_iterations: case.iterations,
            tolerance: None,
            emission_pseudo_count: case.emission_pseudo_count,
            transition_pseudo_count: case.transition_pseudo_count,
        };
        let (fitted, report) = trainer.fit_from(&start, &case.sequences).unwrap();
        assert_eq!(report.iterations, case.iterations);
        assert!(!report.converged);
        let expected = DiscreteHmm::try_from(case.fitted).unwrap();
        let name = &case.name;
        let worst = [
            assert_close(name, "π", fitted.initial(), expected.initial(), 1e-6),
            assert_close(name, "A", fitted.transition(), expected.transition(), 1e-6),
            assert_close(name, "B", fitted.emission(), expected.emission(), 1e-6),
        ];
        eprintln!(
            "{name}: largest parameter difference {:.1e}",
            worst.iter().fold(0.0f64, |a, &b| a.max(b))
        );
        // hmmlearn's history holds the log-likelihood before each re-estimation; ours also
        // the one after the last.
        let (before, last) = report.log_likelihood_history.split_at(case.iterations);
        assert_close(name, "history", before, &case.log_likelihood_history, 1e-8);
        assert_close(name, "final", last, &[case.final_log_likelihood], 1e-8);
    }
}
