//! `imitgym demo`: one imitation trial of the paper, end to end, until the paper's agent lands:
//! the scene, five demonstrations of a hidden strategy and their events, and the reproduction
//! scored for the reference imitators.

use std::path::Path;

use anyhow::Context;
use imitgym_agents::reference::OracleAgent;
use imitgym_agents::{AgentContext, AnyAgent, reference_agent, run_episode};
use imitgym_env::events::hand_name;
use imitgym_env::{Env, EnvConfig, EventCounts, PrivilegedAgent, ResetOptions};
use imitgym_sim::BOX_NAMES;
use imitgym_sim::render::{Camera, GifWriter, Renderer, save_png};
use indicatif::{ProgressBar, ProgressStyle};

/// Frames per second of the GIF (one frame every 4 control steps).
const GIF_FPS: f64 = 25.0;

/// Runs the demonstration for `task` and `seed`, writing pictures into `out`.
pub fn run(out: &Path, task: &str, seed: u64) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut env = Env::new(&EnvConfig::new(task))?;
    println!(
        "imitgym demo: task `{task}` ({}), seed {seed}; the DB humanoid ({:.1} kg, 30 joints) at its table",
        env.spec().description,
        env.scene().robot_mass()
    );
    let spinner =
        ProgressBar::new_spinner().with_message("the demonstrator performs the task five times");
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let t = std::time::Instant::now();
    let (first, observed) = env.reset(Some(seed), ResetOptions::default())?;
    spinner.finish_and_clear();
    let truth = env.ground_truth().expect("reset").clone();
    println!(
        "  {} demonstrations in {:.2} s (QP IK on arm and trunk, MuJoCo physics, recorded at 60/100 Hz):",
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
    println!(
        "  the hidden invariant (shown here, never to an agent): {}",
        truth.invariant
    );

    let mut renderer = Renderer::new(env.scene(), 640, 480)?;
    let overview = Camera::Named("overview".into());
    let still = out.join("scene.png");
    save_png(&renderer.render(env.simulation(), &overview)?, &still)?;
    println!(
        "  rendered the reproduction scene (boxes where no demonstration's arm went) to {}",
        still.display()
    );

    // The oracle's reproduction, filmed.
    let mut oracle = OracleAgent::new(env.scene()).map_err(|e| anyhow::anyhow!("{e}"))?;
    oracle
        .observe(&observed, &truth, env.simulation(), &first)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let gif_path = out.join("reproduction.gif");
    let mut gif = GifWriter::create(&gif_path, 320, 240, GIF_FPS)?;
    let mut small = Renderer::new(env.scene(), 320, 240)?;
    let bar = ProgressBar::new(env.horizon() as u64).with_style(
        ProgressStyle::with_template("  reproducing {bar:30} {pos}/{len} control steps")
            .expect("valid template"),
    );
    let mut obs = first;
    let score = loop {
        let action = oracle.act(&obs).map_err(|e| anyhow::anyhow!("{e}"))?;
        let step = env.step(&action)?;
        bar.inc(1);
        if bar.position().is_multiple_of(4) {
            gif.push(&small.render(env.simulation(), &overview)?)?;
        }
        obs = step.observation;
        if step.terminated || step.truncated {
            break step.info.score.expect("scored at the end");
        }
    };
    bar.finish_and_clear();
    let frames = gif.frames();
    gif.finish()?;
    println!(
        "  wrote {} ({frames} frames) of the oracle's reproduction",
        gif_path.display()
    );
    println!("  error of the invariant (Table 1's normalised cost, %), lower is better:");
    println!(
        "    {:<34} {:6.1} %  {}",
        "oracle (privileged: knows it)",
        score.error_percent,
        terms(&score.terms)
    );
    for name in ["replay", "modal-copy", "do-nothing"] {
        let spec = reference_agent(name)?;
        let cx = AgentContext {
            scene: env.scene(),
            trial: 0,
        };
        let mut agent: AnyAgent = (spec.factory)(&cx).map_err(|e| anyhow::anyhow!("{e}"))?;
        let r = run_episode(&mut env, &mut agent, name, seed, ResetOptions::default());
        let label = match name {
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

/// `miss 0.00, spill 0.00`.
fn terms(terms: &[(&'static str, f64)]) -> String {
    terms
        .iter()
        .map(|(k, v)| format!("{k} {v:.2}"))
        .collect::<Vec<_>>()
        .join(", ")
}
