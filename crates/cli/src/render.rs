//! `imitgym render`: one PNG of the scene.

use std::path::Path;

use imitgym_sim::render::{Camera, Renderer, save_png};
use imitgym_sim::{Scene, Simulation};

/// Renders the scene at rest from `camera` into `out`.
pub fn run(
    camera: &str,
    width: u32,
    height: u32,
    out: &Path,
    scene: Option<&Path>,
) -> anyhow::Result<()> {
    let scene = match scene {
        Some(path) => Scene::from_file(path).map_err(|e| crate::in_file(path, e))?,
        None => Scene::builtin()?,
    };
    let sim = Simulation::new(&scene);
    let mut renderer = Renderer::new(&scene, width, height)?;
    let img = renderer.render(&sim, &Camera::Named(camera.to_string()))?;
    save_png(&img, out)?;
    println!(
        "wrote {} ({width}x{height}, camera {camera})",
        out.display()
    );
    Ok(())
}
