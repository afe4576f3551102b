//! `imitgym soak`: the env driven for a long time by random and adversarial actions, to show
//! that nothing aborts, nothing panics, divergence ends an episode (never the process), and
//! memory does not grow.
//!
//! Episodes take turns among the [`Adversary`]s; each ends at its horizon or when the
//! physics diverges, and the next starts with a reset (the seeds cycle over
//! [`SOAK_SEEDS`], so the demonstrations are computed once and then come from the env's memory
//! or, past its last two, from its disk cache).
//! Resident memory is read from `/proc/self/status` before the first env exists, after the
//! warm-up (every env made and reset with every seed once), and at the end; the growth is end
//! against warm-up.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use anyhow::Context;
use imitgym_env::{
    Action, ActionMode, Env, EnvConfig, HAND_TARGET_HIGH, HAND_TARGET_LOW, ResetOptions,
    panic_message,
};
use imitgym_sim::N_JOINTS;
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

/// Episode seeds the soak cycles over: several, so that resets change the scene, few, so that
/// the demonstrations are computed once each (then read again from memory or disk).
pub const SOAK_SEEDS: u64 = 3;

/// The goal for the soak: resident memory grows by less than this (%) from the
/// warm-up to the end.
pub const MEMORY_GROWTH_GOAL_PERCENT: f64 = 5.0;

/// Steps between the jumps of [`Adversary::SlamLimits`]: half a second, so that each joint
/// reaches its limit before it is sent to the other.
const SLAM_PERIOD: usize = 50;

/// A hand target this far outside the workspace (m) in [`Adversary::FarHands`].
const FAR: f64 = 1.0e3;

/// How one episode of the soak acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Adversary {
    /// Joint targets drawn uniformly in the action space each step.
    RandomTargets,
    /// Joint torques drawn uniformly in the action space each step.
    RandomTorques,
    /// Every joint at its full torque, the sign alternating every step.
    BangBangTorque,
    /// Every joint target at one end of its range, then the other, every [`SLAM_PERIOD`] steps.
    SlamLimits,
    /// Hand targets far outside the workspace (±[`FAR`] m, beyond the action space), and now
    /// and then at the largest finite number.
    FarHands,
    /// Each joint target jumping to either end of its range at random, every step.
    JumpingTargets,
}

impl Adversary {
    /// Every adversary, in the order the episodes take them.
    pub const ALL: [Adversary; 6] = [
        Adversary::RandomTargets,
        Adversary::RandomTorques,
        Adversary::BangBangTorque,
        Adversary::SlamLimits,
        Adversary::FarHands,
        Adversary::JumpingTargets,
    ];

    /// Its name in the report.
    pub fn name(self) -> &'static str {
        match self {
            Adversary::RandomTargets => "random_targets",
            Adversary::RandomTorques => "random_torques",
            Adversary::BangBangTorque => "bang_bang_torque",
            Adversary::SlamLimits => "slam_limits",
            Adversary::FarHands => "far_hands",
            Adversary::JumpingTargets => "jumping_targets",
        }
    }

    fn mode(self) -> ActionMode {
        match self {
            Adversary::RandomTorques | Adversary::BangBangTorque => ActionMode::JointTorque,
            Adversary::FarHands => ActionMode::HandTargets,
            _ => ActionMode::JointPosition,
        }
    }

    /// The action of step `t` of an episode.
    fn act(self, t: usize, rng: &mut ChaCha8Rng) -> Action {
        let n = self.mode().len(N_JOINTS, 2);
        match self {
            Adversary::RandomTargets => {
                Action::JointPosition((0..n).map(|_| rng.random_range(-1.0..=1.0)).collect())
            }
            Adversary::RandomTorques => {
                Action::JointTorque((0..n).map(|_| rng.random_range(-1.0..=1.0)).collect())
            }
            Adversary::BangBangTorque => {
                let s = if t.is_multiple_of(2) { 1.0 } else { -1.0 };
                // Neighbouring joints opposite, so that the whole body is shaken.
                Action::JointTorque((0..n).map(|i| if i % 2 == 0 { s } else { -s }).collect())
            }
            Adversary::SlamLimits => {
                let s = if (t / SLAM_PERIOD).is_multiple_of(2) {
                    1.0
                } else {
                    -1.0
                };
                Action::JointPosition(vec![s; n])
            }
            Adversary::FarHands => {
                let far = |hand: usize, k: usize| match (t / 25 + 3 * hand + k) % 4 {
                    0 => HAND_TARGET_HIGH[k] + FAR,
                    1 => HAND_TARGET_LOW[k] - FAR,
                    2 => f64::MAX,
                    _ => -f64::MAX,
                };
                Action::HandTargets(
                    std::array::from_fn::<[f64; 3], 2, _>(|h| std::array::from_fn(|k| far(h, k)))
                        .into(),
                )
            }
            Adversary::JumpingTargets => Action::JointPosition(
                (0..n)
                    .map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 })
                    .collect(),
            ),
        }
    }
}

