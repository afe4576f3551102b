//! `imitgym demo`: one imitation trial of the paper, end to end: five demonstrations of a
//! hidden strategy and their events, the paper's agent's observation process (probabilities
//! and the strategy it discovered, in words), its reproduction filmed and scored, pictures of
//! a demonstration and of the reproduction side by side, and the reference imitators'
//! scores beside it.

use std::path::Path;

use anyhow::Context;
use imitgym_agents::{AgentContext, AnyAgent, reference_agent, run_episode};
use imitgym_env::events::hand_name;
use imitgym_env::{Env, EnvConfig, EventCounts, ImitatorSetting, ResetOptions, StrategyKind};
use imitgym_sim::render::{Camera, GifWriter, RenderProfile, Renderer, save_png};
use imitgym_sim::{BOX_NAMES, BoxPose, N_BOXES, Recording, Simulation};
use indicatif::{ProgressBar, ProgressStyle};

/// Frames per second of the GIF (one frame every 4 control steps).
const GIF_FPS: f64 = 25.0;
/// Most frames of the reproduction's GIF: 30 s at [`GIF_FPS`]. The paper's tasks (7–18 s, a
/// frame every 4 control steps: 175–450 frames) fit in real time; a longer task file's
/// reproduction plays faster (every k-th step), so that rendering and the file stay bounded
/// (a 600 s horizon would otherwise render 15 000 frames).
const MAX_GIF_FRAMES: usize = 750;

/// Control steps between two frames of the reproduction's GIF: 4 (25 fps at the 10 ms control
/// step: real time), more for episodes too long for [`MAX_GIF_FRAMES`].
fn gif_stride(horizon: usize) -> u64 {
    horizon.div_ceil(MAX_GIF_FRAMES).max(4) as u64
}

