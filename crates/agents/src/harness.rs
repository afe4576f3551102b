//! The benchmark harness: any agents × tasks × seeds → a [`Report`].

use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use imitgym_env::{ActionMode, Env, EnvConfig, ImitatorSetting, ResetOptions, TaskSpec, sub_seed};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::HarnessError;
use crate::registry::{AgentContext, AgentSpec};
use crate::runner::{EpisodeRecord, Failure, run_episode};

/// One unit's records: (privileged, record) per agent, in agent order.
type Row = Vec<(bool, EpisodeRecord)>;

/// How to run a benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchmarkOptions {
    /// The benchmark's seed: trial k of every task has seed [`episode_seed`]`(seed, k)`.
    pub seed: u64,
    /// Trials (episodes) per task and agent.
    pub trials: usize,
    /// The first trial's number: the run covers trials `first_trial .. first_trial + trials`
    /// (0 for a whole benchmark; a distributed run gives each part its own range and joins
    /// the parts with [`Report::merge`]).
    pub first_trial: usize,
    /// Worker threads (0: one per core). Results do not depend on it.
    pub workers: usize,
    /// Reset options of every episode (the task's reproduction layout by default).
    pub reset: ResetOptions,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// The robot that reproduces (the DB humanoid by default).
    pub imitator: ImitatorSetting,
    /// The envs' action mode (`joint_position` by default; the paper's agent drives imitators
    /// other than the DB humanoid in `hand_targets`).
    pub action_mode: ActionMode,
    /// Stops the run when set from another thread (a Python caller's Ctrl-C): the workers take
    /// no new episode, and [`benchmark`] returns [`HarnessError::Cancelled`].
    pub cancel: Cancel,
}

/// A flag that cancels a [`benchmark`] run; clones share it.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// Asks the run to stop after the episodes under way.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// Two flags are equal when they are the same flag.
impl PartialEq for Cancel {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Default for BenchmarkOptions {
    fn default() -> Self {
        BenchmarkOptions {
            seed: 0,
            trials: 10,
            first_trial: 0,
            workers: 0,
            reset: ResetOptions::default(),
            progress: true,
            imitator: ImitatorSetting::Db,
            action_mode: ActionMode::JointPosition,
            cancel: Cancel::default(),
        }
    }
}

/// The seed of trial `trial` under the benchmark seed `seed` (the same for every task).
pub fn episode_seed(seed: u64, trial: usize) -> u64 {
    sub_seed(seed, 0, trial as u64)
}

/// One agent's results on one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AgentSummary {
    /// The agent read the ground truth: its numbers are a ceiling, not a result.
    pub privileged: bool,
    /// Mean reproduction error over the scored episodes (percent; `None` if none was scored).
    pub reproduction_error_percent: Option<f64>,
    /// Share of scored episodes whose reported strategy or invariant was wrong, or missing
    /// (percent).
    pub retrieval_error_percent: Option<f64>,
    /// Share of scored episodes with an error of at most 10 % (0..1).
    pub success_rate: Option<f64>,
    /// Episodes that counted (all but those whose demonstrations or env failed).
    pub scored_episodes: usize,
    /// Episodes whose demonstrations (or reset) failed: recorded, left out of the means.
    pub demonstrator_failures: usize,
    /// Episodes in which the env itself failed mid-episode (its error or panic, not the
    /// agent's doing): recorded, left out of the means.
    #[serde(default)]
    pub env_failures: usize,
    /// Episodes in which the agent failed (error, bad action, panic): scored 100 %.
    pub agent_failures: usize,
    /// Scored episodes in which at least one action was clipped into the action space
    /// ([`EpisodeRecord::clipped_steps`]).
    pub clipped_episodes: usize,
    /// Every episode, in trial order.
    pub episodes: Vec<EpisodeRecord>,
}

