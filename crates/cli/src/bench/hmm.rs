//! `imitgym bench hmm`: imitgym-hmm against hmmlearn's `CategoricalHMM`, in one run.
//!
//! Three cases, the same inputs for both (the start model, sequences and model are drawn here
//! from seeded `ChaCha8Rng`s and sent to `scripts/bench_hmmlearn.py` as JSON on its stdin):
//!
//! * `paper_baum_welch`: 7 states, 5 symbols, four sequences of 7, exactly 50 re-estimations;
//! * `paper_viterbi_and_score`: Viterbi path plus log-likelihood of one sequence of 7;
//! * `large_baum_welch`: 20 states, 16 symbols, four sequences of 1000, exactly 20
//!   re-estimations.
//!
//! Baum-Welch runs without pseudo-counts and from an ergodic random start on both sides, so
//! the final log-likelihoods must agree (reported as `agrees`). Each sample times `inner` calls;
//! the time reported is the median over samples of the time per call. The interpreter is
//! `$IMITGYM_PYTHON` or `python3`; if it cannot `import hmmlearn`, `"hmmlearn"` is `null` and
//! `"hmmlearn_reason"` says why. `speedup` is
//! hmmlearn's median over ours; `speedup_of_minima` the same for the fastest samples, which
//! is less disturbed by other work on a shared machine.

use std::process::Command;
use std::time::Instant;

use anyhow::Result;
use imitgym_hmm::{BaumWelch, DiscreteHmm, Init, Topology};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// The hmmlearn side, relative to this crate.
const SCRIPT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scripts/bench_hmmlearn.py"
);

/// The performance issue's goals over hmmlearn (same run, same inputs): Baum-Welch at the
/// paper's size at least 50×, the large case at least 10×.
const GOAL_PAPER_SPEEDUP: f64 = 50.0;
const GOAL_LARGE_SPEEDUP: f64 = 10.0;

enum Work {
    BaumWelch {
        start: DiscreteHmm,
        sequences: Vec<Vec<usize>>,
        iterations: usize,
    },
    ViterbiAndScore {
        model: DiscreteHmm,
        sequence: Vec<usize>,
    },
}

struct Case {
    name: &'static str,
    description: &'static str,
    /// Speed-up over hmmlearn that the issue asks for, if any.
    goal: Option<f64>,
    work: Work,
    /// (samples, inner calls per sample) for imitgym-hmm and for hmmlearn.
    ours: (usize, usize),
    theirs: (usize, usize),
}

fn sequences(rng: &mut ChaCha8Rng, n: usize, len: usize, m: usize) -> Vec<Vec<usize>> {
    (0..n)
        .map(|_| (0..len).map(|_| rng.random_range(0..m)).collect())
        .collect()
}

fn cases() -> Result<Vec<Case>> {
    let mut rng = ChaCha8Rng::seed_from_u64(2004);
    let paper_start = Init::Random { seed: 1 }.model(Topology::Ergodic, 7, 5)?;
    let paper_model = Init::Random { seed: 2 }.model(Topology::Ergodic, 7, 5)?;
    let large_start = Init::Random { seed: 3 }.model(Topology::Ergodic, 20, 16)?;
    Ok(vec![
        Case {
            name: "paper_baum_welch",
            description: "Baum-Welch, 7 states x 5 symbols, four sequences of 7, 50 iterations",
            goal: Some(GOAL_PAPER_SPEEDUP),
            work: Work::BaumWelch {
                start: paper_start,
                sequences: sequences(&mut rng, 4, 7, 5),
                iterations: 50,
            },
            ours: (31, 20),
            theirs: (15, 1),
        },
        Case {
            name: "paper_viterbi_and_score",
            description: "Viterbi path + log-likelihood, 7 states x 5 symbols, one sequence of 7",
            goal: None,
            work: Work::ViterbiAndScore {
                model: paper_model,
                sequence: sequences(&mut rng, 1, 7, 5).remove(0),
            },
            ours: (31, 2000),
            theirs: (31, 20),
        },
        Case {
            name: "large_baum_welch",
            description: "Baum-Welch, 20 states x 16 symbols, four sequences of 1000, 20 iterations",
            goal: Some(GOAL_LARGE_SPEEDUP),
            work: Work::BaumWelch {
                start: large_start,
                sequences: sequences(&mut rng, 4, 1000, 16),
                iterations: 20,
            },
            ours: (11, 1),
            theirs: (5, 1),
        },
    ])
}

/// Median and minimum of the per-call times of `samples` samples of `inner` calls.
fn time<T>(samples: usize, inner: usize, mut f: impl FnMut() -> T) -> (f64, f64) {
    std::hint::black_box(f()); // warm-up
    let mut times: Vec<f64> = (0..samples)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..inner {
                std::hint::black_box(f());
            }
            t0.elapsed().as_secs_f64() / inner as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    (times[times.len() / 2], times[0])
}

fn trainer(iterations: usize) -> BaumWelch {
    BaumWelch {
        max_iterations: iterations,
        tolerance: None,
        emission_pseudo_count: 0.0,
        transition_pseudo_count: 0.0,
        ..BaumWelch::new(Topology::Ergodic)
    }
}

