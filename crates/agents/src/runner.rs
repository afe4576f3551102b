//! Running one agent through one episode, and the record of it.

use std::time::Instant;

use imitgym_env::{
    Action, Agent, AgentError, Discovery, Env, EnvError, Invariant, Observation, PrivilegedAgent,
    Reproduction, ResetOptions, Score, StrategyKind,
};
use serde::{Deserialize, Serialize};

/// An agent of either kind, as the harness holds it.
pub enum AnyAgent {
    /// An agent under evaluation: it sees the observed episode only.
    Plain(Box<dyn Agent>),
    /// A reference agent that is given the ground truth and the simulator.
    Privileged(Box<dyn PrivilegedAgent>),
}

impl std::fmt::Debug for AnyAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.privileged() {
            "AnyAgent::Privileged"
        } else {
            "AnyAgent::Plain"
        })
    }
}

impl AnyAgent {
    /// Whether the agent reads the ground truth (its results are labelled so).
    pub fn privileged(&self) -> bool {
        matches!(self, AnyAgent::Privileged(_))
    }

    fn observe(&mut self, env: &Env, first: &Observation) -> Result<(), AgentError> {
        let observed = env.observed().ok_or("observe called before reset")?;
        match self {
            AnyAgent::Plain(a) => a.observe(observed, first),
            AnyAgent::Privileged(a) => {
                let truth = env.ground_truth().ok_or("observe called before reset")?;
                a.observe(observed, truth, env.simulation(), first)
            }
        }
    }

    fn act(&mut self, observation: &Observation) -> Result<Action, AgentError> {
        match self {
            AnyAgent::Plain(a) => a.act(observation),
            AnyAgent::Privileged(a) => a.act(observation),
        }
    }

    fn report(&self) -> Option<Discovery> {
        match self {
            AnyAgent::Plain(a) => a.report(),
            AnyAgent::Privileged(a) => a.report(),
        }
    }

    fn finish(&mut self, reproduction: &Reproduction) -> Result<(), AgentError> {
        match self {
            AnyAgent::Plain(a) => a.finish(reproduction),
            AnyAgent::Privileged(_) => Ok(()),
        }
    }
}

/// The record of one episode of one agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    /// The task id.
    pub task: String,
    /// The paper's level of the true strategy (1..4).
    pub level: u8,
    /// The episode's seed.
    pub seed: u64,
    /// The true strategy (for `discover`, the one drawn).
    pub true_strategy: Option<StrategyKind>,
    /// The true invariant.
    pub true_invariant: Option<Invariant>,
    /// The relocated reproduction layout was drawn afresh: the one reserved before the
    /// demonstrations turned out not to be clear of what was recorded (`GroundTruth::
    /// reproduction_layout_redrawn`).
    pub layout_redrawn: bool,
    /// What the agent reported (`None`: nothing).
    pub discovery: Option<Discovery>,
    /// Whether the report retrieves the true strategy and invariant.
    pub retrieved: bool,
    /// The reproduction's normalised error (percent; 100 when the agent failed).
    pub error_percent: f64,
    /// `error_percent <= SUCCESS_ERROR_PERCENT`.
    pub success: bool,
    /// The score and its named terms (`None` when the episode was not scored).
    pub score: Option<Score>,
    /// Control steps taken.
    pub steps: usize,
    /// Steps whose action lay outside the action space and was clipped into it by the env
    /// (a joint target beyond its range, a torque beyond its limit, a hand target off the
    /// reachable box): how often the agent asked for what the robot cannot do.
    pub clipped_steps: usize,
    /// The physics diverged.
    pub diverged: bool,
    /// Wall time of the episode (s), demonstrations excluded when they were cached.
    pub wall_time_s: f64,
    /// Why the episode failed, if it did: a demonstrator failure (the env's fault, left out of
    /// the aggregates) or an agent error (the agent's fault: scored 100 %, not retrieved).
    pub failure: Option<Failure>,
}

impl EpisodeRecord {
    /// The record of an episode of `task` (level `level`) with `seed` before it ran: nothing
    /// reported, nothing retrieved, 100 %, no score, no steps.
    pub(crate) fn unscored(task: &str, level: u8, seed: u64) -> Self {
        EpisodeRecord {
            task: task.to_string(),
            level,
            seed,
            true_strategy: None,
            true_invariant: None,
            layout_redrawn: false,
            discovery: None,
            retrieved: false,
            error_percent: 100.0,
            success: false,
            score: None,
            steps: 0,
            clipped_steps: 0,
            diverged: false,
            wall_time_s: 0.0,
            failure: None,
        }
    }
}

