//! `imitgym bench agents`: the reference agents (or some) on the tasks (or some), scored by the
//! harness; the report as JSON on stdout and a table on stderr.

use imitgym_agents::{
    AgentSpec, BenchmarkOptions, REFERENCE_AGENTS, Report, benchmark, reference_agent,
};
use imitgym_env::TaskSpec;
use serde_json::{Value, json};

/// What to run.
#[derive(Debug, Clone)]
pub struct Args {
    /// Task ids (empty: every built-in task).
    pub tasks: Vec<String>,
    /// Agent names (empty: the reference agents).
    pub agents: Vec<String>,
    /// Trials per task.
    pub trials: usize,
    /// Benchmark seed.
    pub seed: u64,
    /// Worker threads (0: one per core).
    pub workers: usize,
    /// Also run on one worker first and report the speed-up (the records must agree).
    pub speedup: bool,
    /// Print only the JSON (no table, no progress bar).
    pub quiet: bool,
}

/// `tasks`, or every built-in task when it is empty.
pub fn tasks_or_builtin(tasks: &[String]) -> Vec<String> {
    if tasks.is_empty() {
        TaskSpec::builtin_ids()
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        tasks.to_vec()
    }
}

/// The agents called `names` (`default()` when empty): their names and specs.
///
/// # Errors
/// An unknown name.
pub fn agents_or(
    names: &[String],
    default: impl FnOnce() -> Vec<String>,
) -> anyhow::Result<(Vec<String>, Vec<AgentSpec>)> {
    let names = if names.is_empty() {
        default()
    } else {
        names.to_vec()
    };
    let agents = names
        .iter()
        .map(|n| reference_agent(n))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((names, agents))
}

/// Runs the benchmark.
pub fn run(args: &Args) -> anyhow::Result<Value> {
    let tasks = tasks_or_builtin(&args.tasks);
    let (names, agents) = agents_or(&args.agents, || {
        REFERENCE_AGENTS.iter().map(|s| s.to_string()).collect()
    })?;
    let options = BenchmarkOptions {
        seed: args.seed,
        trials: args.trials,
        workers: args.workers,
        progress: !args.quiet,
        ..BenchmarkOptions::default()
    };
    let single = if args.speedup {
        Some(benchmark(
            &agents,
            &tasks,
            &BenchmarkOptions {
                workers: 1,
                ..options.clone()
            },
        )?)
    } else {
        None
    };
    let report = benchmark(&agents, &tasks, &options)?;
    if !args.quiet {
        eprint!("{}", table(&report, &tasks, &names));
    }
    let mut value = serde_json::to_value(&report)?;
    if let Some(single) = single {
        let same = without_times(&single) == without_times(&report);
        value["speedup"] = json!({
            "one_worker_wall_time_s": single.wall_time_s,
            "workers": report.workers,
            "wall_time_s": report.wall_time_s,
            "speedup": single.wall_time_s / report.wall_time_s,
            "records_identical": same,
        });
        if !same {
            anyhow::bail!("the records of 1 and {} workers differ", report.workers);
        }
    }
    Ok(value)
}

/// The report's JSON with every wall time removed, for comparing runs.
fn without_times(report: &Report) -> Value {
    fn strip(v: &mut Value) {
        match v {
            Value::Object(m) => {
                m.remove("wall_time_s");
                m.remove("workers");
                m.values_mut().for_each(strip);
            }
            Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v = serde_json::to_value(report).expect("a report serialises");
    strip(&mut v);
    v
}

/// A table of the report: per task, per agent, reproduction error, retrieval error, success,
/// failures, and the episodes with an action clipped into the action space.
pub fn table(report: &Report, tasks: &[String], agents: &[String]) -> String {
    let pct = |x: Option<f64>| x.map_or("   -".to_string(), |v| format!("{v:5.1}"));
    let mut out = String::from(
        "| task | level | agent | reproduction error (%) | retrieval error (%) | success | failures | clipped |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for t in tasks {
        let Some(tr) = report.tasks.get(t) else {
            continue;
        };
        for a in agents {
            let Some(s) = tr.agents.get(a) else { continue };
            out += &format!(
                "| {t} | {} | {a}{} | {} | {} | {} | {} | {} |\n",
                tr.level,
                if s.privileged { " (privileged)" } else { "" },
                pct(s.reproduction_error_percent),
                pct(s.retrieval_error_percent),
                s.success_rate
                    .map_or("-".to_string(), |v| format!("{:.0} %", 100.0 * v)),
                s.demonstrator_failures + s.env_failures + s.agent_failures,
                s.clipped_episodes,
            );
        }
    }
    out += &format!(
        "\n{} trials per task, seed {}, {} workers, {:.1} s\n",
        report.trials, report.seed, report.workers, report.wall_time_s
    );
    out
}