fn measure_ours(case: &Case) -> Result<Value> {
    let (samples, inner) = case.ours;
    Ok(match &case.work {
        Work::BaumWelch {
            start,
            sequences,
            iterations,
        } => {
            let t = trainer(*iterations);
            let (median, min) = time(samples, inner, || t.fit_from(start, sequences));
            let (_, report) = t.fit_from(start, sequences)?;
            // The same fit with every E-step on this thread, in the same run: what the
            // parallel E-step gives here (the same bits either way).
            let parallel = imitgym_hmm::parallel_e_step_applies(
                sequences.iter().map(|s| s.len()),
                start.n_states(),
            );
            let sequential = parallel.then(|| {
                imitgym_hmm::use_sequential_e_step(true);
                let (median, _) = time(samples, inner, || t.fit_from(start, sequences));
                imitgym_hmm::use_sequential_e_step(false);
                median
            });
            json!({
                "median_s": median, "min_s": min, "samples": samples, "inner": inner,
                "iterations": report.iterations,
                "final_log_likelihood": report.final_log_likelihood(),
                "parallel_e_step": sequential.is_some(),
                "sequential_e_step_median_s": sequential,
                "parallel_over_sequential": sequential.map(|s| s / median),
            })
        }
        Work::ViterbiAndScore { model, sequence } => {
            let (median, min) = time(samples, inner, || {
                (model.viterbi(sequence), model.log_likelihood(sequence))
            });
            json!({
                "median_s": median, "min_s": min, "samples": samples, "inner": inner,
                "viterbi_log_probability": model.viterbi(sequence)?.1,
                "log_likelihood": model.log_likelihood(sequence)?,
            })
        }
    })
}

/// The input of `scripts/bench_hmmlearn.py`.
fn hmmlearn_input(cases: &[Case]) -> Value {
    let list: Vec<Value> = cases
        .iter()
        .map(|c| {
            let (samples, inner) = c.theirs;
            match &c.work {
                Work::BaumWelch {
                    start,
                    sequences,
                    iterations,
                } => json!({
                    "name": c.name, "kind": "baum_welch", "start": start.to_params(),
                    "sequences": sequences, "iterations": iterations,
                    "samples": samples, "inner": inner,
                }),
                Work::ViterbiAndScore { model, sequence } => json!({
                    "name": c.name, "kind": "viterbi_and_score", "model": model.to_params(),
                    "sequence": sequence, "samples": samples, "inner": inner,
                }),
            }
        })
        .collect();
    json!({ "cases": list })
}

/// hmmlearn's output, or why there is none.
fn run_hmmlearn(cases: &[Case]) -> std::result::Result<Value, String> {
    let python = super::python();
    let probe = Command::new(&python)
        .args(["-c", "import hmmlearn"])
        .output()
        .map_err(|e| format!("{python} could not be started: {e}"))?;
    if !probe.status.success() {
        return Err(format!(
            "{python} -c \"import hmmlearn\" failed (pip install hmmlearn): {}",
            String::from_utf8_lossy(&probe.stderr).trim()
        ));
    }
    super::run_script(SCRIPT, &hmmlearn_input(cases), "pip install hmmlearn")
}

/// Whether two numbers reported by both sides agree to 1e-6 (relative, at least absolute).
fn agrees(a: &Value, b: &Value) -> Option<bool> {
    let (a, b) = (a.as_f64()?, b.as_f64()?);
    Some((a - b).abs() <= 1e-6 * a.abs().max(1.0))
}

/// Times the three cases with imitgym-hmm and, when it is installed, with hmmlearn, and
/// returns the timings, the speed-ups and whether the results agree, as one JSON object.
pub fn run() -> Result<Value> {
    let cases = cases()?;
    let theirs = run_hmmlearn(&cases);
    let mut out = Vec::new();
    for case in &cases {
        let ours = measure_ours(case)?;
        let hmmlearn = theirs
            .as_ref()
            .ok()
            .and_then(|t| t["cases"].get(case.name))
            .cloned();
        let ratio = |key: &str| {
            hmmlearn
                .as_ref()
                .and_then(|h| Some(h[key].as_f64()? / ours[key].as_f64()?))
        };
        let speedup = ratio("median_s");
        let agree = hmmlearn.as_ref().and_then(|h| {
            let keys = [
                "final_log_likelihood",
                "viterbi_log_probability",
                "log_likelihood",
            ];
            let checks: Vec<bool> = keys
                .iter()
                .filter_map(|k| agrees(&ours[*k], &h[*k]))
                .collect();
            (!checks.is_empty()).then(|| checks.iter().all(|&c| c))
        });
        out.push(json!({
            "name": case.name,
            "description": case.description,
            "imitgym_hmm": ours,
            "hmmlearn": hmmlearn,
            "speedup": speedup,
            "speedup_of_minima": ratio("min_s"),
            "goal_speedup": case.goal,
            "meets_goal": case.goal.zip(speedup).map(|(g, s)| s >= g),
            "agrees": agree,
        }));
    }
    let (hmmlearn, reason) = match &theirs {
        Ok(t) => (
            json!({ "version": t["hmmlearn"], "numpy": t["numpy"], "python": t["python"] }),
            Value::Null,
        ),
        Err(why) => (Value::Null, Value::String(why.clone())),
    };
    Ok(json!({
        "bench": "hmm",
        "statistic": "median over samples of the seconds per call (a sample times `inner` calls)",
        "cases": out,
        "hmmlearn": hmmlearn,
        "hmmlearn_reason": reason,
    }))
}
