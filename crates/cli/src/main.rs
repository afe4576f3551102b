//! The `imitgym` command.

mod allocations;
mod bench;
mod cache;
mod demo;
mod demonstrate;
mod discover;
mod gestures;
mod render;
mod report;
mod robot;
mod soak;
mod table1;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Counts allocations per thread for `imitgym bench env` ([`allocations`]).
#[global_allocator]
static ALLOCATOR: allocations::Counting = allocations::Counting;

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
        #[arg(long, default_value_t = 640, allow_negative_numbers = true)]
        width: u32,
        /// Height in pixels.
        #[arg(long, default_value_t = 480, allow_negative_numbers = true)]
        height: u32,
        /// Output PNG.
        #[arg(long, default_value = "scene.png")]
        out: PathBuf,
        /// MJCF scene to load instead of the built-in one.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// How much of the lighting to draw: the full scene, or the rollout profile (no
        /// shadows, no reflections: several times the frame rate).
        #[arg(long, value_enum, default_value_t = render::Profile::Full)]
        profile: render::Profile,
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
        #[command(flatten)]
        imitator: robot::ImitatorArgs,
        /// Lighting of the reproduction's GIF: the rollout profile (no shadows, no
        /// reflections) or the full scene (the still is always the full scene).
        #[arg(long, value_enum, default_value_t = render::Profile::Rollout)]
        gif_profile: render::Profile,
    },
    /// Imitators from URDF.
    Robot {
        #[command(subcommand)]
        command: RobotCmd,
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
    /// The paper's level-4 pipeline on your own trajectories: `fit` trains one HMM per channel
    /// and label, `recognise` scores examples against them (a .npz with one (T, C) float64
    /// array per example, key `<label>/<index>`, time stamps in `<label>/<index>/t`).
    Gestures {
        #[command(subcommand)]
        command: GesturesCmd,
    },
    /// The paper's Table 1 reproduced: the paper's agent (also with its best level 4) and the
    /// reference agents on every task, pooled by level of imitation, beside the paper's
    /// numbers.
    Table1 {
        /// Trials (seeded episodes) per task; the crate README's table has 50.
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        trials: u64,
        /// The benchmark seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Task ids, comma-separated (default: every built-in task).
        #[arg(long, value_delimiter = ',')]
        tasks: Vec<String>,
        /// Agent names, comma-separated (default: paper, paper-aligned-n20-m13, oracle,
        /// replay, modal-copy, random, do-nothing).
        #[arg(long, value_delimiter = ',')]
        agents: Vec<String>,
        /// Worker threads (0: one per core).
        #[arg(long, default_value_t = 0)]
        workers: usize,
        /// Print the JSON (the report with "levels", "confusion", "gesture_protocol" and
        /// "paper" keys) instead of the table.
        #[arg(long)]
        json: bool,
        /// Also write the JSON to this file.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The IK of the paper's agents: the QP, the paper's pseudo-inverse (a `-pinv`
        /// suffix on each), or both side by side.
        #[arg(long, value_enum, default_value_t = IkArg::Qp)]
        ik: IkArg,
        /// With --imitator the default tasks are those it can be scored on (every one with two
        /// hands; the box tasks and the letters with one), the default agent the paper's, and
        /// the envs act with hand targets.
        #[command(flatten)]
        imitator: robot::ImitatorArgs,
    },
    /// The paper's figures (Fig. 6-9) and Table 1 measured on this build: PNG figures, their
    /// data as JSON and an index.md showing them, in --out.
    Report {
        /// The report directory.
        #[arg(long, default_value = "out/report")]
        out: PathBuf,
        /// Seed of Fig. 7's episode, Fig. 8's models and Table 1's benchmark.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Fig. 7's task (id or TOML file).
        #[arg(long, default_value = "discover")]
        task: String,
        /// Table 1's trials per task (the crate README's table has 50).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        trials: u64,
        /// Table 1's task ids, comma-separated (default: every built-in task).
        #[arg(long, value_delimiter = ',')]
        tasks: Vec<String>,
        /// Table 1's agents, comma-separated (default: as `imitgym table1`).
        #[arg(long, value_delimiter = ',')]
        agents: Vec<String>,
        /// Worker threads for Table 1 (0: one per core).
        #[arg(long, default_value_t = 0)]
        workers: usize,
    },
    /// The on-disk demonstration cache (IMITGYM_CACHE, or the platform's cache directory):
    /// fill it, show it, clear it.
    Cache {
        #[command(subcommand)]
        command: CacheCmd,
    },
    /// Drive the env for a long time with random and adversarial actions (full torque
    /// alternating every step, joint limits slammed, hand targets far outside the workspace,
    /// joint targets jumping across their range), resetting on termination; print steps per
    /// second, divergences and resident memory as JSON. Exit code 1 if anything panicked.
    Soak {
        /// Control steps in all.
        #[arg(long, default_value_t = 1_000_000, value_parser = clap::value_parser!(u64).range(1..))]
        steps: u64,
        /// Task id or TOML file.
        #[arg(long, default_value = "box-goal")]
        task: String,
        /// Seed of the actions and of the episode seeds.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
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
        /// `env` and `all`: the episode seeds A..B (half-open) of the per-task reset
        /// measurement, which the reset goals are read from (default 2000..2003).
        #[arg(long, value_parser = cache::parse_range)]
        seeds: Option<(u64, u64)>,
    },
}

