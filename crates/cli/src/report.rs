//! `imitgym report`: the paper's Fig. 6–9 and Table 1 measured on this build, as PNG figures,
//! their data as JSON, and an `index.md` that shows them.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use imitgym_agents::figures::fig8::{Fig8Config, noise_curve};
use imitgym_agents::figures::letters::letter_figures;
use imitgym_agents::figures::strategy::strategy_figure;
use imitgym_agents::figures::{ReportInputs, write_report};
use imitgym_agents::paper::gesture::GestureConfig;
use imitgym_agents::paper::{LETTER_TRAINING_SEED, TRAINING_PER_LETTER};
use imitgym_sim::Scene;

/// What to run.
#[derive(Debug, Clone)]
pub struct Args {
    /// The report directory.
    pub out: PathBuf,
    /// Seed of Fig. 7's episode, Fig. 8's models and Table 1's benchmark.
    pub seed: u64,
    /// Fig. 7's task.
    pub task: String,
    /// Table 1's trials per task.
    pub trials: usize,
    /// Table 1's tasks (empty: every built-in task).
    pub tasks: Vec<String>,
    /// Table 1's agents (empty: Table 1's default).
    pub agents: Vec<String>,
    /// Worker threads for Table 1 (0: one per core).
    pub workers: usize,
}

/// Measures every figure and Table 1, then writes the report.
pub fn run(args: &Args) -> anyhow::Result<()> {
    // A missing font is found before minutes of measuring.
    imitgym_agents::figures::plot::register_figure_font()?;
    let step = |what: &str| {
        eprintln!("imitgym report: {what}");
        Instant::now()
    };
    let t = step("Fig. 6 and 9: the letters' training session, models and tracked reproductions");
    let scene = Scene::builtin()?;
    let letters = letter_figures(
        &scene,
        &GestureConfig::default(),
        TRAINING_PER_LETTER,
        LETTER_TRAINING_SEED,
    )
    .map_err(|e| anyhow::anyhow!("the letters' figures: {e}"))?;
    eprintln!("  {:.1} s", t.elapsed().as_secs_f64());
    let t = step(&format!(
        "Fig. 7: the paper's agent on the demonstrations of `{}`, seed {}",
        args.task, args.seed
    ));
    let strategy = strategy_figure(&args.task, args.seed)
        .map_err(|e| anyhow::anyhow!("Fig. 7 ({}, seed {}): {e}", args.task, args.seed))?;
    eprintln!("  {:.1} s", t.elapsed().as_secs_f64());
    let t = step("Fig. 8: models trained on random sequences, scored with errors inserted");
    let noise = noise_curve(args.seed, &Fig8Config::default()).context("Fig. 8")?;
    eprintln!("  {:.1} s", t.elapsed().as_secs_f64());
    let t = step(&format!(
        "Table 1: {} trials per task (progress below)",
        args.trials
    ));
    let (names, table1) = crate::table1::measure(&crate::table1::Args {
        tasks: args.tasks.clone(),
        agents: args.agents.clone(),
        trials: args.trials,
        seed: args.seed,
        workers: args.workers,
        json: false,
        out: None,
        ik: imitgym_agents::TableIk::Qp,
        imitator: imitgym_env::ImitatorSetting::Db,
    })?;
    eprintln!("  {:.1} s", t.elapsed().as_secs_f64());
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    let files = write_report(
        &args.out,
        &ReportInputs {
            letters: &letters,
            strategy: &strategy,
            noise: &noise,
            table1: &table1,
            agents: &names,
            command: &command,
        },
    )?;
    println!("imitgym report: {}", files.index.display());
    for f in files.figures.iter().chain(&files.data) {
        println!("  {}", f.display());
    }
    Ok(())
}
