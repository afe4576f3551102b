//! The `imitgym` command.

mod bench;
mod demo;
mod demonstrate;
mod discover;
mod render;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// imitgym: the world, the demonstrator and the agent of Billard et al. (2004), headless.
#[derive(Debug, Parser)]
#[command(name = "imitgym", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Render the scene (rest posture) to a PNG.
    Render {
        /// Camera name (overview, top, r_eye, l_eye).
        #[arg(long, default_value = "overview")]
        camera: String,
        /// Width in pixels.
        #[arg(long, default_value_t = 640)]
        width: u32,
        /// Height in pixels.
        #[arg(long, default_value_t = 480)]
        height: u32,
        /// Output PNG.
        #[arg(long, default_value = "scene.png")]
        out: PathBuf,
        /// MJCF scene to load instead of the built-in one.
        #[arg(long)]
        scene: Option<PathBuf>,
    },
    /// The main demonstration: five demonstrations of a hidden strategy, their events, and the
    /// reproduction scored for reference imitators (pictures in --out).
    Demo {
        /// Directory for the pictures.
        #[arg(long, default_value = "out/demo")]
        out: PathBuf,
        /// Task id or TOML file.
        #[arg(long, default_value = "discover")]
        task: String,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Run the demonstrator and write its demonstrations (arrays and events) to a .npz.
    Demonstrate {
        /// Task id (box-goal, box-sequence, box-direction, hand-choice, hand-closest,
        /// gesture-letters, discover) or a task TOML file.
        #[arg(long)]
        task: String,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output .npz.
        #[arg(long, default_value = "demos.npz")]
        out: PathBuf,
    },
    /// The paper's observation process alone on demonstrations in a .npz (from `imitgym
    /// demonstrate` or in its format): event counts, P(s) per strategy, weights, the strategy.
    Discover {
        /// The .npz with `demo0_events`, `demo1_events`, ... (8 columns: start, end, box,
        /// direction 1..8, hand 0 right / 1 left, closer 0/1, dx, dy).
        #[arg(long)]
        demos: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks, printed as one JSON object.
    Bench {
        /// What to measure.
        #[arg(value_enum)]
        what: BenchKind,
        /// Print JSON only (the default prints JSON too; this silences progress and tables).
        #[arg(long)]
        json: bool,
        /// `agents`: task ids, comma-separated (default: every built-in task).
        #[arg(long, value_delimiter = ',')]
        tasks: Vec<String>,
        /// `agents`: agent names, comma-separated (default: oracle, replay, modal-copy, random,
        /// do-nothing).
        #[arg(long, value_delimiter = ',')]
        agents: Vec<String>,
        /// `agents`: trials per task.
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        trials: u64,
        /// `agents`: the benchmark seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// `agents`: worker threads (0: one per core).
        #[arg(long, default_value_t = 0)]
        workers: usize,
        /// `agents`: run on one worker first too, and report the speed-up.
        #[arg(long)]
        speedup: bool,
    },
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum BenchKind {
    /// Raw mj_step vs Simulation::step, and OSMesa frames per second.
    Step,
    /// Env reset time, step rate vs raw physics, VecEnv scaling at N = 1, 2, 4, 8.
    Env,
    /// Baum-Welch and Viterbi against hmmlearn (when installed), paper-sized and large.
    Hmm,
    /// QP IK ticks (in place, rebuilt) vs the pseudo-inverse at 7, 10, 17 DOF; mink if found.
    Ik,
    /// The reference agents scored by the benchmark harness (Table 1's JSON shape).
    Agents,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Cmd::Render {
            camera,
            width,
            height,
            out,
            scene,
        } => render::run(&camera, width, height, &out, scene.as_deref()),
        Cmd::Demo { out, task, seed } => demo::run(&out, &task, seed),
        Cmd::Demonstrate { task, seed, out } => demonstrate::run(&task, seed, &out),
        Cmd::Discover { demos, json } => discover::run(&demos, json),
        Cmd::Bench {
            what,
            json,
            tasks,
            agents,
            trials,
            seed,
            workers,
            speedup,
        } => {
            let value = match what {
                BenchKind::Agents => bench::agents::run(&bench::agents::Args {
                    tasks,
                    agents,
                    trials: trials as usize,
                    seed,
                    workers,
                    speedup,
                    quiet: json,
                }),
                BenchKind::Step => bench::step::run(),
                BenchKind::Env => bench::env::run(),
                BenchKind::Hmm => bench::hmm::run(),
                BenchKind::Ik => bench::ik::run(),
            };
            value.map(|v| {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&v).expect("JSON values serialise")
                )
            })
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("imitgym: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
