//! One [`Renderer`] per thread, for callers that cannot hold one (a `Renderer` is not `Send`;
//! an environment that must be `Send + Sync` renders through [`render_rgb`]).

use std::cell::RefCell;
use std::sync::Arc;

use image::RgbImage;

use super::{Camera, RenderProfile, Renderer};
use crate::{SimError, Simulation};

thread_local! {
    /// This thread's renderers, the most recently used last, made on first use and dropped
    /// (GL contexts and all) with the thread.
    static RENDERERS: RefCell<Vec<Renderer>> = const { RefCell::new(Vec::new()) };
    /// How many renderers this thread has made ([`renderers_made_on_this_thread`]).
    static MADE: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

/// The most renderers one thread keeps: 4, so that a synchronous vector env of up to four
/// envs (each its own compiled scene) rendering on one thread, or two envs side by side,
/// reuses each env's renderer instead of making a GL context and MuJoCo's shaders and
/// textures anew every frame. Each holds its frame's buffers and the scene's shadow map
/// (2048², 16 MB for the built-in scene); the least recently used goes first. Tested by
/// `renderers_are_kept_per_scene_and_size` (`tests/render.rs`).
pub const RENDERERS_PER_THREAD: usize = 4;

/// How many renderers [`render_rgb`] and [`render_rgb_with`] have made on this thread: a new
/// one for each (scene, frame size) that is not among the last [`RENDERERS_PER_THREAD`] used.
/// For tests and profiling.
pub fn renderers_made_on_this_thread() -> u64 {
    MADE.with(|m| m.get())
}

/// Renders `sim` from `camera` as a `width` × `height` RGB image (rows top to bottom) with this
/// thread's renderer.
///
/// The renderer is kept between calls and reused for the same simulation model (the same
/// `Arc<MjModel>`, i.e. a clone of the same [`Scene`](crate::Scene)) and frame size; a thread
/// keeps its last [`RENDERERS_PER_THREAD`], and another (scene, size) makes a new one, which
/// costs a GL context and MuJoCo's shader and texture set-up. So rendering more scenes or
/// sizes than that in turn on one thread is slow; hold a [`Renderer`] for that.
///
/// # Errors
/// As [`Renderer::new`] (a frame size of 0 or above the model's offscreen buffer is
/// [`SimError::OutOfRange`]) and [`Renderer::render`].
pub fn render_rgb(
    sim: &Simulation,
    camera: &Camera,
    width: u32,
    height: u32,
) -> Result<RgbImage, SimError> {
    render_rgb_with(sim, camera, width, height, RenderProfile::Full)
}

/// [`render_rgb`] with a render profile.
///
/// # Errors
/// As [`render_rgb`].
pub fn render_rgb_with(
    sim: &Simulation,
    camera: &Camera,
    width: u32,
    height: u32,
    profile: RenderProfile,
) -> Result<RgbImage, SimError> {
    RENDERERS.with(|cell| {
        let mut kept = cell.borrow_mut();
        let fits = |r: &Renderer| {
            r.size() == (width, height) && Arc::ptr_eq(r.model(), sim.scene().model())
        };
        match kept.iter().position(fits) {
            // The most recently used goes last.
            Some(i) => {
                let r = kept.remove(i);
                kept.push(r);
            }
            None => {
                if kept.len() >= RENDERERS_PER_THREAD {
                    // Free the least recently used (and its GL context) before making another.
                    kept.remove(0);
                }
                kept.push(Renderer::new(sim.scene(), width, height)?);
                MADE.with(|m| m.set(m.get() + 1));
            }
        }
        let renderer = kept.last_mut().expect("just pushed or moved there");
        renderer.set_profile(profile);
        renderer.render(sim, camera)
    })
}