impl AgentSummary {
    pub(crate) fn of(privileged: bool, episodes: Vec<EpisodeRecord>) -> Self {
        let scored: Vec<&EpisodeRecord> = episodes
            .iter()
            .filter(|e| !matches!(e.failure, Some(Failure::Demonstrator(_) | Failure::Env(_))))
            .collect();
        let env_failures = episodes
            .iter()
            .filter(|e| matches!(e.failure, Some(Failure::Env(_))))
            .count();
        let n = scored.len();
        let (reproduction, retrieval, success) = means(&scored);
        AgentSummary {
            privileged,
            reproduction_error_percent: reproduction,
            retrieval_error_percent: retrieval,
            success_rate: success,
            scored_episodes: n,
            demonstrator_failures: episodes.len() - n - env_failures,
            env_failures,
            agent_failures: scored
                .iter()
                .filter(|e| matches!(e.failure, Some(Failure::Agent(_))))
                .count(),
            clipped_episodes: scored.iter().filter(|e| e.clipped_steps > 0).count(),
            episodes,
        }
    }
}

/// Over `episodes`: the mean reproduction error (%), the retrieval error (% retrieved wrongly
/// or not at all) and the success rate (0..1); `None` without episodes.
pub(crate) fn means(episodes: &[&EpisodeRecord]) -> (Option<f64>, Option<f64>, Option<f64>) {
    let n = episodes.len();
    let mean = |f: &dyn Fn(&EpisodeRecord) -> f64| {
        (n > 0).then(|| episodes.iter().map(|e| f(e)).sum::<f64>() / n as f64)
    };
    (
        mean(&|e| e.error_percent),
        mean(&|e| if e.retrieved { 0.0 } else { 100.0 }),
        mean(&|e| f64::from(u8::from(e.success))),
    )
}

/// One task's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskReport {
    /// The paper's level (0 for `discover`).
    pub level: u8,
    /// Per agent, by name.
    pub agents: BTreeMap<String, AgentSummary>,
}

/// A benchmark's results: `{"seed", "trials", "tasks": {task: {"level", "agents": {agent:
/// {"privileged", "reproduction_error_percent", "retrieval_error_percent", "success_rate",
/// "episodes": [...]}}}}}`, the shape Table 1's JSON uses too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The benchmark seed.
    pub seed: u64,
    /// Trials per task and agent.
    pub trials: usize,
    /// The number of the first trial (0 unless this is a part of a distributed run).
    #[serde(default)]
    pub first_trial: usize,
    /// Worker threads used.
    pub workers: usize,
    /// Wall time of the whole run (s).
    pub wall_time_s: f64,
    /// Per task, by id.
    pub tasks: BTreeMap<String, TaskReport>,
}

impl Report {
    /// The summary of `agent` on `task`.
    pub fn summary(&self, task: &str, agent: &str) -> Option<&AgentSummary> {
        self.tasks.get(task)?.agents.get(agent)
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a report serialises")
    }

    /// Writes the JSON to `path` through a temporary file and a rename.
    pub fn write_json(&self, path: &Path) -> Result<(), HarnessError> {
        write_atomically(path, self.to_json())
    }

    /// A report read back from its JSON ([`Report::to_json`]).
    ///
    /// # Errors
    /// [`HarnessError::Parse`] with serde's message (what, where).
    pub fn from_json(json: &str) -> Result<Self, HarnessError> {
        serde_json::from_str(json).map_err(|e| HarnessError::Parse {
            what: "a benchmark report",
            reason: e.to_string(),
        })
    }

