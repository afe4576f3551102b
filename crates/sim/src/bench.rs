//! The step benchmark shared by `benches/step.rs` and `imitgym bench step`.

use std::time::Instant;

use crate::{Command, FRAME_SKIP, REST_POSTURE, Scene, SimError, Simulation};

/// Physics-step throughput of raw `mj_step` and of [`Simulation::step`], measured in one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepThroughput {
    /// Plain `mj_step` calls per second, controls held at the rest posture's holding torques.
    pub raw_mj_steps_per_s: f64,
    /// [`Simulation::step`] (tracker + frame skip + divergence checks), in physics steps per
    /// second.
    pub sim_physics_steps_per_s: f64,
    /// `sim / raw`: 1.0 means no overhead.
    pub ratio: f64,
    /// Physics steps timed per variant.
    pub physics_steps: usize,
}

/// Times both variants on `scene`, holding the rest posture, alternating them `rounds` times
/// with `control_steps` control steps each, and keeps the best round of each (the least
/// disturbed by the rest of the machine).
pub fn step_throughput(
    scene: &Scene,
    rounds: usize,
    control_steps: usize,
) -> Result<StepThroughput, SimError> {
    let mut sim = Simulation::new(scene);
    // Settle the holding torques, then keep them for the raw loop.
    for _ in 0..10 {
        sim.step(Command::hold(&REST_POSTURE))?;
    }
    let start = sim.state();
    let n = control_steps * FRAME_SKIP;
    let (mut best_raw, mut best_sim) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..rounds.max(1) {
        sim.set_state(&start)?;
        let t = Instant::now();
        sim.raw_mj_steps(n);
        best_raw = best_raw.min(t.elapsed().as_secs_f64());
        sim.set_state(&start)?;
        let t = Instant::now();
        for _ in 0..control_steps {
            sim.step(Command::hold(&REST_POSTURE))?;
        }
        best_sim = best_sim.min(t.elapsed().as_secs_f64());
    }
    let raw = n as f64 / best_raw;
    let simr = n as f64 / best_sim;
    Ok(StepThroughput {
        raw_mj_steps_per_s: raw,
        sim_physics_steps_per_s: simr,
        ratio: simr / raw,
        physics_steps: n,
    })
}

#[cfg(feature = "render")]
/// OSMesa frames per second at `width` × `height` from camera `overview`, over `frames` frames.
pub fn render_fps(scene: &Scene, width: u32, height: u32, frames: usize) -> Result<f64, SimError> {
    let sim = Simulation::new(scene);
    let mut r = crate::render::Renderer::new(scene, width, height)?;
    let cam = crate::render::Camera::Named("overview".into());
    r.render(&sim, &cam)?; // warm-up: shader compilation, texture upload
    let t = Instant::now();
    for _ in 0..frames {
        r.render(&sim, &cam)?;
    }
    Ok(frames as f64 / t.elapsed().as_secs_f64())
}