/// Why an episode did not run to its end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "message", rename_all = "snake_case")]
pub enum Failure {
    /// The demonstrator (or the env's reset) failed: the episode does not count.
    Demonstrator(String),
    /// The agent returned an error, a malformed action, or panicked.
    Agent(String),
    /// The env itself failed in the middle of the episode (its own error, or a panic: a bug of
    /// imitgym's, not the agent's doing): left out of the means, like a demonstrator failure.
    Env(String),
}

/// Resets `env` with `seed` and runs `agent` (called `name` in messages) to the end of the
/// episode. Never fails: a reset that fails, an agent error, a malformed action (wrong length,
/// NaN: named with the agent and the step), an agent's panic and the env's own panic (in
/// reset or in a step, named as the env's) are all recorded in the [`EpisodeRecord`]; the
/// next reset starts `env` afresh.
pub fn run_episode(
    env: &mut Env,
    agent: &mut AnyAgent,
    name: &str,
    seed: u64,
    options: ResetOptions,
) -> EpisodeRecord {
    let t0 = Instant::now();
    let mut record = EpisodeRecord::unscored(&env.spec().id, env.spec().strategy.level(), seed);
    let reset = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        env.reset(Some(seed), options)
    }));
    let first = match reset {
        Ok(Ok((first, _))) => first,
        Ok(Err(e)) => {
            record.failure = Some(Failure::Demonstrator(e.to_string()));
            record.wall_time_s = t0.elapsed().as_secs_f64();
            return record;
        }
        Err(p) => {
            record.failure = Some(Failure::Demonstrator(format!(
                "the env panicked in reset: {}",
                imitgym_env::panic_message(p.as_ref())
            )));
            record.wall_time_s = t0.elapsed().as_secs_f64();
            return record;
        }
    };
    if let Some(truth) = env.ground_truth() {
        record.true_strategy = Some(truth.strategy());
        record.true_invariant = Some(truth.invariant);
        record.layout_redrawn = truth.reproduction_layout_redrawn;
        record.level = truth.strategy().level();
    }
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        drive(env, agent, name, first, &mut record)
    }));
    let failure = match outcome {
        Ok(Ok(())) => None,
        Ok(Err(failure)) => Some(failure),
        Err(p) => Some(Failure::Agent(format!(
            "agent `{name}` panicked: {}",
            imitgym_env::panic_message(p.as_ref())
        ))),
    };
    if failure.is_none() {
        record.discovery = agent.report();
        record.retrieved = match (&record.discovery, &record.true_invariant) {
            (Some(d), Some(t)) => d.retrieves(t),
            _ => false,
        };
    }
    record.failure = failure;
    record.wall_time_s = t0.elapsed().as_secs_f64();
    record
}

fn drive(
    env: &mut Env,
    agent: &mut AnyAgent,
    name: &str,
    first: Observation,
    record: &mut EpisodeRecord,
) -> Result<(), Failure> {
    agent.observe(env, &first).map_err(|e| {
        Failure::Agent(format!(
            "agent `{name}` failed to observe the demonstrations: {e}"
        ))
    })?;
    let mut obs = first;
    let space = env.action_space();
    loop {
        let step_no = record.steps;
        let action = agent
            .act(&obs)
            .map_err(|e| Failure::Agent(format!("agent `{name}` failed at step {step_no}: {e}")))?;
        if action.mode() == env.action_mode() && !space.contains(action.values()) {
            record.clipped_steps += 1;
        }
        // The env's own panic is caught here, so that it is not blamed on the agent.
        let step = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| env.step(&action)))
            .map_err(|p| {
                Failure::Env(format!(
                    "the env panicked at step {step_no} of agent `{name}`: {}",
                    imitgym_env::panic_message(p.as_ref())
                ))
            })?;
        let step = step.map_err(|e| match e {
            EnvError::ActionLength { .. }
            | EnvError::ActionNotFinite { .. }
            | EnvError::ActionMode { .. } => Failure::Agent(format!(
                "agent `{name}` sent a bad action at step {step_no}: {e}"
            )),
            other => Failure::Env(format!(
                "the env failed at step {step_no} of agent `{name}`: {other}"
            )),
        })?;
        record.steps += 1;
        obs = step.observation;
        if step.terminated || step.truncated {
            record.diverged = step.info.diverged;
            if let Some(score) = step.info.score {
                record.error_percent = score.error_percent;
                record.success = score.success;
                record.score = Some(score);
            }
            if let Some(reproduction) = &step.info.reproduction {
                agent.finish(reproduction).map_err(|e| {
                    Failure::Agent(format!(
                        "agent `{name}` failed to finish after step {step_no}: {e}"
                    ))
                })?;
            }
            return Ok(());
        }
    }
}
