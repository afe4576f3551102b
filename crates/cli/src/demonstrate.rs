//! `imitgym demonstrate`: the five demonstrations of a task and seed, to a .npz.

use std::path::Path;

use imitgym_env::{Env, EnvConfig, ResetOptions, write_npz};

/// Runs the demonstrator for `task` and `seed` and writes `out`.
pub fn run(task: &str, seed: u64, out: &Path) -> anyhow::Result<()> {
    // Performed now (no on-disk cache), so that the demonstrator's profile printed below is
    // this run's.
    let mut env = Env::new(&EnvConfig::new(task).with_cache(imitgym_env::CacheSetting::Off))?;
    let spinner = indicatif::ProgressBar::new_spinner()
        .with_message(format!("demonstrating {task} (seed {seed})"));
    spinner.enable_steady_tick(std::time::Duration::from_millis(120));
    let started = std::time::Instant::now();
    let (_, observed) = env.reset(Some(seed), ResetOptions::default())?;
    let reset_s = started.elapsed().as_secs_f64();
    spinner.finish_and_clear();
    let truth = env.ground_truth().expect("reset").clone();
    let meta = serde_json::json!({
        "task": truth.task,
        "seed": seed,
        "demonstrations": observed.demonstrations.len(),
        "invariant": truth.invariant,
        "gesture_joint_names": imitgym_env::gesture::GESTURE_JOINTS,
        "box_names": imitgym_sim::BOX_NAMES,
        "joint_names": imitgym_sim::JOINT_NAMES,
        "box_rate_hz": imitgym_sim::BOX_RATE_HZ,
        "joint_rate_hz": imitgym_sim::JOINT_RATE_HZ,
        "events_columns": ["start", "end", "box", "direction", "hand", "closer", "dx", "dy"],
        "pushes_columns": ["box", "direction", "hand", "closer"],
    });
    write_npz(
        out,
        &observed.demonstrations,
        Some(&truth.demonstrations),
        &meta.to_string(),
    )?;
    println!(
        "wrote {} ({} demonstrations of {task}, seed {seed}; the demonstrator's truth is in \
         the pushes/letter keys)",
        out.display(),
        observed.demonstrations.len()
    );
    for (i, d) in observed.demonstrations.iter().enumerate() {
        if let Some(g) = &truth.demonstrations[i].gesture {
            println!(
                "  demonstration {}: the letter {} at amplitude {:.2}, speed {:.2}",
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
                    "{} {} {} hand{}",
                    imitgym_sim::BOX_NAMES[e.box_index],
                    e.direction,
                    imitgym_env::events::hand_name(e.hand),
                    if e.closer { " (closer)" } else { " (farther)" }
                )
            })
            .collect();
        println!("  demonstration {}: {}", i + 1, hits.join("; "));
    }
    eprintln!(
        "reset took {reset_s:.2} s; the demonstrator: {}",
        serde_json::to_string(env.demonstrator_profile())?
    );
    Ok(())
}