#[derive(Debug, Subcommand)]
enum GesturesCmd {
    /// Train one set of models per label (one discrete HMM per channel) and write them.
    Fit {
        /// The training examples (.npz, `<label>/<index>` and `<label>/<index>/t`).
        #[arg(long)]
        train: PathBuf,
        /// Where to write the models (JSON).
        #[arg(long, default_value = "models.json")]
        out: PathBuf,
        /// N: time intervals per trajectory (the paper: 7).
        #[arg(long, default_value_t = imitgym_agents::paper::discretise::PAPER_INTERVALS)]
        intervals: usize,
        /// M: quantised angles per channel (the paper: 5).
        #[arg(long, default_value_t = imitgym_agents::paper::discretise::PAPER_SYMBOLS)]
        symbols: usize,
        /// Recognition threshold on the paper's scale (the paper: -0.3).
        #[arg(long, default_value_t = imitgym_hmm::PAPER_THRESHOLD, allow_hyphen_values = true)]
        threshold: f64,
        /// Emission pseudo-count (the floor that keeps an unseen symbol's likelihood finite).
        #[arg(long, default_value_t = imitgym_hmm::DEFAULT_EMISSION_PSEUDO_COUNT)]
        emission_pseudo_count: f64,
        /// Print a JSON summary.
        #[arg(long)]
        json: bool,
    },
    /// Recognise every example of a file with trained models: per example the recognised
    /// label (or `new`) and every model's score; the accuracy over examples of known labels.
    Recognise {
        /// The models (from `imitgym gestures fit`).
        #[arg(long)]
        models: PathBuf,
        /// The examples to recognise (.npz, the same format).
        #[arg(long)]
        test: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Debug, Subcommand)]
enum CacheCmd {
    /// Compute and store the demonstrations of every task and seed not cached yet, in
    /// parallel.
    Build {
        /// Task ids, comma-separated (default: every built-in task).
        #[arg(long = "task", value_delimiter = ',')]
        tasks: Vec<String>,
        /// Episode seeds A..B (half-open).
        #[arg(long, value_parser = cache::parse_range, conflicts_with = "trials")]
        seeds: Option<(u64, u64)>,
        /// Instead of --seeds: the episode seeds of this many trials under --seed, as
        /// `imitgym table1` and `bench agents` draw them.
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..=cache::MAX_SEEDS))]
        trials: Option<u64>,
        /// The benchmark seed of --trials.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Worker threads (0: one per core).
        #[arg(long, default_value_t = 0)]
        workers: usize,
    },
    /// Where the cache is, how many entries, how large.
    Info,
    /// Remove every entry.
    Clear,
}

/// `imitgym table1 --ik`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum IkArg {
    /// The QP (Clarabel).
    Qp,
    /// The paper's pseudo-inverse.
    Pinv,
    /// Both, each paper's agent twice.
    Both,
}

impl From<IkArg> for imitgym_agents::TableIk {
    fn from(ik: IkArg) -> Self {
        match ik {
            IkArg::Qp => imitgym_agents::TableIk::Qp,
            IkArg::Pinv => imitgym_agents::TableIk::Pinv,
            IkArg::Both => imitgym_agents::TableIk::Both,
        }
    }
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
    /// URDF → MJCF → compiled world for the project's robots; physics and env steps/s of
    /// each imitator against the DB humanoid.
    Robot,
    /// Every benchmark above but `agents`, and the Python front's when `$IMITGYM_PYTHON`
    /// imports imitgym, with one summary of the performance goals, each met or not.
    All,
}

