//! Headless OSMesa rendering shows the robot, the table and the three coloured boxes.
#![cfg(feature = "render")]

use image::RgbImage;
use imitgym_sim::render::{Camera, GifWriter, Renderer, render_rgb, save_png};
use imitgym_sim::{Scene, SimError, Simulation};

/// Pixels whose colour is closest to `target` among the scene's distinctive colours, and
/// clearly saturated (shading changes brightness, not hue).
fn count(img: &RgbImage, is: impl Fn(f32, f32, f32) -> bool) -> usize {
    img.pixels()
        .filter(|p| {
            let [r, g, b] = p.0.map(|c| c as f32 / 255.0);
            is(r, g, b)
        })
        .count()
}

fn green(r: f32, g: f32, b: f32) -> bool {
    g > 0.35 && g > 1.8 * r && g > 1.8 * b
}
fn pink(r: f32, g: f32, b: f32) -> bool {
    r > 0.5 && b > 0.3 && r > 1.4 * g && b > 1.2 * g && r > b
}
fn blue(r: f32, g: f32, b: f32) -> bool {
    b > 0.4 && b > 2.0 * r && b > 1.5 * g
}
/// The table's wood.
fn brown(r: f32, g: f32, b: f32) -> bool {
    r > 0.2 && r > 1.2 * g && g > 1.15 * b && r < 0.9
}
/// The robot's light grey.
fn grey(r: f32, g: f32, b: f32) -> bool {
    r > 0.45 && (r - g).abs() < 0.05 && (g - b).abs() < 0.08 && b >= r - 0.02
}

#[test]
fn overview_shows_robot_table_and_three_box_colours() -> Result<(), SimError> {
    let scene = Scene::builtin()?;
    let sim = Simulation::new(&scene);
    let mut renderer = Renderer::new(&scene, 640, 480)?;
    let img = renderer.render(&sim, &Camera::Named("overview".into()))?;
    assert_eq!(img.dimensions(), (640, 480));
    let (g, p, b) = (count(&img, green), count(&img, pink), count(&img, blue));
    let (wood, robot) = (count(&img, brown), count(&img, grey));
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("overview.png");
    save_png(&img, &out)?;
    eprintln!(
        "green {g} pink {p} blue {b} wood {wood} robot {robot}; image at {}",
        out.display()
    );
    // Each 7 cm box covers a few hundred pixels at this distance; the table and robot many more.
    for (name, n) in [("green", g), ("pink", p), ("blue", b)] {
        assert!(n > 150, "{name} box: {n} pixels");
    }
    assert!(wood > 5_000, "table: {wood} pixels");
    assert!(robot > 5_000, "robot: {robot} pixels");
    Ok(())
}

#[test]
fn identical_state_renders_identical_pixels_and_a_moved_box_does_not() -> Result<(), SimError> {
    let scene = Scene::builtin()?;
    let a = Simulation::new(&scene);
    let mut b = Simulation::new(&scene);
    let mut renderer = Renderer::new(&scene, 320, 240)?;
    let cam = Camera::Named("top".into());
    let ia = renderer.render(&a, &cam)?;
    let ib = renderer.render(&b, &cam)?;
    assert!(ia == ib, "same state, different pixels");
    let mut pose = b.box_pose(0)?;
    pose.pos[1] -= 0.1;
    b.set_box_pose(0, &pose)?;
    let ic = renderer.render(&b, &cam)?;
    assert!(ia != ic);
    Ok(())
}

/// A renderer draws into an off-screen buffer of its frame's size, not MuJoCo's default of the
/// model's `offwidth` × `offheight`: the same pixels, colour and depth, in both profiles and at
/// several sizes, for a moved arm and box.
#[test]
fn a_frame_sized_buffer_draws_the_pixels_of_the_models_buffer() -> Result<(), SimError> {
    use imitgym_sim::render::RenderProfile;
    let scene = Scene::builtin()?;
    let mut sim = Simulation::new(&scene);
    let mut q = sim.joint_positions();
    q[3] = 0.6;
    q[13] = -0.4;
    sim.set_joint_positions(&q)?;
    let mut pose = sim.box_pose(1)?;
    pose.pos[0] += 0.05;
    sim.set_box_pose(1, &pose)?;
    for (w, h, camera) in [
        (640, 480, "overview"),
        (160, 120, "top"),
        (333, 101, "r_eye"),
    ] {
        let cam = Camera::Named(camera.into());
        let mut ours = Renderer::new(&scene, w, h)?;
        let mut theirs = Renderer::with_model_sized_buffer(&scene, w, h)?;
        for profile in [RenderProfile::Full, RenderProfile::Rollout] {
            ours.set_profile(profile);
            theirs.set_profile(profile);
            let (a, b) = (ours.render(&sim, &cam)?, theirs.render(&sim, &cam)?);
            assert!(a == b, "{w}x{h} {camera} {profile:?}: the pixels differ");
        }
        let (a, b) = (
            ours.render_depth(&sim, &cam)?,
            theirs.render_depth(&sim, &cam)?,
        );
        assert!(
            a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "{w}x{h} {camera}: the depth differs"
        );
    }
    Ok(())
}

