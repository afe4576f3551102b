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
    render_fps_with(
        scene,
        width,
        height,
        frames,
        crate::render::RenderProfile::Full,
    )
}

#[cfg(feature = "render")]
/// [`render_fps`] with a render profile.
pub fn render_fps_with(
    scene: &Scene,
    width: u32,
    height: u32,
    frames: usize,
    profile: crate::render::RenderProfile,
) -> Result<f64, SimError> {
    let sim = Simulation::new(scene);
    let mut r = crate::render::Renderer::new(scene, width, height)?.with_profile(profile);
    let cam = crate::render::Camera::Named("overview".into());
    r.render(&sim, &cam)?; // warm-up: shader compilation, texture upload
    let t = Instant::now();
    for _ in 0..frames {
        r.render(&sim, &cam)?;
    }
    Ok(frames as f64 / t.elapsed().as_secs_f64())
}

#[cfg(feature = "render")]
/// What writing one rollout's frames as a GIF costs, in one encoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GifCost {
    /// Frames written.
    pub frames: usize,
    /// Seconds of encoding (the writer's `push` and `finish`) per frame, rendering excluded.
    pub encode_s_per_frame: f64,
    /// The file's size.
    pub bytes: u64,
}

#[cfg(feature = "render")]
/// `frames` frames of a rollout at `width` × `height` from `overview` (the right arm swinging
/// over the table, a frame every 4 control steps, as `imitgym demo` films), rendered once and
/// then written as a GIF in each of `encodings` into `dir`: the encoding time per frame and
/// the file size of each.
pub fn gif_costs(
    scene: &Scene,
    width: u32,
    height: u32,
    frames: usize,
    encodings: &[crate::render::GifEncoding],
    dir: &std::path::Path,
) -> Result<Vec<GifCost>, SimError> {
    use crate::render::{Camera, GifWriter, RenderProfile, Renderer};
    let mut sim = Simulation::new(scene);
    let mut renderer = Renderer::new(scene, width, height)?.with_profile(RenderProfile::Rollout);
    let camera = Camera::Named("overview".into());
    let layout = scene.layout();
    let joint = |name: &str| layout.joint_index(name);
    let (sfe, saa, eb) = (joint("R_SFE"), joint("R_SAA"), joint("R_EB"));
    let mut shot = Vec::with_capacity(frames);
    let mut q = REST_POSTURE;
    for k in 0..frames * 4 {
        let t = k as f64 * sim.control_dt();
        for (j, amplitude, rate) in [(sfe, 0.6, 1.1), (saa, 0.3, 0.7), (eb, 0.5, 1.7)] {
            if let Some(j) = j {
                q[j] = REST_POSTURE[j] + amplitude * (rate * t).sin();
            }
        }
        sim.step(Command::hold(&q))?;
        if k % 4 == 3 {
            shot.push(renderer.render(&sim, &camera)?);
        }
    }
    let mut out = Vec::with_capacity(encodings.len());
    for (i, &encoding) in encodings.iter().enumerate() {
        let path = dir.join(format!("bench-{i}.gif"));
        let t = Instant::now();
        let mut gif = GifWriter::with_encoding(&path, width, height, 25.0, encoding)?;
        for f in &shot {
            gif.push(f)?;
        }
        gif.finish()?;
        let seconds = t.elapsed().as_secs_f64();
        let bytes = std::fs::metadata(&path)
            .map_err(|e| SimError::Write {
                path: path.clone(),
                reason: e.to_string(),
            })?
            .len();
        let _ = std::fs::remove_file(&path);
        out.push(GifCost {
            frames: shot.len(),
            encode_s_per_frame: seconds / shot.len().max(1) as f64,
            bytes,
        });
    }
    Ok(out)
}
