//! `imitgym table1`: the paper's Table 1 reproduced — the paper's agent and the reference
//! agents on every task, pooled by level of imitation, beside the paper's numbers.

use std::path::Path;

use imitgym_agents::paper::PaperAgent;
use imitgym_agents::{BenchmarkOptions, Table1, TableIk, run_table1, table1_agents, with_ik};
use imitgym_env::{ImitatorSetting, TaskSpec, task_applicable};

/// What to run.
#[derive(Debug, Clone)]
pub struct Args {
    /// Task ids (empty: every built-in task).
    pub tasks: Vec<String>,
    /// Agent names (empty: [`table1_agents`], the paper's agent, its best level 4 and the
    /// reference agents).
    pub agents: Vec<String>,
    /// Trials per task.
    pub trials: usize,
    /// Benchmark seed.
    pub seed: u64,
    /// Worker threads (0: one per core).
    pub workers: usize,
    /// Print the JSON on stdout instead of the Markdown table (and no progress bar).
    pub json: bool,
    /// Also write the JSON here (atomically).
    pub out: Option<std::path::PathBuf>,
    /// The IK of the paper's agents.
    pub ik: TableIk,
    /// The robot that reproduces.
    pub imitator: ImitatorSetting,
}

/// The built-in tasks an imitator of `hands` hands can be scored on
/// ([`imitgym_env::task_applicable`]).
fn tasks_for(hands: usize) -> anyhow::Result<Vec<String>> {
    let mut tasks = Vec::new();
    for id in TaskSpec::builtin_ids() {
        if task_applicable(TaskSpec::load(id)?.strategy, hands).is_ok() {
            tasks.push(id.to_string());
        }
    }
    Ok(tasks)
}

/// Runs the benchmark and pools it into Table 1: the agents' names (in column order) and the
/// table.
pub fn measure(args: &Args) -> anyhow::Result<(Vec<String>, Table1)> {
    let tasks = match &args.imitator {
        ImitatorSetting::Urdf { options, .. } if args.tasks.is_empty() => {
            tasks_for(options.hands.len())?
        }
        _ => crate::bench::agents::tasks_or_builtin(&args.tasks),
    };
    let urdf = matches!(args.imitator, ImitatorSetting::Urdf { .. });
    let names = match (args.agents.is_empty(), urdf) {
        (false, _) => args.agents.clone(),
        // The reference agents act on the DB humanoid's joints.
        (true, true) => vec!["paper".to_string()],
        (true, false) => table1_agents(),
    };
    let (names, agents) = crate::bench::agents::agents_or(&with_ik(&names, args.ik), Vec::new)?;
    let table = run_table1(
        &agents,
        &tasks,
        &BenchmarkOptions {
            seed: args.seed,
            trials: args.trials,
            workers: args.workers,
            progress: !args.json,
            imitator: args.imitator.clone(),
            action_mode: PaperAgent::action_mode_for(&args.imitator),
            ..BenchmarkOptions::default()
        },
    )?;
    Ok((names, table))
}

/// Runs the benchmark and prints Table 1.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let (names, table) = measure(args)?;
    if let Some(out) = &args.out {
        table.write_json(out)?;
    }
    if args.json {
        println!("{}", table.to_json());
    } else {
        print!("{}", table.markdown(&names));
        if let Some(out) = &args.out {
            println!("every episode's record: {}", Path::new(out).display());
        }
    }
    Ok(())
}