#[test]
fn depth_free_camera_eye_cameras_and_gif() -> Result<(), SimError> {
    let scene = Scene::builtin()?;
    let sim = Simulation::new(&scene);
    let mut renderer = Renderer::new(&scene, 160, 120)?;
    let free = Camera::Free {
        lookat: [0.4, 0.0, 0.95],
        distance: 1.5,
        azimuth: 180.0,
        elevation: -30.0,
    };
    let depth = renderer.render_depth(&sim, &free)?;
    assert_eq!(depth.dim(), (120, 160));
    let centre = depth[[60, 80]];
    // The table is 1.5 m from the camera along the view axis, give or take the box in front.
    assert!((1.2..1.6).contains(&centre), "depth at centre {centre} m");
    let eye = renderer.render(&sim, &Camera::Named("r_eye".into()))?;
    // Looking down at the table, the right eye sees wood.
    assert!(count(&eye, brown) > 1000, "the eye camera sees the table");
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("rollout.gif");
    let mut gif = GifWriter::create(&path, 160, 120, 25.0)?;
    for _ in 0..3 {
        gif.push(&renderer.render(&sim, &free)?)?;
    }
    assert!(gif.push(&RgbImage::new(10, 10)).is_err());
    gif.finish()?;
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    // A GIF of no frames is refused, and leaves neither a file nor a temporary one.
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty.gif");
    assert!(matches!(
        GifWriter::create(&empty, 16, 16, 25.0)?.finish(),
        Err(SimError::Write { .. })
    ));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    Ok(())
}

#[test]
fn bad_render_requests_are_typed_errors() {
    let scene = Scene::builtin().unwrap();
    let sim = Simulation::new(&scene);
    assert!(matches!(
        Renderer::new(&scene, 5000, 100),
        Err(SimError::OutOfRange { .. })
    ));
    assert!(matches!(
        Renderer::new(&scene, 0, 100),
        Err(SimError::OutOfRange { .. })
    ));
    let mut r = Renderer::new(&scene, 64, 48).unwrap();
    match r.render(&sim, &Camera::Named("nope".into())) {
        Err(e @ SimError::UnknownCamera { .. }) => {
            // The error lists the cameras there are.
            let text = e.to_string();
            assert!(
                text.contains("`nope`") && text.contains("overview, top"),
                "{text}"
            );
        }
        other => panic!("{other:?}"),
    }
    let bad = Camera::Free {
        lookat: [f64::NAN, 0.0, 0.0],
        distance: 1.0,
        azimuth: 0.0,
        elevation: 0.0,
    };
    assert!(matches!(
        r.render(&sim, &bad),
        Err(SimError::NonFinite { .. })
    ));
}

#[test]
fn a_renderer_draws_any_load_of_its_model_and_refuses_another_model() -> Result<(), SimError> {
    let mjcf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../mjcf");
    let builtin = Scene::builtin()?;
    let mut renderer = Renderer::new(&builtin, 64, 48)?;
    let cam = Camera::Named("overview".into());
    // The same MJCF loaded again: another model, structurally the same, drawn the same.
    let same = Simulation::new(&Scene::from_file(mjcf.join("scene.xml"))?);
    let reference = renderer.render(&Simulation::new(&builtin), &cam)?;
    assert!(renderer.render(&same, &cam)? == reference);
    // One more geom: a different model.
    let dir = tempfile::tempdir().unwrap();
    let xml = std::fs::read_to_string(mjcf.join("scene.xml"))
        .unwrap()
        .replacen(
            "<worldbody>",
            r#"<worldbody><geom name="extra" type="sphere" size="0.05" pos="0 0 3"/>"#,
            1,
        );
    std::fs::write(dir.path().join("scene.xml"), xml).unwrap();
    std::fs::copy(
        mjcf.join("db_humanoid.xml"),
        dir.path().join("db_humanoid.xml"),
    )
    .unwrap();
    let other = Simulation::new(&Scene::from_file(dir.path().join("scene.xml"))?);
    assert!(matches!(
        renderer.render(&other, &cam),
        Err(SimError::ModelMismatch { .. })
    ));
    Ok(())
}