/// `imitgym soak`'s options.
#[derive(Debug, Clone)]
pub struct Args {
    /// Control steps in all.
    pub steps: u64,
    /// Task id or TOML file.
    pub task: String,
    /// Seed of the random actions and of the episode seeds.
    pub seed: u64,
    /// No progress bar.
    pub quiet: bool,
}

/// Resident memory of this process (kB), from `/proc/self/status`; `None` elsewhere.
pub fn resident_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[derive(Default)]
struct Tally {
    steps: u64,
    episodes: u64,
    divergences: u64,
    errors: u64,
    panics: u64,
}

/// Runs the soak and returns its report.
pub fn run(args: &Args) -> anyhow::Result<Value> {
    anyhow::ensure!(args.steps > 0, "--steps: at least 1");
    let rss_start = resident_kb();
    let modes = [
        ActionMode::JointPosition,
        ActionMode::JointTorque,
        ActionMode::HandTargets,
    ];
    let config = |mode| EnvConfig {
        action_mode: mode,
        ..EnvConfig::new(&args.task)
    };
    let mut envs: Vec<Env> = modes
        .iter()
        .map(|&m| Env::new(&config(m)))
        .collect::<Result<_, _>>()
        .with_context(|| format!("task `{}`", args.task))?;
    let seeds: Vec<u64> = (0..SOAK_SEEDS).map(|k| args.seed.wrapping_add(k)).collect();
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(args.steps).with_style(ProgressStyle::with_template(
            "{elapsed_precise} {bar:30} {pos}/{len} steps ({per_sec}) eta {eta} {msg}",
        )?)
    };
    bar.set_message("warm-up: the demonstrations of every seed");
    for env in &mut envs {
        for &s in &seeds {
            env.reset(Some(s), ResetOptions::default())?;
        }
    }
    let rss_warm = resident_kb();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let mut tallies: Vec<Tally> = Adversary::ALL.iter().map(|_| Tally::default()).collect();
    let mut first_problems: Vec<String> = Vec::new();
    let t0 = Instant::now();
    let mut done = 0u64;
    let mut episode = 0usize;
    while done < args.steps {
        let a = episode % Adversary::ALL.len();
        let adversary = Adversary::ALL[a];
        let m = modes
            .iter()
            .position(|&m| m == adversary.mode())
            .expect("every mode has an env");
        let seed = seeds[episode % seeds.len()];
        bar.set_message(adversary.name());
        envs[m].reset(Some(seed), ResetOptions::default())?;
        let tally = &mut tallies[a];
        tally.episodes += 1;
        let mut t = 0;
        while done < args.steps {
            let action = adversary.act(t, &mut rng);
            let env = &mut envs[m];
            let stepped = catch_unwind(AssertUnwindSafe(|| env.step(&action)));
            t += 1;
            done += 1;
            tally.steps += 1;
            if done.is_multiple_of(1000) {
                bar.set_position(done);
            }
            match stepped {
                Ok(Ok(step)) => {
                    if step.info.diverged {
                        tally.divergences += 1;
                    }
                    if step.terminated || step.truncated {
                        break;
                    }
                }
                Ok(Err(e)) => {
                    tally.errors += 1;
                    if first_problems.len() < 10 {
                        first_problems.push(format!("{}: {e}", adversary.name()));
                    }
                    break;
                }
                Err(p) => {
                    tally.panics += 1;
                    if first_problems.len() < 10 {
                        first_problems.push(format!(
                            "{}: panicked: {}",
                            adversary.name(),
                            panic_message(p.as_ref())
                        ));
                    }
                    envs[m] = Env::new(&config(adversary.mode()))?;
                    break;
                }
            }
        }
        episode += 1;
    }
    let wall = t0.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let rss_end = resident_kb();
    let growth = match (rss_warm, rss_end) {
        (Some(w), Some(e)) if w > 0 => Some(100.0 * (e as f64 - w as f64) / w as f64),
        _ => None,
    };
    let sum = |f: fn(&Tally) -> u64| tallies.iter().map(f).sum::<u64>();
    let per: serde_json::Map<String, Value> = Adversary::ALL
        .iter()
        .zip(&tallies)
        .map(|(a, t)| {
            (
                a.name().to_string(),
                json!({
                    "steps": t.steps,
                    "episodes": t.episodes,
                    "divergences": t.divergences,
                    "errors": t.errors,
                    "panics": t.panics,
                }),
            )
        })
        .collect();
    Ok(json!({
        "task": args.task,
        "seed": args.seed,
        "steps": done,
        "episodes": sum(|t| t.episodes),
        "wall_s": wall,
        "steps_per_s": done as f64 / wall,
        "divergences": sum(|t| t.divergences),
        "errors": sum(|t| t.errors),
        "panics": sum(|t| t.panics),
        "first_problems": first_problems,
        "rss_kb": {"start": rss_start, "warm": rss_warm, "end": rss_end},
        "rss_growth_percent": growth,
        "memory_goal_percent": MEMORY_GROWTH_GOAL_PERCENT,
        "memory_goal_met": growth.map(|g| g < MEMORY_GROWTH_GOAL_PERCENT),
        "adversaries": per,
    }))
}
