//! One [`Renderer`] per thread, for callers that cannot hold one (a `Renderer` is not `Send`;
//! an environment that must be `Send + Sync` renders through [`render_rgb`]).

use std::cell::RefCell;
use std::sync::Arc;

use image::RgbImage;

use super::{Camera, RenderProfile, Renderer};
use crate::{SimError, Simulation};

thread_local! {
    /// This thread's renderer, made on first use and dropped (GL context and all) with the
    /// thread.
    static RENDERER: RefCell<Option<Renderer>> = const { RefCell::new(None) };
}

/// Renders `sim` from `camera` as a `width` × `height` RGB image (rows top to bottom) with this
/// thread's renderer.
///
/// The renderer is kept between calls and reused while the simulation's model (the same
/// `Arc<MjModel>`, i.e. a clone of the same [`Scene`](crate::Scene)) and the frame size stay
/// the same; otherwise it is rebuilt, which costs a GL context and MuJoCo's shader and texture
/// set-up. So alternating sizes or scenes on one thread is slow; hold a [`Renderer`] for that.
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
    RENDERER.with(|slot| {
        let mut slot = slot.borrow_mut();
        let fits = |r: &Renderer| {
            r.size() == (width, height) && Arc::ptr_eq(r.model(), sim.scene().model())
        };
        let renderer = match slot.take() {
            Some(r) if fits(&r) => slot.insert(r),
            old => {
                // Free the old renderer (and its GL context) before making the new one.
                drop(old);
                slot.insert(Renderer::new(sim.scene(), width, height)?)
            }
        };
        renderer.set_profile(profile);
        renderer.render(sim, camera)
    })
}
