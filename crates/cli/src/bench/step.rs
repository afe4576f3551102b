//! `imitgym bench step`: raw `mj_step` vs `Simulation::step`, and OSMesa frame rate.

use imitgym_sim::Scene;
use imitgym_sim::bench::{render_fps, step_throughput};
use serde_json::{Value, json};

/// Rounds of the alternating raw/sim timing; the best of each is kept.
const ROUNDS: usize = 7;
/// Control steps per round (5 physics steps each): 2 s of simulated time.
const CONTROL_STEPS: usize = 200;

/// Runs the step benchmark and the 640×480 render benchmark.
pub fn run() -> anyhow::Result<Value> {
    let scene = Scene::builtin()?;
    let s = step_throughput(&scene, ROUNDS, CONTROL_STEPS)?;
    let fps = render_fps(&scene, 640, 480, 30)?;
    Ok(json!({
        "benchmark": "step",
        "scene": "builtin (DB humanoid, table, 3 boxes)",
        "physics_steps_per_round": s.physics_steps,
        "rounds": ROUNDS,
        "raw_mj_step_per_s": s.raw_mj_steps_per_s,
        "simulation_step_physics_steps_per_s": s.sim_physics_steps_per_s,
        "ratio_sim_over_raw": s.ratio,
        "overhead_percent": 100.0 * (1.0 / s.ratio - 1.0),
        "osmesa_640x480_fps": fps,
    }))
}