/// A renderer frees its MuJoCo context with its own GL context current (mujoco-rs' contract:
/// MuJoCo deletes GL objects by name in whichever context is current), so dropping renderers in
/// any order leaves the others on the thread drawing as before.
#[test]
fn renderers_dropped_in_any_order_leave_the_others_on_the_thread_drawing() -> Result<(), SimError> {
    let scene = Scene::builtin()?;
    let sim = Simulation::new(&scene);
    let cam = Camera::Named("overview".into());
    let first = Renderer::new(&scene, 96, 72)?;
    let mut second = Renderer::new(&scene, 96, 72)?;
    let before = second.render(&sim, &cam)?;
    // `second`'s context is current now.
    drop(first);
    let after = second.render(&sim, &cam)?;
    assert!(before == after, "the other renderer's frame changed");
    for _ in 0..3 {
        let mut r = Renderer::new(&scene, 32, 24)?;
        r.render(&sim, &cam)?;
    }
    assert!(second.render(&sim, &cam)? == before);
    Ok(())
}

#[test]
fn render_rgb_repeats_frames_and_follows_size_scene_state_and_thread() -> Result<(), SimError> {
    let scene = Scene::builtin()?;
    let mut sim = Simulation::new(&scene);
    let cam = Camera::Named("overview".into());
    let a = render_rgb(&sim, &cam, 160, 120)?;
    let b = render_rgb(&sim, &cam, 160, 120)?;
    assert_eq!(a.dimensions(), (160, 120));
    assert!(a == b, "two calls on the same state gave different frames");
    // The same frame as a renderer of its own.
    assert!(Renderer::new(&scene, 160, 120)?.render(&sim, &cam)? == a);
    let small = render_rgb(&sim, &cam, 80, 60)?;
    assert_eq!(small.dimensions(), (80, 60));
    assert!(count(&small, grey) > 100, "the robot at 80x60");
    // Another scene (another model): rebuilt, same picture.
    let again = Simulation::new(&Scene::builtin()?);
    assert!(render_rgb(&again, &cam, 160, 120)? == a);
    // The state is read at every call.
    let mut pose = sim.box_pose(0)?;
    pose.pos[1] -= 0.1;
    sim.set_box_pose(0, &pose)?;
    assert!(render_rgb(&sim, &cam, 160, 120)? != a);
    // On another thread: a renderer of its own, the same frame.
    let sim = Simulation::new(&scene);
    let other = std::thread::scope(|s| s.spawn(|| render_rgb(&sim, &cam, 160, 120)).join())
        .expect("render thread")?;
    assert!(other == a);
    Ok(())
}

/// Envs of their own scenes rendered in turn on one thread (a synchronous vector env): each
/// keeps its renderer while at most `RENDERERS_PER_THREAD` (scene, size) pairs are in use; one
/// more in turn makes a renderer a frame. On a thread of its own, so that no other test's
/// renderers count.
#[test]
fn renderers_are_kept_per_scene_and_size() -> Result<(), SimError> {
    use imitgym_sim::render::{RENDERERS_PER_THREAD, renderers_made_on_this_thread};
    std::thread::spawn(|| -> Result<(), SimError> {
        let cam = Camera::Named("overview".into());
        let sims: Vec<Simulation> = (0..RENDERERS_PER_THREAD + 1)
            .map(|_| Scene::builtin().map(|s| Simulation::new(&s)))
            .collect::<Result<_, _>>()?;
        let kept = &sims[..RENDERERS_PER_THREAD];
        let first: Vec<RgbImage> = kept
            .iter()
            .map(|s| render_rgb(s, &cam, 64, 48))
            .collect::<Result<_, _>>()?;
        assert_eq!(renderers_made_on_this_thread(), RENDERERS_PER_THREAD as u64);
        for _ in 0..3 {
            for (s, f) in kept.iter().zip(&first) {
                assert!(render_rgb(s, &cam, 64, 48)? == *f);
            }
        }
        assert_eq!(renderers_made_on_this_thread(), RENDERERS_PER_THREAD as u64);
        // One more scene in turn: the least recently used goes, and is made again when used;
        // once every scene has been seen, each frame makes one.
        let before = renderers_made_on_this_thread();
        for s in &sims {
            render_rgb(s, &cam, 64, 48)?;
        }
        assert_eq!(renderers_made_on_this_thread(), before + 1);
        for s in &sims {
            render_rgb(s, &cam, 64, 48)?;
        }
        assert_eq!(
            renderers_made_on_this_thread(),
            before + 1 + sims.len() as u64
        );
        // Another size of a kept scene is another renderer too.
        render_rgb(&sims[RENDERERS_PER_THREAD], &cam, 64, 48)?;
        let made = renderers_made_on_this_thread();
        render_rgb(&sims[RENDERERS_PER_THREAD], &cam, 80, 60)?;
        assert_eq!(renderers_made_on_this_thread(), made + 1);
        Ok(())
    })
    .join()
    .expect("render thread")
}

