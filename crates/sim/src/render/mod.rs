//! Headless rendering of a [`Simulation`] with MuJoCo's OpenGL renderer on OSMesa.

mod gif_writer;
mod osmesa;
mod per_thread;

use std::mem::ManuallyDrop;
use std::path::Path;
use std::sync::Arc;

use image::RgbImage;
use mujoco_rs::prelude::*;
use ndarray::Array2;

pub use gif_writer::{GifEncoding, GifWriter};
pub use per_thread::{
    RENDERERS_PER_THREAD, render_rgb, render_rgb_with, renderers_made_on_this_thread,
};

use crate::{Scene, SimError, Simulation};

/// Maximum number of geoms in a rendered scene: the imitgym scene has about 60; the margin is
/// for imported robots and decorations.
const MAX_GEOMS: usize = 2000;

/// Which OpenGL back end to use, from `IMITGYM_GL` (`osmesa`, the default, or `egl`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlBackend {
    /// Mesa's software rasteriser, no display and no GPU needed.
    OsMesa,
    /// EGL on a GPU.
    Egl,
}

impl GlBackend {
    /// Reads `IMITGYM_GL`; unset means OSMesa.
    pub fn from_env() -> Result<Self, SimError> {
        match std::env::var("IMITGYM_GL").as_deref() {
            Err(_) | Ok("") | Ok("osmesa") => Ok(GlBackend::OsMesa),
            Ok("egl") => Ok(GlBackend::Egl),
            Ok(other) => Err(SimError::OutOfRange {
                what: "IMITGYM_GL",
                value: other.to_string(),
                allowed: "`osmesa` or `egl`".into(),
            }),
        }
    }
}

/// Checks that the back end `IMITGYM_GL` selects is one this build renders with, so that a
/// command can refuse before any work rather than after it.
pub fn check_backend() -> Result<(), SimError> {
    match GlBackend::from_env()? {
        GlBackend::OsMesa => Ok(()),
        GlBackend::Egl => Err(SimError::Render {
            backend: "egl",
            reason: "this build of imitgym has no EGL back end; unset IMITGYM_GL to use OSMesa"
                .into(),
        }),
    }
}

/// A camera to render from.
#[derive(Debug, Clone, PartialEq)]
pub enum Camera {
    /// A camera of the model, by name (`overview`, `top`, `r_eye`, `l_eye` in the imitgym scene).
    Named(String),
    /// A free camera looking at `lookat` from `distance` m, `azimuth` and `elevation` degrees.
    Free {
        /// Point looked at (m).
        lookat: [f64; 3],
        /// Distance from it (m).
        distance: f64,
        /// Azimuth (degrees).
        azimuth: f64,
        /// Elevation (degrees, negative looks down).
        elevation: f64,
    },
}

/// The size of a renderer's off-screen buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OffscreenBuffer {
    /// The frame's size.
    Frame,
    /// The model's `offwidth` × `offheight`, MuJoCo's default.
    #[cfg_attr(not(feature = "testing"), allow(dead_code))]
    Model,
}

/// How much of MuJoCo's lighting a frame gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RenderProfile {
    /// The scene as modelled: shadows, the floor's reflection, the skybox (the stills and
    /// the figures).
    #[default]
    Full,
    /// Rollouts: shadows and reflections off, everything else as modelled. No shadow-map
    /// pass and no mirrored second pass of the scene per frame, so frames render faster (the
    /// figure is `imitgym bench step`'s `render.rollout_profile_fps`); the robot, the table
    /// and the boxes look the same, flatter.
    Rollout,
}

impl RenderProfile {
    /// The profile called `name` (`full`, `rollout`).
    pub fn from_name(name: &str) -> Result<Self, SimError> {
        match name {
            "full" => Ok(RenderProfile::Full),
            "rollout" => Ok(RenderProfile::Rollout),
            other => Err(SimError::OutOfRange {
                what: "render profile",
                value: other.to_string(),
                allowed: "`full` or `rollout`".into(),
            }),
        }
    }
}

/// An off-screen renderer. It owns an OpenGL context, which is current on the thread that
/// created it: a `Renderer` is not `Send`, so make one per thread (or use [`render_rgb`], which
/// keeps one per thread).
///
/// It draws from a `&Simulation`: each frame copies the simulation's state into the
/// renderer's own `MjData` (`mjv_copyData`) and builds the MuJoCo scene from that copy.
#[derive(Debug)]
pub struct Renderer {
    /// Freed in `Drop`, with the GL context made current first (MuJoCo's `mjr_freeContext`
    /// deletes GL objects); `gl` itself drops after it.
    mjr: ManuallyDrop<MjrContext>,
    mjv: MjvScene,
    /// The renderer's copy of the simulation's data, which `mjv_updateScene` may write to.
    data: MjData<Arc<MjModel>>,
    model: Arc<MjModel>,
    option: MjvOption,
    perturb: MjvPerturb,
    width: u32,
    height: u32,
    rgb: Vec<u8>,
    depth: Vec<f32>,
    gl: osmesa::OsMesaContext,
    model_extent: f64,
    znear: f64,
    zfar: f64,
    profile: RenderProfile,
}

