//! `imitgym bench step`: raw `mj_step` vs `Simulation::step`, and the OSMesa frame rate
//! against MuJoCo's own Python `Renderer` on the same scene, state, camera and size.
//!
//! The Python side is `scripts/bench_render.py`, run by `$IMITGYM_PYTHON` (or `python3`) when it
//! imports `mujoco` and its OSMesa backend works; otherwise `"python_renderer"` is `null` and
//! `"python_renderer_reason"` says why. imitgym renders [`RENDER_ROUNDS`] rounds before the
//! Python side and as many after it; each side's figure is its best round (a busy moment of the
//! machine slows a round, never speeds one up). The rollout profile (shadows and reflections
//! off, [`RenderProfile::Rollout`]) is timed in rounds interleaved with the full scene's, on
//! the same state and camera: its own figure, not the goal's (the goal is the same scene).
//!
//! `gif`: a rollout of [`GIF_FRAMES`] frames at 320×240 (what `imitgym demo` films), rendered
//! once, then written in each encoding ([`GifEncoding`]): encoding time per frame (rendering
//! excluded) and the file's size.

use anyhow::Result;
use imitgym_sim::bench::{gif_costs, render_fps, render_fps_with, step_throughput};
use imitgym_sim::render::{GifEncoding, RenderProfile};
use imitgym_sim::{BUILTIN_MJCF, Scene, Simulation};
use serde_json::{Value, json};

/// Rounds of the alternating raw/sim timing; the best of each is kept.
const ROUNDS: usize = 7;
/// Control steps per round (5 physics steps each): 2 s of simulated time.
const CONTROL_STEPS: usize = 200;
/// The rendered size and camera: a 640×480 overview, the size of the render figures.
const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;
const CAMERA: &str = "overview";
/// Frames per render round, and rounds per side before and after the Python renderer.
const FRAMES: usize = 30;
const RENDER_ROUNDS: usize = 3;
/// The goal of the performance issue: imitgym's frames/s at least this many times the Python
/// renderer's.
const GOAL_SPEEDUP_OVER_PYTHON: f64 = 1.5;

/// Frames of the GIF figure: 450, the longest `imitgym demo` reproduction (18 s at 25 frames/s).
const GIF_FRAMES: usize = 450;

/// The Python renderer's side, relative to this crate.
const SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scripts/bench_render.py");

/// Runs `scripts/bench_render.py` on the built-in scene at rest; `Err(reason)` if it cannot run.
fn python_renderer(scene: &Scene) -> std::result::Result<Value, String> {
    let spec = json!({
        "files": BUILTIN_MJCF,
        "scene": "scene.xml",
        "qpos": Simulation::new(scene).state().qpos,
        "width": WIDTH,
        "height": HEIGHT,
        "camera": CAMERA,
        "frames": FRAMES,
        "rounds": 2 * RENDER_ROUNDS,
    });
    super::run_script(
        SCRIPT,
        &spec,
        "it needs the mujoco package and PyOpenGL; set IMITGYM_PYTHON to an interpreter that \
         has them",
    )
}

fn best(fps: impl IntoIterator<Item = f64>) -> Option<f64> {
    fps.into_iter().filter(|f| f.is_finite()).reduce(f64::max)
}

/// Runs the step benchmark and the 640×480 render benchmark.
pub fn run() -> Result<Value> {
    let scene = Scene::builtin()?;
    let s = step_throughput(&scene, ROUNDS, CONTROL_STEPS)?;
    let mut ours = Vec::new();
    for _ in 0..RENDER_ROUNDS {
        ours.push(render_fps(&scene, WIDTH, HEIGHT, FRAMES)?);
    }
    let theirs = python_renderer(&scene);
    for _ in 0..RENDER_ROUNDS {
        ours.push(render_fps(&scene, WIDTH, HEIGHT, FRAMES)?);
    }
    let ours_best = best(ours.iter().copied());
    let mut full = Vec::new();
    let mut rollout = Vec::new();
    for _ in 0..RENDER_ROUNDS {
        full.push(render_fps_with(
            &scene,
            WIDTH,
            HEIGHT,
            FRAMES,
            RenderProfile::Full,
        )?);
        rollout.push(render_fps_with(
            &scene,
            WIDTH,
            HEIGHT,
            FRAMES,
            RenderProfile::Rollout,
        )?);
    }
    let (full_best, rollout_best) = (best(full.iter().copied()), best(rollout.iter().copied()));
    let gif_dir = std::env::temp_dir().join(format!("imitgym-bench-gif-{}", std::process::id()));
    std::fs::create_dir_all(&gif_dir)?;
    let encodings = [GifEncoding::PerFrame, GifEncoding::Differenced];
    let costs = gif_costs(&scene, 320, 240, GIF_FRAMES, &encodings, &gif_dir);
    let _ = std::fs::remove_dir_all(&gif_dir);
    let costs = costs?;
    let gif_figure = |c: &imitgym_sim::bench::GifCost| {
        json!({
            "frames": c.frames,
            "encode_ms_per_frame": c.encode_s_per_frame * 1e3,
            "bytes": c.bytes,
        })
    };
    let (python, reason) = match &theirs {
        Ok(v) => (v.clone(), Value::Null),
        Err(why) => (Value::Null, Value::String(why.clone())),
    };
    let theirs_best = best(
        python["fps"]
            .as_array()
            .into_iter()
            .flatten()
            .filter_map(Value::as_f64),
    );
    let speedup = ours_best.zip(theirs_best).map(|(o, t)| o / t);
    Ok(json!({
        "benchmark": "step",
        "scene": "builtin (DB humanoid, table, 3 boxes)",
        "physics_steps_per_round": s.physics_steps,
        "rounds": ROUNDS,
        "raw_mj_step_per_s": s.raw_mj_steps_per_s,
        "simulation_step_physics_steps_per_s": s.sim_physics_steps_per_s,
        "ratio_sim_over_raw": s.ratio,
        "overhead_percent": 100.0 * (1.0 / s.ratio - 1.0),
        "render": {
            "width": WIDTH,
            "height": HEIGHT,
            "camera": CAMERA,
            "frames_per_round": FRAMES,
            "osmesa_fps_rounds": ours,
            "osmesa_fps": ours_best,
            "python_renderer": python,
            "python_renderer_reason": reason,
            "python_renderer_fps": theirs_best,
            "speedup_over_python_renderer": speedup,
            "goal_speedup": GOAL_SPEEDUP_OVER_PYTHON,
            "meets_goal": speedup.map(|s| s >= GOAL_SPEEDUP_OVER_PYTHON),
            "full_profile_fps_rounds": full,
            "rollout_profile_fps_rounds": rollout,
            "rollout_profile_fps": rollout_best,
            "rollout_over_full": rollout_best.zip(full_best).map(|(r, f)| r / f),
            "rollout_over_python_renderer": rollout_best.zip(theirs_best).map(|(r, t)| r / t),
        },
        "gif": {
            "width": 320,
            "height": 240,
            "per_frame_palette": gif_figure(&costs[0]),
            "differenced": gif_figure(&costs[1]),
            "size_ratio": costs[0].bytes as f64 / costs[1].bytes.max(1) as f64,
            "encode_time_ratio": costs[0].encode_s_per_frame / costs[1].encode_s_per_frame,
        },
        // The figure of earlier runs, kept under its name: the best round.
        "osmesa_640x480_fps": ours_best,
    }))
}
