//! `imitgym bench env`: reset time, env step rate against raw physics, VecEnv scaling, and the
//! allocations of an env step in each action mode.
//!
//! Every rate is the best of [`ROUNDS`] rounds, the variants alternating within each round, so
//! that a busy moment of the machine does not favour one of them.

use std::time::Instant;

use imitgym_env::{Action, ActionMode, CacheSetting, Env, EnvConfig, ResetOptions, VecEnv};
use imitgym_sim::{Command, FRAME_SKIP, REST_POSTURE, Simulation};
use serde_json::{Value, json};

/// The task benchmarked: one push per demonstration, the common case.
const TASK: &str = "box-goal";
/// Control steps timed per measurement.
const STEPS: usize = 300;
/// Rounds; the best of each variant is kept.
const ROUNDS: usize = 5;
/// Batch sizes of the VecEnv scaling measurement.
const BATCH: [usize; 4] = [1, 2, 4, 8];

/// Fresh seeds reset per task by the per-task reset measurement, unless `--seeds` says
/// otherwise: three, so that `bench all` stays near a minute and a half.
pub const RESET_SEEDS: std::ops::Range<u64> = 2000..2003;

/// The episode whose steps' allocations are counted, per action mode.
const ALLOCATION_SEED: u64 = 1000;

/// The allocations of every step of one whole [`TASK`] episode per action mode, but its last
/// (which scores the reproduction and hands it back), counted on this thread by the binary's
/// allocator ([`crate::allocations`]). The performance issue's goal: none, in every mode.
fn allocations_per_step() -> anyhow::Result<Value> {
    let mut out = serde_json::Map::new();
    for (name, mode) in [
        ("joint_position", ActionMode::JointPosition),
        ("joint_torque", ActionMode::JointTorque),
        ("hand_targets", ActionMode::HandTargets),
    ] {
        let mut config = EnvConfig::new(TASK).with_cache(CacheSetting::Off);
        config.action_mode = mode;
        let mut env = Env::new(&config)?;
        env.reset(Some(ALLOCATION_SEED), ResetOptions::default())?;
        let action = match mode {
            ActionMode::JointPosition => Action::JointPosition(vec![0.1; 30]),
            ActionMode::JointTorque => Action::JointTorque(vec![0.0; 30]),
            // Both hands over the table's near half, 10 cm above its top (z = 0.95 m).
            ActionMode::HandTargets => {
                Action::HandTargets([[0.3, -0.2, 1.05], [0.3, 0.2, 1.05]].into())
            }
        };
        let steps = env.horizon() - 1;
        let (mut total, mut worst, mut allocating) = (0u64, 0u64, 0usize);
        let mut after_first = 0u64;
        for k in 0..steps {
            let before = crate::allocations::on_this_thread();
            env.step(&action)?;
            let n = crate::allocations::on_this_thread() - before;
            total += n;
            worst = worst.max(n);
            allocating += usize::from(n > 0);
            if k > 0 {
                after_first = after_first.max(n);
            }
        }
        out.insert(
            name.into(),
            json!({
                "steps": steps,
                "allocating_steps": allocating,
                "allocations": total,
                "per_step_mean": total as f64 / steps as f64,
                "per_step_max": worst,
                // Steady state: every step but the first (where the hand-target IK sizes its
                // buffers).
                "per_step_max_after_first": after_first,
            }),
        );
    }
    Ok(Value::Object(out))
}

