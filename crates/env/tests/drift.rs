//! The demonstrator's starting aims (`imitgym_env::aim`): they take the drift out of its
//! pushes; the measurement of `DRIFT` on today's pushes.

use imitgym_env::aim::{PushDrift, fit_drift, on_plane, predicted_drift};
use imitgym_env::direction::Direction;
use imitgym_env::{CacheSetting, Env, EnvConfig, ResetOptions};
use imitgym_sim::Hand;

/// The pushes the demonstrator simulated over the resets of `task` at `seeds`, each reset's
/// first set of demonstrations delivered (the pushes of a set thrown away would depend on how
/// far its other demonstrations had got when one failed: on the threads' scheduling).
fn pushes(task: &str, seeds: impl IntoIterator<Item = u64>) -> Vec<PushDrift> {
    let mut env = Env::new(&EnvConfig::new(task).with_cache(CacheSetting::Off)).unwrap();
    let mut all = Vec::new();
    for seed in seeds {
        env.reset(Some(seed), ResetOptions::default()).unwrap();
        let profile = env.demonstrator_profile();
        assert!(
            profile.discarded_sets.is_empty(),
            "{task} seed {seed}: {:?}",
            profile.discarded_sets
        );
        all.extend_from_slice(&profile.drifts);
    }
    all
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

#[test]
fn starting_aims_take_the_drift_out_of_the_pushes() {
    let mut all = pushes("hand-choice", [1]);
    all.extend(pushes("box-sequence", [1]));
    assert!(all.len() >= 30, "{} pushes", all.len());
    // Unaimed, the boxes would have gone off by their drift; aimed, by their deviation.
    let unaimed = rms(all.iter().map(PushDrift::drift));
    let aimed = rms(all.iter().map(|p| p.deviation));
    assert!(
        aimed < 0.6 * unaimed,
        "deviation {aimed:.3} rad rms against a drift of {unaimed:.3}"
    );
    // The aims were DRIFT's (within MAX_AIM) and the corrections learnt on top.
    let predicted = rms(all
        .iter()
        .map(|p| p.drift() - predicted_drift(p.hand, p.direction, p.at)));
    assert!(predicted < unaimed, "{predicted:.3} against {unaimed:.3}");
}

/// Measures `DRIFT`: demonstrations of every manipulation task, their pushes fitted per hand
/// and direction, the table printed as Rust, with how much of today's drift `DRIFT` takes out
/// and how far the refit is from it. A few minutes in release (3 on 2 quiet cores):
/// `cargo test --release -p imitgym-env --test integration drift:: -- --ignored --nocapture`.
#[test]
#[ignore = "a measurement (minutes): prints the DRIFT table"]
fn measure_the_drift_table() {
    // Every task but the letters, which push nothing.
    let tasks: Vec<&str> = imitgym_env::TaskSpec::builtin_ids()
        .into_iter()
        .filter(|t| *t != "gesture-letters")
        .collect();
    let seeds: Vec<u64> = (3000..3013).chain(3100..3113).collect();
    let all: Vec<PushDrift> = std::thread::scope(|s| {
        let jobs: Vec<_> = tasks
            .iter()
            .map(|t| {
                let seeds = seeds.clone();
                s.spawn(move || pushes(t, seeds))
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    });
    let fit = fit_drift(&all);
    println!("// {} pushes", all.len());
    println!("pub const DRIFT: [[[f64; 3]; 8]; 2] = [");
    for hand in Hand::BOTH {
        println!("    [");
        for d in Direction::ALL {
            let n = all
                .iter()
                .filter(|p| p.hand == hand && p.direction == d)
                .count();
            match fit[hand.index()][d.index()] {
                Some(([a, b, c], residual)) => println!(
                    "        [{a:.3}, {b:.3}, {c:.3}], // {hand:?} {d}: {n} pushes, residual {residual:.3} rad"
                ),
                None => {
                    println!("        [0.0, 0.0, 0.0], // {hand:?} {d}: {n} pushes, not fitted")
                }
            }
        }
        println!("    ],");
    }
    println!("];");
    // Today's pushes against the table: how much of their drift it takes out, and how far
    // the refit is from it (the table is not iterated to its fixed point: an update changes
    // every demonstration).
    let (mut worst_gap, mut worst_at) = (0.0f64, String::new());
    for hand in Hand::BOTH {
        for d in Direction::ALL {
            let these: Vec<&PushDrift> = all
                .iter()
                .filter(|p| p.hand == hand && p.direction == d)
                .collect();
            let Some((plane, residual)) = fit[hand.index()][d.index()] else {
                continue;
            };
            let raw = rms(these.iter().map(|p| p.drift()));
            let left = rms(these
                .iter()
                .map(|p| p.drift() - predicted_drift(hand, d, p.at)));
            let gap = rms(these
                .iter()
                .map(|p| predicted_drift(hand, d, p.at) - on_plane(&plane, p.at)));
            println!(
                "// {hand:?} {d}: {} pushes, drift {raw:.3} rad rms, {left:.3} left by DRIFT, \
                 {residual:.3} by the refit, which is {gap:.3} from DRIFT",
                these.len()
            );
            if gap > worst_gap {
                (worst_gap, worst_at) = (gap, format!("{hand:?} {d}"));
            }
        }
    }
    println!("// the refit is at most {worst_gap:.3} rad rms from DRIFT ({worst_at})");
    let raw = rms(all.iter().map(PushDrift::drift));
    let left = rms(all
        .iter()
        .map(|p| p.drift() - predicted_drift(p.hand, p.direction, p.at)));
    println!("// all: drift {raw:.3} rad rms, {left:.3} left by DRIFT");
    // Over every push the table takes drift out (0.147 left of 0.225 rad rms on 2026-12-22),
    // though not on every hand and direction (DRIFT's comment).
    assert!(
        left < raw,
        "DRIFT leaves {left:.3} rad rms of a drift of {raw:.3}"
    );
}
