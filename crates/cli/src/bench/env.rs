//! `imitgym bench env`: reset time, env step rate against raw physics, VecEnv scaling.

use std::time::Instant;

use imitgym_env::{Action, Env, EnvConfig, ResetOptions, VecEnv};
use imitgym_sim::bench::step_throughput;
use imitgym_sim::{FRAME_SKIP, REST_POSTURE};
use serde_json::{Value, json};

/// The task benchmarked: one push per demonstration, the common case.
const TASK: &str = "box-goal";
/// Control steps timed per measurement.
const STEPS: usize = 400;
/// Batch sizes of the VecEnv scaling measurement.
const BATCH: [usize; 4] = [1, 2, 4, 8];

/// Runs the environment benchmark.
pub fn run() -> anyhow::Result<Value> {
    let cfg = EnvConfig::new(TASK);
    let mut env = Env::new(&cfg)?;
    // Reset: demonstrations included (fresh seeds, so the cache does not help), then cached.
    let t = Instant::now();
    for seed in 0..3 {
        env.reset(Some(1000 + seed), ResetOptions::default())?;
    }
    let reset_s = t.elapsed().as_secs_f64() / 3.0;
    let t = Instant::now();
    env.reset(Some(1000), ResetOptions::default())?;
    let cached_reset_s = t.elapsed().as_secs_f64();

    let hold = Action::JointPosition(env.normalize_joint_position(&REST_POSTURE));
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        env.reset(Some(1000), ResetOptions::default())?;
        let t = Instant::now();
        for _ in 0..STEPS.min(env.horizon() - 1) {
            env.step(&hold)?;
        }
        best = best.min(t.elapsed().as_secs_f64() / STEPS.min(env.horizon() - 1) as f64);
    }
    let env_steps_per_s = 1.0 / best;
    let raw = step_throughput(env.scene(), 5, 200)?;
    let raw_control_steps_per_s = raw.raw_mj_steps_per_s / FRAME_SKIP as f64;

    let mut scaling = Vec::new();
    let mut base_rate = 0.0;
    for n in BATCH {
        let mut venv = VecEnv::new(&cfg, n)?;
        venv.reset(7, ResetOptions::default())?;
        let actions = vec![hold.clone(); n];
        let steps = 200;
        let t = Instant::now();
        for _ in 0..steps {
            venv.step(&actions)?;
        }
        let rate = (n * steps) as f64 / t.elapsed().as_secs_f64();
        if n == 1 {
            base_rate = rate;
        }
        scaling.push(
            json!({"num_envs": n, "env_steps_per_s": rate, "speedup_vs_1": rate / base_rate}),
        );
    }
    Ok(json!({
        "benchmark": "env",
        "task": TASK,
        "threads": rayon::current_num_threads(),
        "reset_with_demonstrations_s": reset_s,
        "reset_cached_s": cached_reset_s,
        "env_control_steps_per_s": env_steps_per_s,
        "raw_physics_control_steps_per_s": raw_control_steps_per_s,
        "env_over_raw_ratio": env_steps_per_s / raw_control_steps_per_s,
        "env_overhead_percent": 100.0 * (raw_control_steps_per_s / env_steps_per_s - 1.0),
        "vec_env": scaling,
    }))
}
