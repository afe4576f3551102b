//! `imitgym demo`: the scene, one push of a box, and what happened, until the environment and
//! the paper's agent land.

use std::path::Path;

use anyhow::Context;
use imitgym_sim::render::{Camera, GifWriter, Renderer, save_png};
use imitgym_sim::{
    BOX_NAMES, Command, Hand, JointReference, REST_POSTURE, ReachPlanner, Recorder, Scene,
    Simulation,
};
use indicatif::{ProgressBar, ProgressStyle};

/// Frames per second of the GIF (one frame every 4 control steps).
const GIF_FPS: f64 = 25.0;
/// The paper's hand–object distance |C| (Section 3.1).
const C: f64 = 0.10;

/// Renders the scene, pushes box `target_box` with the closer hand and reports.
pub fn run(out: &Path, target_box: usize) -> anyhow::Result<()> {
    anyhow::ensure!(
        target_box < 3,
        "--target-box must be 0 (green), 1 (pink) or 2 (blue), not {target_box}"
    );
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let scene = Scene::builtin()?;
    let mut sim = Simulation::new(&scene);
    println!(
        "imitgym demo: the DB humanoid ({:.1} kg, 30 joints) at its table with three boxes",
        scene.robot_mass()
    );

    let mut renderer = Renderer::new(&scene, 640, 480)?;
    let overview = Camera::Named("overview".into());
    let still = out.join("scene.png");
    save_png(&renderer.render(&mut sim, &overview)?, &still)?;
    println!("  rendered {} (OSMesa, camera `overview`)", still.display());

    let b0 = sim.box_pose(target_box)?.pos;
    let dist = |h: Hand| {
        let s = sim.shoulder_position(h);
        ((s[0] - b0[0]).powi(2) + (s[1] - b0[1]).powi(2) + (s[2] - b0[2]).powi(2)).sqrt()
    };
    let hand = if dist(Hand::Right) <= dist(Hand::Left) {
        Hand::Right
    } else {
        Hand::Left
    };
    // Push forward (+x, the paper's d1): from above 10 cm behind the box, through the paper's
    // three points X_O - C, X_O, X_O + C, then lift.
    let points = [
        [b0[0] - C, b0[1], b0[2] + 0.10],
        [b0[0] - C, b0[1], b0[2]],
        b0,
        [b0[0] + C, b0[1], b0[2]],
        [b0[0] + C, b0[1], b0[2] + 0.10],
    ];
    let mut planner = ReachPlanner::new(&scene, hand, true)?;
    let traj = planner.plan(&REST_POSTURE, &points, 0.7)?;
    println!(
        "  planned a push of {} with the {hand:?} hand: 5 points, {:.1} s (QP IK, Clarabel)",
        BOX_NAMES[target_box],
        traj.duration()
    );

    let gif_path = out.join("push.gif");
    let mut gif = GifWriter::create(&gif_path, 320, 240, GIF_FPS)?;
    let mut small = Renderer::new(&scene, 320, 240)?;
    sim.start_recording(Recorder::new());
    let dt = sim.control_dt();
    let steps = ((traj.duration() + 0.6) / dt).ceil() as usize;
    let bar = ProgressBar::new(steps as u64).with_style(
        ProgressStyle::with_template("  simulating {bar:30} {pos}/{len} control steps")
            .expect("valid template"),
    );
    let mut first_contact = None;
    for k in 0..steps {
        let (q, qd, qdd) = traj.sample(k as f64 * dt);
        let outcome = sim.step(Command::Track(JointReference {
            q: &q,
            qd: Some(&qd),
            qdd: Some(&qdd),
        }))?;
        anyhow::ensure!(
            outcome.diverged.is_none(),
            "the physics diverged: {:?}",
            outcome.diverged
        );
        if first_contact.is_none() && sim.hand_box_contacts()[hand.index()][target_box] {
            first_contact = Some(sim.time());
        }
        if k % 4 == 0 {
            gif.push(&small.render(&mut sim, &overview)?)?;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let frames = gif.frames();
    gif.finish()?;
    let rec = sim.finish_recording().expect("recording was started");
    let b1 = sim.box_pose(target_box)?.pos;
    let moved = ((b1[0] - b0[0]).powi(2) + (b1[1] - b0[1]).powi(2)).sqrt();
    println!(
        "  simulated {:.2} s ({} physics steps of 2 ms, tracked at 100 Hz)",
        sim.time(),
        sim.steps()
    );
    match first_contact {
        Some(t) => println!(
            "  the {hand:?} hand first touched {} at t = {t:.2} s",
            BOX_NAMES[target_box]
        ),
        None => println!(
            "  the {hand:?} hand never touched {}",
            BOX_NAMES[target_box]
        ),
    }
    println!(
        "  {} moved {:.1} cm: ({:.3}, {:.3}) -> ({:.3}, {:.3}) m",
        BOX_NAMES[target_box],
        100.0 * moved,
        b0[0],
        b0[1],
        b1[0],
        b1[1]
    );
    for (b, name) in BOX_NAMES.iter().enumerate() {
        if b != target_box {
            let p0 = [rec.box_pos[[0, b, 0]], rec.box_pos[[0, b, 1]]];
            let p1 = sim.box_pose(b)?.pos;
            let d = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt();
            println!("  {name} moved {:.1} cm", 100.0 * d);
        }
    }
    println!(
        "  recorded {} box samples at 60 Hz and {} joint/hand samples at 100 Hz",
        rec.box_time.len(),
        rec.joint_time.len()
    );
    println!("  wrote {} ({frames} frames)", gif_path.display());
    Ok(())
}
