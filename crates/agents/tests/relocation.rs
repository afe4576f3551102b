//! The relocated reproduction layout (`ReproductionLayout::Relocated`, not yet the default):
//! wherever it can be drawn, a replayed demonstration moves no box, and the oracle still
//! reproduces the invariant.

use imitgym_agents::{BenchmarkOptions, benchmark, reference_agent};
use imitgym_env::{ReproductionLayout, ResetOptions};

#[test]
fn a_replayed_demonstration_misses_every_relocated_box() {
    let agents: Vec<_> = ["oracle", "replay", "replay-3"]
        .iter()
        .map(|n| reference_agent(n).unwrap())
        .collect();
    // box-direction: three pushes per demonstration in one direction, where the shuffled
    // layout let a replay pass 88 % of 50 seeds; a relocated layout was drawn for 6 of 6 seeds.
    let task = "box-direction".to_string();
    let report = benchmark(
        &agents,
        std::slice::from_ref(&task),
        &BenchmarkOptions {
            seed: 0,
            trials: 3,
            workers: 0,
            reset: ResetOptions {
                layout: Some(ReproductionLayout::Relocated),
            },
            progress: false,
        },
    )
    .unwrap();
    let oracle = report.summary(&task, "oracle").unwrap();
    assert!(
        oracle.scored_episodes >= 2,
        "a relocated layout was drawn for only {} of 3 seeds",
        oracle.scored_episodes
    );
    for e in oracle.episodes.iter().filter(|e| e.failure.is_none()) {
        assert!(e.error_percent <= 5.0, "oracle, seed {}: {e:?}", e.seed);
    }
    for name in ["replay", "replay-3"] {
        let s = report.summary(&task, name).unwrap();
        for e in s.episodes.iter().filter(|e| e.failure.is_none()) {
            let score = e.score.as_ref().expect("a scored episode has a score");
            assert!(
                e.error_percent >= 99.0 && !e.success,
                "{name}, seed {}: a replay moved a relocated box: {score:?}",
                e.seed
            );
        }
    }
}