/// Runs the demonstration for `task` and `seed`, writing pictures into `out`.
pub fn run(
    out: &Path,
    task: &str,
    seed: u64,
    imitator: &ImitatorSetting,
    gif_profile: RenderProfile,
) -> anyhow::Result<()> {
    // Everything that can be checked before the demonstrations run (they take seconds) and
    // before the output directory exists: the renderer's back end, the task.
    imitgym_sim::render::check_backend()?;
    imitgym_env::TaskSpec::load(task)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let urdf = matches!(imitator, ImitatorSetting::Urdf { .. });
    let mut config = EnvConfig::new(task).with_imitator(imitator.clone());
    config.action_mode = imitgym_agents::paper::PaperAgent::action_mode_for(imitator);
    let mut env = Env::new(&config)?;
    println!(
        "imitgym demo: task `{task}` ({}), seed {seed}; the DB humanoid ({:.1} kg, 30 joints) at its table",
        env.spec().description,
        env.demonstrator_scene().robot_mass()
    );
    if urdf {
        let me = env.imitator();
        println!(
            "  it demonstrates; `{}` ({} joints, {} hand{}) reproduces, in the same world",
            me.name,
            me.joint_names.len(),
            me.hands(),
            if me.hands() == 1 { "" } else { "s" }
        );
    }
    let spinner =
        ProgressBar::new_spinner().with_message("the demonstrator performs the task five times");
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let t = std::time::Instant::now();
    let (first, observed) = env.reset(Some(seed), ResetOptions::default())?;
    spinner.finish_and_clear();
    let truth = env.ground_truth().expect("reset").clone();
    let how = match env.last_demonstration_source() {
        Some(imitgym_env::DemonstrationSource::Computed) => {
            "QP IK on arm and trunk, MuJoCo physics, recorded at 60/100 Hz"
        }
        _ => "read from the demonstration cache; `imitgym cache clear` to perform them again",
    };
    println!(
        "  {} demonstrations in {:.2} s ({how}):",
        observed.demonstrations.len(),
        t.elapsed().as_secs_f64()
    );
    for (i, d) in observed.demonstrations.iter().enumerate() {
        if let Some(g) = &truth.demonstrations[i].gesture {
            println!(
                "    {}: the letter {} at amplitude {:.2}, speed {:.2}",
                i + 1,
                g.letter,
                g.variation.amplitude,
                g.variation.speed
            );
            continue;
        }
        let hits: Vec<String> = d
            .events()
            .iter()
            .map(|e| {
                format!(
                    "{} {} with the {} hand ({})",
                    BOX_NAMES[e.box_index],
                    e.direction,
                    hand_name(e.hand),
                    if e.closer { "closer" } else { "farther" }
                )
            })
            .collect();
        println!("    {}: {}", i + 1, hits.join("; "));
    }
    let c = EventCounts::of(
        observed
            .demonstrations
            .iter()
            .flat_map(|d| d.events().iter()),
    );
    println!(
        "  event counts: hits h = {:?}, directions d = {:?}, arms a = {:?}, close-far c = {:?}",
        c.hits, c.directions, c.arms, c.close_far
    );

    let mut renderer = Renderer::new(env.scene(), 640, 480)?;
    let overview = Camera::Named("overview".into());
    let still = out.join("scene.png");
    save_png(&renderer.render(env.simulation(), &overview)?, &still)?;
    println!(
        "  rendered the reproduction scene (boxes where no demonstration's arm went) to {}",
        still.display()
    );

    // The paper's agent: it sees the observed demonstrations and its observations, nothing
    // else; its reproduction is filmed.
    let spec = reference_agent("paper")?;
    let cx = AgentContext {
        scene: env.scene(),
        trial: 0,
    };
    let AnyAgent::Plain(mut agent) = (spec.factory)(&cx).map_err(|e| anyhow::anyhow!("{e}"))?
    else {
        anyhow::bail!("the paper's agent is not privileged");
    };
    agent
        .observe(&observed, &first)
        .map_err(|e| anyhow::anyhow!("the paper's agent: {e}"))?;
    let gif_path = out.join("reproduction.gif");
    let mut gif = GifWriter::create(&gif_path, 320, 240, GIF_FPS)?;
    let mut small = Renderer::new(env.scene(), 320, 240)?.with_profile(gif_profile);
    let bar = ProgressBar::new(env.horizon() as u64).with_style(
        ProgressStyle::with_template(
            "  the paper's agent reproduces {bar:30} {pos}/{len} control steps",
        )
        .expect("valid template"),
    );
    let stride = gif_stride(env.horizon());
    let mut obs = first;
    let (score, reproduction) = loop {
        let action = agent
            .act(&obs)
            .map_err(|e| anyhow::anyhow!("the paper's agent: {e}"))?;
        let step = env.step(&action)?;
        bar.inc(1);
        if bar.position().is_multiple_of(stride) {
            gif.push(&small.render(env.simulation(), &overview)?)?;
        }
        obs = step.observation;
        if step.terminated || step.truncated {
            let score = step.info.score.context("scored at the end")?;
            let reproduction = step.info.reproduction.context("D' at the end")?;
            break (score, reproduction);
        }
    };
    bar.finish_and_clear();
    agent
        .finish(&reproduction)
        .map_err(|e| anyhow::anyhow!("the paper's agent: {e}"))?;
    let frames = gif.frames();
    gif.finish()?;
    let discovery = agent.report().unwrap_or_default();
    println!("  the paper's agent (Section 4.1, eq. 5-8): the probability of each strategy");
    if let Some(p) = &discovery.probabilities {
        for kind in StrategyKind::ALL {
            let v = p.get(kind);
            println!(
                "    P({}) = {v:.2} {}  {}",
                kind.name(),
                "#".repeat((20.0 * v).round() as usize),
                strategy_in_words(kind)
            );
        }
    }
    let weights: Vec<String> = ["w_1&2", "w_3", "w_4"]
        .iter()
        .filter_map(|k| discovery.weights.get(*k).map(|w| format!("{k} = {w:.2}")))
        .collect();
    println!(
        "    weights of the metric (eq. 2-3): {}",
        weights.join(", ")
    );
    match (&discovery.strategy, &discovery.invariant) {
        (Some(s), Some(inv)) => println!(
            "  it discovered {}: {inv}{}",
            s.name(),
            if discovery.tied.is_empty() {
                String::new()
            } else {
                " (a tie, broken toward the lower level)".to_string()
            }
        ),
        (Some(s), None) => println!("  it discovered {}: a new gesture", s.name()),
        _ => println!("  it discovered nothing"),
    }
    let retrieved = discovery.retrieves(&truth.invariant);
    println!(
        "  the hidden invariant (shown here, never to an agent): {} -- {}",
        truth.invariant,
        if retrieved {
            "retrieved"
        } else {
            "NOT retrieved"
        }
    );
    if let Some(j) = discovery.metric.get("J") {
        println!("  the metric J of its reproduction (eq. 1, on D'): {j:.3}");
    }
    println!(
        "  its reproduction: error {:.1} % ({}); the film: {} ({frames} frames)",
        score.error_percent,
        terms(&score.terms),
        gif_path.display()
    );

    // A demonstration and the reproduction, side by side, at the same share of their time.
    let demo_recording = observed.demonstrations[0].recording().or_else(|| {
        truth.demonstrations[0]
            .gesture
            .as_ref()
            .map(|g| &g.recording)
    });
    if let Some(demo_recording) = demo_recording {
        // The demonstration in the demonstrator's world, the reproduction in the imitator's.
        let mut demo_sim = Simulation::new(env.demonstrator_scene());
        let mut demo_renderer = Renderer::new(env.demonstrator_scene(), 640, 480)?;
        let mut sim = Simulation::new(env.scene());
        for (k, share) in SIDE_BY_SIDE.iter().enumerate() {
            let left = pose_render(
                &mut demo_sim,
                &mut demo_renderer,
                &overview,
                demo_recording,
                *share,
            )?;
            let right = pose_render(
                &mut sim,
                &mut renderer,
                &overview,
                &reproduction.recording,
                *share,
            )?;
            let mut pair = image::RgbImage::new(left.width() + right.width(), left.height());
            image::imageops::replace(&mut pair, &left, 0, 0);
            image::imageops::replace(&mut pair, &right, i64::from(left.width()), 0);
            let path = out.join(format!("side_by_side_{k}.png"));
            save_png(&pair, &path)?;
            println!(
                "  {}: demonstration 1 (left) and the reproduction (right) at {:.0} % of their time",
                path.display(),
                100.0 * share
            );
        }
    }

    if urdf {
        println!(
            "  (the reference imitators act on the DB humanoid's joints: not run with another imitator)"
        );
        return Ok(());
    }
    println!("  beside it, the reference imitators on the same demonstrations (error, %):");
    for name in ["oracle", "replay", "modal-copy", "do-nothing"] {
        let spec = reference_agent(name)?;
        let cx = AgentContext {
            scene: env.scene(),
            trial: 0,
        };
        let mut agent: AnyAgent = (spec.factory)(&cx).map_err(|e| anyhow::anyhow!("{e}"))?;
        let r = run_episode(&mut env, &mut agent, name, seed, ResetOptions::default());
        let label = match name {
            "oracle" => "oracle (privileged: knows it)",
            "replay" => "replay demonstration 1's joints",
            "modal-copy" => "copy the most frequent features",
            _ => "do nothing",
        };
        let terms = r
            .score
            .as_ref()
            .map(|s| terms(&s.terms))
            .unwrap_or_default();
        println!("    {label:<34} {:6.1} %  {terms}", r.error_percent);
    }
    Ok(())
}