#[derive(Debug, Subcommand)]
enum RobotCmd {
    /// Read a URDF as an imitator: print its joints, limits, hand chains and the conversion's
    /// warnings, check that it compiles in the imitgym world and holds its rest posture, and
    /// write the generated MJCF and a picture of it at the table.
    Check(robot::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(e),
    };
    // Interrupted (Ctrl-C, SIGTERM, a closed terminal): the files being written are removed,
    // their earlier versions kept.
    if let Err(e) = imitgym_sim::remove_temporary_files_on_signals() {
        eprintln!("warning: no clean-up on interruption: {e}");
    }
    let result = match cli.command {
        Cmd::Render {
            camera,
            width,
            height,
            out,
            scene,
            profile,
        } => render::run(
            &camera,
            width,
            height,
            &out,
            scene.as_deref(),
            profile.into(),
        ),
        Cmd::Demo {
            out,
            task,
            seed,
            imitator,
            gif_profile,
        } => imitator
            .setting()
            .and_then(|imitator| demo::run(&out, &task, seed, &imitator, gif_profile.into())),
        Cmd::Robot {
            command: RobotCmd::Check(args),
        } => robot::check(&args),
        Cmd::Demonstrate { task, seed, out } => demonstrate::run(&task, seed, &out),
        Cmd::Discover { demos, json } => discover::run(&demos, json),
        Cmd::Gestures { command } => match command {
            GesturesCmd::Fit {
                train,
                out,
                intervals,
                symbols,
                threshold,
                emission_pseudo_count,
                json,
            } => gestures::fit(
                &train,
                &out,
                &imitgym_agents::paper::gesture::GestureConfig {
                    intervals,
                    symbols,
                    threshold,
                    emission_pseudo_count,
                    ..Default::default()
                },
                json,
            ),
            GesturesCmd::Recognise { models, test, json } => {
                gestures::recognise(&models, &test, json)
            }
        },
        Cmd::Table1 {
            trials,
            seed,
            tasks,
            agents,
            workers,
            json,
            out,
            ik,
            imitator,
        } => imitator.setting().and_then(|imitator| {
            table1::run(&table1::Args {
                tasks,
                agents,
                trials: trials as usize,
                seed,
                workers,
                json,
                out,
                ik: ik.into(),
                imitator,
            })
        }),
        Cmd::Report {
            out,
            seed,
            task,
            trials,
            tasks,
            agents,
            workers,
        } => report::run(&report::Args {
            out,
            seed,
            task,
            trials: trials as usize,
            tasks,
            agents,
            workers,
        }),
        Cmd::Cache { command } => match command {
            CacheCmd::Build {
                tasks,
                seeds,
                trials,
                seed,
                workers,
            } => match (seeds, trials) {
                (Some((a, b)), None) => cache::build(&tasks, &cache::Seeds::Range(a, b), workers),
                (None, Some(trials)) => {
                    let trials = trials as usize; // at most MAX_SEEDS
                    cache::build(&tasks, &cache::Seeds::Trials { trials, seed }, workers)
                }
                _ => Err(anyhow::anyhow!(
                    "say which seeds: --seeds A..B or --trials N [--seed S]"
                )),
            },
            CacheCmd::Info => cache::info(),
            CacheCmd::Clear => cache::clear(),
        },
        Cmd::Soak {
            steps,
            task,
            seed,
            quiet,
        } => match soak::run(&soak::Args {
            steps,
            task,
            seed,
            quiet,
        }) {
            Ok(v) => {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&v).expect("JSON values serialise")
                );
                if v["panics"].as_u64() != Some(0) {
                    return ExitCode::from(1);
                }
                Ok(())
            }
            Err(e) => Err(e),
        },
        Cmd::Bench {
            what,
            json,
            tasks,
            agents,
            trials,
            seed,
            workers,
            speedup,
            seeds,
        } => {
            let reset_seeds = seeds.map_or(bench::env::RESET_SEEDS, |(a, b)| a..b);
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
                BenchKind::Env => bench::env::run(reset_seeds),
                BenchKind::Hmm => bench::hmm::run(),
                BenchKind::Ik => bench::ik::run(),
                BenchKind::Robot => bench::robot::run(),
                BenchKind::All => bench::all::run(!json, reset_seeds),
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
            // One line naming what is wrong (the error's chain, no backtrace), and exit code 2,
            // as clap's own usage errors.
            eprintln!("imitgym: error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::from(2)
        }
    }
}

/// `e` as an error of the file `path`: with the path in front unless the message names the
/// file already (so that every error about a user's file says which file).
pub(crate) fn in_file<E>(path: &std::path::Path, e: E) -> anyhow::Error
where
    E: std::error::Error + Send + Sync + 'static,
{
    let message = e.to_string();
    let named = path
        .file_name()
        .is_some_and(|n| message.contains(n.to_string_lossy().as_ref()));
    if named {
        anyhow::Error::new(e)
    } else {
        anyhow::Error::new(e).context(path.display().to_string())
    }
}

/// A bad command line: clap's help and version as clap prints them; any other error as one
/// line (clap's first: what is wrong and with which argument, without the usage that follows)
/// and exit code 2.
fn usage_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp
        | ErrorKind::DisplayVersion
        | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
        _ => {
            // clap's message, on one line: its first paragraph (a missing argument is named
            // on the lines after "not provided:"), without the usage and help that follow.
            let text = e.render().to_string();
            let line = text
                .lines()
                .skip_while(|l| l.trim().is_empty())
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect::<Vec<_>>()
                .join(" ");
            let line = if line.is_empty() {
                "bad arguments"
            } else {
                &line
            };
            eprintln!("imitgym: {line}");
            ExitCode::from(2)
        }
    }
}