    /// Joins the reports of parts of one benchmark (same seed and agents, each part some
    /// tasks and a range of trials, as [`BenchmarkOptions::first_trial`] sets) into the report
    /// of the whole: each task's episodes in trial order, the summaries computed again from
    /// them, exactly as one run of [`benchmark`] over all the trials gives (every record depends
    /// only on its task, seed and agent). `workers` and `wall_time_s` are the whole run's.
    ///
    /// # Errors
    /// [`HarnessError::Option`] if the parts differ in seed or agents, or a task's trials do
    /// not cover `0 .. trials` exactly once, or the tasks have different trial counts.
    pub fn merge(
        parts: Vec<Report>,
        workers: usize,
        wall_time_s: f64,
    ) -> Result<Self, HarnessError> {
        let bad = |value: String, allowed: &str| HarnessError::Option {
            name: "parts",
            value,
            allowed: allowed.to_string(),
        };
        let Some(seed) = parts.first().map(|p| p.seed) else {
            return Err(bad("[]".into(), "at least one part"));
        };
        if let Some(p) = parts.iter().find(|p| p.seed != seed) {
            return Err(bad(
                format!("seeds {seed} and {}", p.seed),
                "one benchmark seed",
            ));
        }
        // task -> (first_trial, trials, per-agent summaries)
        let mut by_task: BTreeMap<String, Vec<(usize, usize, TaskReport)>> = BTreeMap::new();
        for p in parts {
            for (task, report) in p.tasks {
                by_task
                    .entry(task)
                    .or_default()
                    .push((p.first_trial, p.trials, report));
            }
        }
        let mut trials = None;
        let mut tasks = BTreeMap::new();
        for (task, mut pieces) in by_task {
            pieces.sort_by_key(|(first, _, _)| *first);
            let mut next = 0;
            for (first, n, _) in &pieces {
                if *first != next {
                    return Err(bad(
                        format!("task {task}: a part starting at trial {first}, expected {next}"),
                        "parts whose trials cover 0..trials once",
                    ));
                }
                next += n;
            }
            if *trials.get_or_insert(next) != next {
                return Err(bad(
                    format!(
                        "task {task} has {next} trials, another {}",
                        trials.unwrap_or(0)
                    ),
                    "the same number of trials for every task",
                ));
            }
            let level = pieces[0].2.level;
            let names: Vec<String> = pieces[0].2.agents.keys().cloned().collect();
            let mut agents = BTreeMap::new();
            for name in names {
                let mut privileged = false;
                let mut episodes = Vec::with_capacity(next);
                for (_, _, piece) in &mut pieces {
                    let Some(summary) = piece.agents.remove(&name) else {
                        return Err(bad(
                            format!("task {task}: agent {name} missing from a part"),
                            "the same agents in every part",
                        ));
                    };
                    privileged |= summary.privileged;
                    episodes.extend(summary.episodes);
                }
                agents.insert(name, AgentSummary::of(privileged, episodes));
            }
            if let Some((_, _, extra)) = pieces.iter().find(|(_, _, p)| !p.agents.is_empty()) {
                return Err(bad(
                    format!(
                        "task {task}: agents {:?} in only some parts",
                        extra.agents.keys()
                    ),
                    "the same agents in every part",
                ));
            }
            tasks.insert(task, TaskReport { level, agents });
        }
        Ok(Report {
            seed,
            trials: trials.unwrap_or(0),
            first_trial: 0,
            workers,
            wall_time_s,
            tasks,
        })
    }
}