#[test]
fn render_rgb_rejects_an_empty_or_oversized_frame() -> Result<(), SimError> {
    let scene = Scene::builtin()?;
    let sim = Simulation::new(&scene);
    let cam = Camera::Named("overview".into());
    let (max_w, max_h) = scene.max_frame_size();
    for (w, h) in [(0, 48), (64, 0), (max_w + 1, 48), (64, max_h + 1)] {
        assert!(
            matches!(
                render_rgb(&sim, &cam, w, h),
                Err(SimError::OutOfRange {
                    what: "frame size",
                    ..
                })
            ),
            "{w}x{h}"
        );
    }
    // A failed call leaves the thread able to render.
    assert_eq!(render_rgb(&sim, &cam, 64, 48)?.dimensions(), (64, 48));
    assert!(matches!(
        render_rgb(&sim, &Camera::Named("nope".into()), 64, 48),
        Err(SimError::UnknownCamera { .. })
    ));
    Ok(())
}

/// Mean absolute difference per channel between two frames of the same size.
fn mean_abs_difference(a: &RgbImage, b: &RgbImage) -> f64 {
    let total: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(&x, &y)| u64::from(x.abs_diff(y)))
        .sum();
    total as f64 / a.as_raw().len() as f64
}

/// Frames of a moving rollout written in both encodings decode (composited as a viewer shows
/// them) to the frames pushed, up to the palette's quantisation; the differenced GIF is the
/// smaller. The rollout profile renders the same scene without shadows and reflections.
#[test]
fn gif_encodings_decode_to_the_frames_and_the_rollout_profile_drops_shadows() -> Result<(), SimError>
{
    use image::AnimationDecoder;
    use imitgym_sim::render::{GifEncoding, RenderProfile};
    use imitgym_sim::{Command, REST_POSTURE};
    let scene = Scene::builtin()?;
    let mut sim = Simulation::new(&scene);
    let mut renderer = Renderer::new(&scene, 160, 120)?;
    let camera = Camera::Named("overview".into());
    let elbow = scene.layout().joint_index("R_EB").unwrap();
    let mut frames = Vec::new();
    let mut q = REST_POSTURE;
    for k in 0..120 {
        q[elbow] = REST_POSTURE[elbow] + 0.8 * (k as f64 * 0.05).sin();
        sim.step(Command::hold(&q))?;
        if k % 6 == 5 {
            frames.push(renderer.render(&sim, &camera)?);
        }
    }
    // The arm moved: the frames differ.
    assert!(mean_abs_difference(&frames[0], &frames[10]) > 0.05);
    let dir = tempfile::tempdir().unwrap();
    let mut sizes = Vec::new();
    for encoding in [GifEncoding::PerFrame, GifEncoding::Differenced] {
        let path = dir.path().join(format!("{encoding:?}.gif"));
        let mut gif = GifWriter::with_encoding(&path, 160, 120, 25.0, encoding)?;
        for f in &frames {
            gif.push(f)?;
        }
        gif.finish()?;
        sizes.push(std::fs::metadata(&path).unwrap().len());
        let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
        let decoded = image::codecs::gif::GifDecoder::new(file)
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        assert_eq!(decoded.len(), frames.len(), "{encoding:?}");
        for (k, (d, f)) in decoded.iter().zip(&frames).enumerate() {
            let rgb = image::DynamicImage::ImageRgba8(d.buffer().clone()).to_rgb8();
            let e = mean_abs_difference(&rgb, f);
            assert!(
                e < 4.0,
                "{encoding:?} frame {k}: mean error {e:.2} per channel"
            );
        }
    }
    assert!(sizes[1] * 2 < sizes[0], "sizes {sizes:?}");

    let sim = Simulation::new(&scene);
    let full = renderer.render(&sim, &camera)?;
    renderer.set_profile(RenderProfile::Rollout);
    assert_eq!(renderer.profile(), RenderProfile::Rollout);
    let flat = renderer.render(&sim, &camera)?;
    renderer.set_profile(RenderProfile::Full);
    let again = renderer.render(&sim, &camera)?;
    // Switching back gives the full picture again; the rollout one differs (the shadows under
    // the boxes and the robot, the floor's reflection), yet shows the same table.
    assert_eq!(full, again);
    assert!(mean_abs_difference(&full, &flat) > 0.5);
    assert!(count(&flat, brown) * 10 > count(&full, brown) * 8);
    assert!(matches!(
        RenderProfile::from_name("fast"),
        Err(SimError::OutOfRange { .. })
    ));
    Ok(())
}