impl Renderer {
    /// A renderer of `width` × `height` pixels for `scene`, on the back end `IMITGYM_GL` selects.
    pub fn new(scene: &Scene, width: u32, height: u32) -> Result<Self, SimError> {
        Self::for_model(Arc::clone(scene.model()), width, height)
    }

    /// A renderer for any compiled model (an imitator's world, which has no DB layout).
    pub(crate) fn for_model(
        model: Arc<MjModel>,
        width: u32,
        height: u32,
    ) -> Result<Self, SimError> {
        Self::with_buffer(model, width, height, OffscreenBuffer::Frame)
    }

    /// [`Renderer::new`] drawing into an off-screen buffer of the model's
    /// `<visual><global offwidth offheight>` (1920 × 1080 in the imitgym scene), as MuJoCo's
    /// own renderers do, instead of one of the frame's size: the same pixels, slower
    /// (`tests/render.rs` compares the two). Not API.
    #[cfg(feature = "testing")]
    pub fn with_model_sized_buffer(
        scene: &Scene,
        width: u32,
        height: u32,
    ) -> Result<Self, SimError> {
        Self::with_buffer(
            Arc::clone(scene.model()),
            width,
            height,
            OffscreenBuffer::Model,
        )
    }

    fn with_buffer(
        model: Arc<MjModel>,
        width: u32,
        height: u32,
        buffer: OffscreenBuffer,
    ) -> Result<Self, SimError> {
        crate::init();
        let g = &model.vis().global;
        let (max_w, max_h) = (g.offwidth as u32, g.offheight as u32);
        if width == 0 || height == 0 || width > max_w || height > max_h {
            return Err(SimError::OutOfRange {
                what: "frame size",
                value: format!("{width}x{height}"),
                allowed: format!(
                    "1x1 to {max_w}x{max_h} (the model's <visual><global offwidth offheight>)"
                ),
            });
        }
        check_backend()?;
        let gl = osmesa::OsMesaContext::new(width, height)?;
        let model = &model;
        // SAFETY: the OSMesa context was just made current on this thread; `Drop` makes it
        // current again before freeing `mjr` and only then destroys it; the renderer never
        // leaves this thread (it is not Send).
        let mut mjr = unsafe { MjrContext::new(model) };
        mjr.offscreen();
        if buffer == OffscreenBuffer::Frame {
            // MuJoCo makes the off-screen buffers (multisampled colour, depth and stencil, and
            // the ones it resolves into) of the model's offwidth × offheight, and its
            // reflection pass clears the stencil of the whole buffer every frame (that
            // `glClear` has no scissor): for a 640 × 480 frame in the scene's 1920 × 1080,
            // seven times the samples drawn. A buffer of the frame's own size draws the same
            // pixels (the viewport is the whole frame either way) in less of llvmpipe's time.
            mjr.resize_offscreen(width, height);
        }
        let map = &model.vis().map;
        let extent = model.stat().extent;
        Ok(Renderer {
            mjv: MjvScene::new(model, MAX_GEOMS),
            mjr: ManuallyDrop::new(mjr),
            data: MjData::new(Arc::clone(model)),
            model: Arc::clone(model),
            option: MjvOption::default(),
            perturb: MjvPerturb::default(),
            width,
            height,
            rgb: vec![0; (width * height * 3) as usize],
            depth: vec![0.0; (width * height) as usize],
            gl,
            model_extent: extent,
            znear: f64::from(map.znear) * extent,
            zfar: f64::from(map.zfar) * extent,
            profile: RenderProfile::Full,
        })
    }

    /// This renderer drawing with `profile`.
    pub fn with_profile(mut self, profile: RenderProfile) -> Self {
        self.set_profile(profile);
        self
    }

    /// Draws the next frames with `profile`.
    pub fn set_profile(&mut self, profile: RenderProfile) {
        let on = u8::from(profile == RenderProfile::Full);
        let flags = self.mjv.flags_mut();
        flags[MjtRndFlag::mjRND_SHADOW as usize] = on;
        flags[MjtRndFlag::mjRND_REFLECTION as usize] = on;
        self.profile = profile;
    }

    /// The profile frames are drawn with.
    pub fn profile(&self) -> RenderProfile {
        self.profile
    }

