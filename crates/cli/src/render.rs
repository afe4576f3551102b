//! `imitgym render`: one PNG of the scene.

use std::path::Path;

use imitgym_sim::render::{Camera, RenderProfile, Renderer, save_png};
use imitgym_sim::{Scene, Simulation};

/// A render profile on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Profile {
    /// Shadows, reflections, the skybox: the scene as modelled.
    Full,
    /// No shadows and no reflections.
    Rollout,
}

impl From<Profile> for RenderProfile {
    fn from(p: Profile) -> Self {
        match p {
            Profile::Full => RenderProfile::Full,
            Profile::Rollout => RenderProfile::Rollout,
        }
    }
}

/// Renders the scene at rest from `camera` into `out`.
pub fn run(
    camera: &str,
    width: u32,
    height: u32,
    out: &Path,
    scene: Option<&Path>,
    profile: RenderProfile,
) -> anyhow::Result<()> {
    let scene = match scene {
        Some(path) => Scene::from_file(path).map_err(|e| crate::in_file(path, e))?,
        None => Scene::builtin()?,
    };
    let sim = Simulation::new(&scene);
    let mut renderer = Renderer::new(&scene, width, height)?.with_profile(profile);
    let img = renderer.render(&sim, &Camera::Named(camera.to_string()))?;
    save_png(&img, out)?;
    println!(
        "wrote {} ({width}x{height}, camera {camera})",
        out.display()
    );
    Ok(())
}