/// Shares of the time at which a demonstration and the reproduction are pictured side by side.
const SIDE_BY_SIDE: [f64; 3] = [0.25, 0.5, 0.75];

/// `recording` at `share` of its time, rendered: the robot's recorded posture and the boxes'
/// recorded positions (their orientation is not recorded: drawn upright).
fn pose_render(
    sim: &mut Simulation,
    renderer: &mut Renderer,
    camera: &Camera,
    recording: &Recording,
    share: f64,
) -> anyhow::Result<image::RgbImage> {
    let rows = recording.joint_pos.nrows();
    anyhow::ensure!(rows > 0, "an empty recording");
    let k = ((rows - 1) as f64 * share).round() as usize;
    sim.reset();
    sim.set_joint_positions(
        recording
            .joint_pos
            .row(k)
            .as_slice()
            .context("contiguous")?,
    )?;
    let t = recording.joint_time[k];
    if !recording.box_time.is_empty() {
        let b = recording
            .box_time
            .iter()
            .position(|&x| x >= t)
            .unwrap_or(recording.box_time.len() - 1);
        for i in 0..N_BOXES {
            let p = recording.box_pos.slice(ndarray::s![b, i, ..]);
            sim.set_box_pose(
                i,
                &BoxPose {
                    pos: [p[0], p[1], p[2]],
                    quat: [1.0, 0.0, 0.0, 0.0],
                },
            )?;
        }
    }
    Ok(renderer.render(sim, camera)?)
}

/// The strategy in the paper's words (Section 3).
fn strategy_in_words(kind: StrategyKind) -> &'static str {
    match kind {
        StrategyKind::S11 => "move one specific box",
        StrategyKind::S12 => "move the boxes in a specific order",
        StrategyKind::S21 => "move the boxes in a specific direction",
        StrategyKind::S31 => "use a specific hand",
        StrategyKind::S32 => "use the hand closest to the box",
        StrategyKind::S4 => "reproduce the gesture",
        StrategyKind::Discover => "",
    }
}

/// `miss 0.00, spill 0.00`.
fn terms(terms: &[(&'static str, f64)]) -> String {
    terms
        .iter()
        .map(|(k, v)| format!("{k} {v:.2}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gif_is_real_time_for_the_papers_tasks_and_bounded_for_long_ones() {
        // box-sequence (18 s): real time; the longest allowed horizon (600 s): 750 frames.
        assert_eq!(gif_stride(1800), 4);
        assert_eq!(gif_stride(5), 4);
        let longest = (imitgym_env::MAX_HORIZON_S / 0.01).round() as usize;
        assert!(longest as u64 / gif_stride(longest) <= MAX_GIF_FRAMES as u64);
    }
}