    /// Frame size (width, height).
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The model this renderer was made for.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }

    fn draw(
        &mut self,
        source: &MjData<Arc<MjModel>>,
        camera: &Camera,
    ) -> Result<MjrRectangle, SimError> {
        let mut cam = match camera {
            Camera::Named(name) => {
                MjvCamera::new_fixed(crate::scene::camera_id(&self.model, name)?)
            }
            Camera::Free {
                lookat,
                distance,
                azimuth,
                elevation,
            } => {
                crate::error::check_finite("camera lookat", lookat)?;
                crate::error::check_finite(
                    "camera distance/azimuth/elevation",
                    &[*distance, *azimuth, *elevation],
                )?;
                let mut c = MjvCamera::new_free(&self.model);
                c.lookat = *lookat;
                c.distance = *distance;
                c.azimuth = *azimuth;
                c.elevation = *elevation;
                c
            }
        };
        // The whole state the scene is built from, positions as the simulation last computed
        // them (so a frame shows exactly what drawing the simulation's own data showed).
        source
            .copy_visual_to(&mut self.data)
            .map_err(|e| SimError::ModelMismatch {
                what: "the renderer's scene",
                reason: e.to_string(),
            })?;
        self.gl.make_current()?;
        self.mjr.offscreen();
        self.mjv
            .update(&mut self.data, &self.option, &self.perturb, &mut cam);
        let viewport = MjrRectangle::new(0, 0, self.width as i32, self.height as i32);
        self.mjv.render(&viewport, &self.mjr);
        Ok(viewport)
    }

    /// Renders `sim` as it is now, from `camera`, as an RGB image (rows top to bottom).
    ///
    /// `sim` may be any simulation of this renderer's model or of a structurally identical one
    /// (the same MJCF loaded again); named cameras are looked up in the renderer's scene.
    ///
    /// # Errors
    /// [`SimError::UnknownCamera`] for an unknown camera, [`SimError::NonFinite`] for a free
    /// camera with NaN or infinite parameters, [`SimError::ModelMismatch`] for a simulation of
    /// another model, [`SimError::Render`] if OpenGL fails.
    pub fn render(&mut self, sim: &Simulation, camera: &Camera) -> Result<RgbImage, SimError> {
        self.render_data(sim.data(), camera)
    }

    /// [`Renderer::render`] of any data of this renderer's model.
    pub(crate) fn render_data(
        &mut self,
        data: &MjData<Arc<MjModel>>,
        camera: &Camera,
    ) -> Result<RgbImage, SimError> {
        let viewport = self.draw(data, camera)?;
        self.mjr
            .read_pixels(Some(&mut self.rgb), None, &viewport)
            .map_err(|e| SimError::Render {
                backend: "osmesa",
                reason: e.to_string(),
            })?;
        let (w, h) = (self.width as usize, self.height as usize);
        let mut img = RgbImage::new(self.width, self.height);
        // OpenGL rows come bottom-up.
        for (row, out) in img.chunks_exact_mut(w * 3).enumerate() {
            let src = (h - 1 - row) * w * 3;
            out.copy_from_slice(&self.rgb[src..src + w * 3]);
        }
        Ok(img)
    }

    /// Renders `sim` as a depth image in metres from the camera plane, shape (height, width),
    /// rows top to bottom. Errors as [`Renderer::render`].
    pub fn render_depth(
        &mut self,
        sim: &Simulation,
        camera: &Camera,
    ) -> Result<Array2<f32>, SimError> {
        let viewport = self.draw(sim.data(), camera)?;
        self.mjr
            .read_pixels(None, Some(&mut self.depth), &viewport)
            .map_err(|e| SimError::Render {
                backend: "osmesa",
                reason: e.to_string(),
            })?;
        let (w, h) = (self.width as usize, self.height as usize);
        let (near, far) = (self.znear, self.zfar);
        Ok(Array2::from_shape_fn((h, w), |(r, c)| {
            // OpenGL's depth buffer holds 1/z-like values in [0, 1]; invert the projection.
            let d = f64::from(self.depth[(h - 1 - r) * w + c]);
            (near / (1.0 - d * (1.0 - near / far))) as f32
        }))
    }

    /// The scene's extent (m), for framing free cameras.
    pub fn model_extent(&self) -> f64 {
        self.model_extent
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // mujoco-rs' contract for `MjrContext`: its GL context is current when it is freed.
        // Making it current cannot fail for a live context with its own buffer; if it ever
        // did, leaking the MuJoCo context is safe and freeing it without one is not.
        if self.gl.make_current().is_ok() {
            // SAFETY: `mjr` is dropped exactly once, here, and never used afterwards; the GL
            // context it was made on is current on this thread (the renderer is not Send) and
            // is destroyed only after this, when the `gl` field drops.
            unsafe { ManuallyDrop::drop(&mut self.mjr) };
        }
    }
}

/// Writes `img` as a PNG at `path`, through a temporary file and a rename, so that an
/// interrupted write never leaves a broken image.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<(), SimError> {
    use std::io::Write;
    let err = |e: &dyn std::fmt::Display| SimError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let mut file = crate::AtomicFile::create(path).map_err(|e| err(&e))?;
    {
        let mut w = std::io::BufWriter::new(file.file());
        img.write_to(&mut w, image::ImageFormat::Png)
            .map_err(|e| err(&e))?;
        w.flush().map_err(|e| err(&e))?;
    }
    file.commit().map(|_| ()).map_err(|e| err(&e))
}
