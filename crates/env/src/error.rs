//! The crate's error type.

use imitgym_sim::{ReachError, SimError};

/// Everything that can go wrong in `imitgym-env`, with the offending value named.
///
/// Each kind of mistake is its own variant with structured fields, so that a caller (the Python
/// layer, say) can map it one-to-one onto its own exceptions. Numerical outcomes (a diverged
/// physics step, a failed reproduction) are not errors: they are reported in `Ok` values.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
    /// The on-disk demonstration cache's directory could not be listed or cleared (a reset
    /// never fails for the cache: a failed read is a miss, a failed write is counted).
    #[error("demonstration cache {dir}: {reason}")]
    Cache {
        /// The cache directory.
        dir: std::path::PathBuf,
        /// What failed.
        reason: String,
    },
    /// No built-in task has this id, and it is not a readable TOML file.
    #[error("unknown task `{id}` (built-in tasks: {known})")]
    UnknownTask {
        /// What was asked for.
        id: String,
        /// The built-in ids, comma-separated.
        known: String,
    },
    /// A task file is not valid TOML or does not describe a task.
    #[error("task file {source_name}: {message}")]
    TaskSpec {
        /// The file (or `builtin:<id>`).
        source_name: String,
        /// The parser's message, with line, column and key.
        message: String,
    },
    /// An action with the wrong number of values for its mode.
    #[error("a {mode} action has {expected} values, got {got}")]
    ActionLength {
        /// The action mode.
        mode: &'static str,
        /// Values the mode takes.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// An action with a NaN or infinite value.
    #[error("action[{index}] is {value}: actions must be finite")]
    ActionNotFinite {
        /// Position of the first non-finite value in the flat action.
        index: usize,
        /// The value.
        value: f64,
    },
    /// An action of another mode than the env's.
    #[error("a {got} action sent to an env in {expected} mode")]
    ActionMode {
        /// The env's mode.
        expected: &'static str,
        /// The action's mode.
        got: &'static str,
    },
    /// A batch of actions of the wrong size for a vector env.
    #[error("{got} actions for {expected} envs")]
    BatchSize {
        /// Number of sub-envs.
        expected: usize,
        /// Actions given.
        got: usize,
    },
    /// An option is unknown or out of range.
    #[error("bad option `{name}` = {value}: {allowed}")]
    Option {
        /// The option.
        name: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// `step` was called before `reset`, or after the episode ended.
    #[error("step() called {when}: call reset() first")]
    NotRunning {
        /// `before reset` or `after the episode ended`.
        when: &'static str,
    },
    /// The demonstrator could not perform the task for this seed after its retries.
    #[error("the demonstrator failed on task `{task}`, seed {seed}: {what}")]
    Demonstrator {
        /// The task id (empty when the demonstrator was driven directly, not by an env).
        task: String,
        /// The episode's seed (0 when driven directly).
        seed: u64,
        /// What it tried and why it failed.
        what: String,
    },
    /// A vector env's sub-env panicked while resetting, and again once made anew.
    #[error("sub-env {index} panicked twice in a row while resetting: {message}")]
    SubEnvPanicked {
        /// The sub-env's index in the batch.
        index: usize,
        /// The panic's message.
        message: String,
    },
    /// A worker thread (of a vector env or of the benchmark harness) panicked.
    #[error("worker thread {worker} panicked: {message}")]
    WorkerPanicked {
        /// The worker's number.
        worker: usize,
        /// The panic's message.
        message: String,
    },
    /// A simulator error.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The imitator's URDF could not be made into a robot.
    #[error(transparent)]
    Robot(#[from] imitgym_robot::RobotError),
    /// The task asks for what the imitator cannot do (two hands of a one-armed robot), or
    /// what imitgym does not do yet with it.
    #[error("task `{task}` with imitator `{imitator}`: {reason}")]
    NotApplicable {
        /// The task id.
        task: String,
        /// The imitator's name.
        imitator: String,
        /// Why.
        reason: String,
    },
    /// A planning error of the reach primitive.
    #[error(transparent)]
    Reach(#[from] ReachError),
    /// An IK error.
    #[error(transparent)]
    Ik(#[from] imitgym_ik::IkError),
    /// Writing an export failed; nothing half-written is left at `path`.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The destination.
        path: std::path::PathBuf,
        /// What failed.
        reason: String,
    },
    /// Reading demonstrations from a file failed: which file, which array, and why.
    #[error("cannot read {path}{}: {reason}", key.as_ref().map(|k| format!(", array `{k}`")).unwrap_or_default())]
    Read {
        /// The file.
        path: std::path::PathBuf,
        /// The array at fault, if one is.
        key: Option<String>,
        /// What is wrong.
        reason: String,
    },
}

impl EnvError {
    /// A demonstrator failure outside an episode (the env fills in the task and seed).
    pub(crate) fn demonstrator(what: impl Into<String>) -> Self {
        EnvError::Demonstrator {
            task: String::new(),
            seed: 0,
            what: what.into(),
        }
    }

    /// This error, with the task and seed of the episode it happened in (for demonstrator
    /// failures; other errors are returned as they are).
    pub(crate) fn in_episode(self, task: &str, seed: u64) -> Self {
        match self {
            EnvError::Demonstrator { what, .. } => EnvError::Demonstrator {
                task: task.to_string(),
                seed,
                what,
            },
            other => other,
        }
    }
}

/// The message of a caught panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}