/// Writes `contents` to `path` through a temporary file beside it and a rename, so that a
/// reader never sees a half-written file and an earlier one survives a failed write.
///
/// # Errors
/// [`HarnessError::Write`] naming the file (the temporary file is removed).
pub fn write_atomically(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), HarnessError> {
    imitgym_sim::write_atomically(path, contents).map_err(|e| HarnessError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}

/// Runs every agent on every task for `options.trials` seeded episodes and gathers a [`Report`].
///
/// The unit of work is one (task, trial): a worker resets its env of that task with the trial's
/// seed once, then runs each agent in turn on the same episode (the demonstrations are computed
/// once and reused from the env's cache, the reproduction scene is rebuilt identically for
/// each agent), each agent made fresh by its factory. Workers take units in order from a shared
/// counter; every record depends only on its task, seed and agent, never on which worker ran it
/// or when (`tests/harness.rs` compares 1 and 2 workers). A demonstrator failure, an agent
/// error or an agent's panic is recorded in its episode's record; the run goes on.
pub fn benchmark(
    agents: &[AgentSpec],
    tasks: &[String],
    options: &BenchmarkOptions,
) -> Result<Report, HarnessError> {
    if options.trials == 0 {
        return Err(HarnessError::Option {
            name: "trials",
            value: "0".into(),
            allowed: "at least 1".into(),
        });
    }
    if agents.is_empty() || tasks.is_empty() {
        return Err(HarnessError::Option {
            name: if agents.is_empty() { "agents" } else { "tasks" },
            value: "[]".into(),
            allowed: "at least one".into(),
        });
    }
    let specs: Vec<TaskSpec> = tasks
        .iter()
        .map(|t| TaskSpec::load(t))
        .collect::<Result<_, _>>()?;
    let t0 = Instant::now();
    let units = tasks.len() * options.trials;
    let first_trial = options.first_trial;
    let workers = match options.workers {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        w => w,
    }
    .clamp(1, units);
    let bar = if options.progress {
        ProgressBar::with_draw_target(Some(units as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} {bar:30} {pos}/{len} episodes ({msg}) eta {eta}",
        )
        .expect("a valid template"),
    );
    let next = AtomicUsize::new(0);
    // results[unit] = (privileged flag, record) per agent, in agent order.
    let results: Mutex<Vec<Option<Row>>> = Mutex::new(vec![None; units]);
    let first_error: Mutex<Option<HarnessError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                let mut envs: HashMap<usize, Env> = HashMap::new();
                loop {
                    if options.cancel.is_cancelled() {
                        break;
                    }
                    let unit = next.fetch_add(1, Ordering::Relaxed);
                    if unit >= units {
                        break;
                    }
                    let (task, trial) = (unit / options.trials, unit % options.trials);
                    if let std::collections::hash_map::Entry::Vacant(v) = envs.entry(task) {
                        let config = EnvConfig {
                            action_mode: options.action_mode,
                            imitator: options.imitator.clone(),
                            ..EnvConfig::new(&tasks[task])
                        };
                        match Env::new(&config) {
                            Ok(env) => {
                                v.insert(env);
                            }
                            Err(e) => {
                                first_error
                                    .lock()
                                    .expect("not poisoned")
                                    .get_or_insert(e.into());
                                break;
                            }
                        }
                    }
                    let env = envs.get_mut(&task).expect("made above");
                    let seed = episode_seed(options.seed, first_trial + trial);
                    let mut row = Vec::with_capacity(agents.len());
                    for spec in agents {
                        let cx = AgentContext {
                            scene: env.scene(),
                            trial: first_trial + trial,
                        };
                        let made = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                            (spec.factory)(&cx)
                        }));
                        let record = match made {
                            Ok(Ok(mut agent)) => {
                                let privileged = agent.privileged();
                                let r =
                                    run_episode(env, &mut agent, &spec.name, seed, options.reset);
                                (privileged, r)
                            }
                            Ok(Err(e)) => (
                                false,
                                failed(&specs[task], seed, &spec.name, &e.to_string()),
                            ),
                            Err(p) => (
                                false,
                                failed(
                                    &specs[task],
                                    seed,
                                    &spec.name,
                                    &format!(
                                        "panicked: {}",
                                        imitgym_env::panic_message(p.as_ref())
                                    ),
                                ),
                            ),
                        };
                        row.push(record);
                    }
                    results.lock().expect("not poisoned")[unit] = Some(row);
                    bar.set_message(tasks[task].clone());
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = first_error.into_inner().expect("not poisoned") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("not poisoned");
    let done = results.iter().filter(|r| r.is_some()).count();
    if done < units && options.cancel.is_cancelled() {
        return Err(HarnessError::Cancelled { done, units });
    }
    let mut report = Report {
        seed: options.seed,
        trials: options.trials,
        first_trial,
        workers,
        wall_time_s: 0.0,
        tasks: BTreeMap::new(),
    };
    for (t, task) in tasks.iter().enumerate() {
        let mut per_agent: Vec<(bool, Vec<EpisodeRecord>)> =
            vec![(false, Vec::new()); agents.len()];
        for trial in 0..options.trials {
            let row = results[t * options.trials + trial]
                .take()
                .expect("every unit ran");
            for (a, (privileged, record)) in row.into_iter().enumerate() {
                per_agent[a].0 |= privileged;
                per_agent[a].1.push(record);
            }
        }
        let agents_report = agents
            .iter()
            .zip(per_agent)
            .map(|(spec, (p, eps))| (spec.name.clone(), AgentSummary::of(p, eps)))
            .collect();
        report.tasks.insert(
            task.clone(),
            TaskReport {
                level: specs[t].level,
                agents: agents_report,
            },
        );
    }
    report.wall_time_s = t0.elapsed().as_secs_f64();
    Ok(report)
}

/// The record of an episode whose agent could not even be made.
fn failed(spec: &TaskSpec, seed: u64, agent: &str, why: &str) -> EpisodeRecord {
    EpisodeRecord {
        failure: Some(Failure::Agent(format!(
            "agent `{agent}` could not be made: {why}"
        ))),
        ..EpisodeRecord::unscored(&spec.id, spec.strategy.level(), seed)
    }
}