/// Per task: the reset time with demonstrations, over `seeds`, against the physics floor of
/// the pushes the reset kept (those of the set of demonstrations it delivered; a set thrown
/// away is waste), the smaller of two measures of it: the time MuJoCo's physics (`mj_step1`,
/// `mj_step2`) took over those control steps as they ran (`DemonstratorProfile::physics_kept`,
/// summed over the threads, each slowed when two share the machine), and the same number of
/// control steps as bare `mj_step`s of the robot at rest on one thread, timed right after the
/// task's resets ([`control_step_s`]; one box awake as in a push, but no hand on it: fewer
/// contacts to solve). Then where
/// the rest went (planning, simulating pushes that were thrown away, checking reproduction
/// layouts) and the
/// demonstrator's work (planning, simulating and layout checks; summed over threads, were it
/// to use several) against the same floor; then
/// the same resets served from the on-disk cache (a fresh env reading what the first wrote
/// into a temporary directory), and the size of an entry.
fn resets(seeds: std::ops::Range<u64>) -> anyhow::Result<Value> {
    let mut out = serde_json::Map::new();
    let dir = std::env::temp_dir().join(format!("imitgym-bench-cache-{}", std::process::id()));
    let cache = CacheSetting::Dir(dir.clone());
    for task in imitgym_env::TaskSpec::builtin_ids() {
        let mut env = Env::new(&EnvConfig::new(task).with_cache(cache.clone()))?;
        let (mut total, mut planning, mut kept, mut wasted) = (0.0, 0.0, 0, 0);
        let (mut physics_kept, mut physics_wasted) = (0.0, 0.0);
        let (mut simulating, mut layout_checks, mut sets, mut kept_simulating) = (0.0, 0.0, 0, 0.0);
        let mut worst: f64 = 0.0;
        let mut by_seed = serde_json::Map::new();
        let mut discarded = Vec::new();
        let mut last_beside = 0;
        for seed in seeds.clone() {
            let t = Instant::now();
            env.reset(Some(seed), ResetOptions::default())?;
            let reset_s = t.elapsed().as_secs_f64();
            total += reset_s;
            worst = worst.max(reset_s);
            by_seed.insert(seed.to_string(), json!(reset_s));
            let p = env.demonstrator_profile();
            let steps = p.control_steps_kept + p.control_steps_wasted;
            if steps > 0 {
                kept_simulating +=
                    p.simulating.as_secs_f64() * p.control_steps_kept as f64 / steps as f64;
            }
            planning += p.planning.as_secs_f64() + p.checking.as_secs_f64();
            simulating += p.simulating.as_secs_f64();
            layout_checks += p.layout_checks.as_secs_f64();
            sets += p.demonstration_sets;
            last_beside += p.last_beside;
            discarded.extend(
                p.discarded_sets
                    .iter()
                    .map(|why| format!("seed {seed}: {why}")),
            );
            kept += p.control_steps_kept;
            wasted += p.control_steps_wasted;
            physics_kept += p.physics_kept.as_secs_f64();
            physics_wasted += p.physics_wasted.as_secs_f64();
        }
        let n = seeds.clone().count() as f64;
        let step_s = control_step_s(env.demonstrator_scene())?;
        let at_rest = kept as f64 * step_s;
        let floor = if at_rest > 0.0 {
            physics_kept.min(at_rest)
        } else {
            physics_kept
        };
        let mut reader = Env::new(&EnvConfig::new(task).with_cache(cache.clone()))?;
        let (mut disk_total, mut disk_worst): (f64, f64) = (0.0, 0.0);
        for seed in seeds.clone() {
            let t = Instant::now();
            reader.reset(Some(seed), ResetOptions::default())?;
            let s = t.elapsed().as_secs_f64();
            disk_total += s;
            disk_worst = disk_worst.max(s);
        }
        anyhow::ensure!(
            reader.cache_stats().hits == seeds.clone().count() as u64,
            "{task}: the cache served {:?}",
            reader.cache_stats()
        );
        let info = imitgym_env::DemonstrationCache::new(&dir).info()?;
        let entry_bytes = info.bytes as f64 / info.entries.max(1) as f64;
        imitgym_env::DemonstrationCache::new(&dir).clear()?;
        out.insert(
            task.to_string(),
            json!({
                "seeds": [seeds.start, seeds.end],
                "mean_reset_s": total / n,
                "worst_reset_s": worst,
                // Each seed's reset with demonstrations, to see which seeds make the tail.
                "reset_s_by_seed": by_seed,
                // The smaller of the two below.
                "mean_physics_floor_s": floor / n,
                // MuJoCo's time over the kept pushes, as they ran (summed over threads).
                "mean_physics_of_pushes_s": physics_kept / n,
                // The kept control steps as bare mj_steps of the robot at rest, one box awake,
                // one thread.
                "mean_physics_at_rest_s": at_rest / n,
                "at_rest_control_step_s": step_s,
                "mean_physics_wasted_s": physics_wasted / n,
                // The demonstrator's own time simulating the kept pushes (tracking, contact
                // checks and recording included): the floor before 2026-12-22.
                "mean_kept_simulating_s": kept_simulating / n,
                "reset_over_floor": if floor > 0.0 { total / floor } else { f64::NAN },
                // The demonstrator's work (summed over threads, were it to use several):
                // what is not physics, whatever the cores.
                "work_over_floor": if floor > 0.0 {
                    (planning + simulating + layout_checks) / floor
                } else {
                    f64::NAN
                },
                "mean_planning_s": planning / n,
                "mean_simulating_s": simulating / n,
                "mean_layout_checks_s": layout_checks / n,
                "demonstration_sets": sets,
                // Why each set beyond a seed's first was thrown away.
                "discarded_sets": discarded,
                // Sets whose last demonstration was performed beside the others and kept.
                "last_beside": last_beside,
                "control_steps_kept": kept,
                "control_steps_wasted": wasted,
                "mean_disk_cache_reset_s": disk_total / n,
                "worst_disk_cache_reset_s": disk_worst,
                "disk_cache_speedup": total / disk_total,
                "disk_cache_entry_bytes": entry_bytes,
            }),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(Value::Object(out))
}

/// Seconds per control step of bare physics of `scene` on this thread ([`FRAME_SKIP`]
/// `mj_step`s, the controls holding the rest posture, the boxes resting on the table, one of
/// them kept awake as the box a push moves is and the other two asleep, as they are through
/// a push: `Simulation::raw_mj_steps_with_box_awake`): the best of [`ROUNDS`] runs of
/// [`STEPS`] control steps.
fn control_step_s(scene: &imitgym_sim::Scene) -> anyhow::Result<f64> {
    let mut sim = Simulation::new(scene);
    for _ in 0..10 {
        sim.step(Command::hold(&REST_POSTURE))?;
    }
    let start = sim.state();
    let mut best = f64::INFINITY;
    for _ in 0..ROUNDS {
        sim.set_state(&start)?;
        let t = Instant::now();
        sim.raw_mj_steps_with_box_awake(STEPS * FRAME_SKIP, 0);
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best / STEPS as f64)
}

/// Runs the environment benchmark, the per-task resets over `reset_seeds`.
pub fn run(reset_seeds: std::ops::Range<u64>) -> anyhow::Result<Value> {
    // No on-disk cache: the resets below measure the demonstrator.
    let cfg = EnvConfig::new(TASK).with_cache(CacheSetting::Off);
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
    // Raw physics of the same scene, its controls set to the torques that hold the rest posture
    // (so that it stays put like the env's robot does).
    let mut raw_sim = Simulation::new(env.scene());
    raw_sim.set_state(&env.simulation().state())?;
    for _ in 0..10 {
        raw_sim.step(Command::hold(&REST_POSTURE))?;
    }
    let raw_start = raw_sim.state();
    let mut venvs: Vec<VecEnv> = BATCH
        .iter()
        .map(|&n| VecEnv::new(&cfg, n))
        .collect::<Result<_, _>>()?;
    let mut pair = vec![Env::new(&cfg)?, Env::new(&cfg)?];
    let mut raw_pair = vec![Simulation::new(env.scene()), Simulation::new(env.scene())];
    let mut best_raw_pair = f64::INFINITY;
    let (mut best_env, mut best_raw, mut best_pair) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut best_vec = [f64::INFINITY; BATCH.len()];
    for _ in 0..ROUNDS {
        env.reset(Some(1000), ResetOptions::default())?;
        let t = Instant::now();
        for _ in 0..STEPS {
            env.step(&hold)?;
        }
        best_env = best_env.min(t.elapsed().as_secs_f64());
        raw_sim.set_state(&raw_start)?;
        let t = Instant::now();
        raw_sim.raw_mj_steps(STEPS * FRAME_SKIP);
        best_raw = best_raw.min(t.elapsed().as_secs_f64());
        // The ceiling for two envs: two threads stepping their own env, never synchronising.
        for e in &mut pair {
            e.reset(Some(7), ResetOptions::default())?;
        }
        let t = Instant::now();
        std::thread::scope(|s| {
            for e in &mut pair {
                let hold = &hold;
                s.spawn(move || (0..STEPS).try_for_each(|_| e.step(hold).map(|_| ())));
            }
        });
        best_pair = best_pair.min(t.elapsed().as_secs_f64());
        // And for bare physics: two threads of raw mj_step, no env at all.
        for r in &mut raw_pair {
            r.set_state(&raw_start)?;
        }
        let t = Instant::now();
        std::thread::scope(|s| {
            for r in &mut raw_pair {
                s.spawn(move || r.raw_mj_steps(STEPS * FRAME_SKIP));
            }
        });
        best_raw_pair = best_raw_pair.min(t.elapsed().as_secs_f64());
        for (k, venv) in venvs.iter_mut().enumerate() {
            venv.reset(7, ResetOptions::default())?;
            let actions = vec![hold.clone(); venv.len()];
            let t = Instant::now();
            for _ in 0..STEPS {
                venv.step(&actions)?;
            }
            best_vec[k] = best_vec[k].min(t.elapsed().as_secs_f64());
        }
    }
    let env_rate = STEPS as f64 / best_env;
    let raw_rate = STEPS as f64 / best_raw;
    let base = STEPS as f64 / best_vec[0];
    let scaling: Vec<Value> = BATCH
        .iter()
        .zip(best_vec)
        .map(|(&n, t)| {
            let rate = (n * STEPS) as f64 / t;
            json!({"num_envs": n, "env_steps_per_s": rate, "speedup_vs_1": rate / base})
        })
        .collect();
    Ok(json!({
        "benchmark": "env",
        "task": TASK,
        "threads": std::thread::available_parallelism().map_or(1, |p| p.get()),
        "rounds": ROUNDS,
        "steps_per_measurement": STEPS,
        "reset_with_demonstrations_s": reset_s,
        "reset_cached_s": cached_reset_s,
        "env_control_steps_per_s": env_rate,
        "raw_physics_control_steps_per_s": raw_rate,
        "env_over_raw_ratio": env_rate / raw_rate,
        "env_overhead_percent": 100.0 * (raw_rate / env_rate - 1.0),
        "vec_env": scaling,
        "resets": resets(reset_seeds)?,
        "allocations_per_step": allocations_per_step()?,
        "two_unsynchronised_threads_speedup_vs_1": (2 * STEPS) as f64 / best_pair / base,
        "raw_physics_two_threads_speedup": 2.0 * best_raw / best_raw_pair,
    }))
}
