//! The crate's error type.

use imitgym_sim::{ReachError, SimError};

/// Everything that can go wrong in `imitgym-env`, with the offending value named.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EnvError {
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
    /// An action of the wrong length, mode or content.
    #[error("bad action: {reason}")]
    Action {
        /// What is wrong.
        reason: String,
    },
    /// An option passed to `reset` is unknown or out of range.
    #[error("bad option `{name}`: {reason}")]
    Option {
        /// The option.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// `step` was called before `reset`, or after the episode ended.
    #[error("step() called {when}: call reset() first")]
    NotRunning {
        /// `before reset` or `after the episode ended`.
        when: &'static str,
    },
    /// The demonstrator could not perform the task in this layout after its retries.
    #[error("the demonstrator could not perform {what}: {reason}")]
    Demonstrator {
        /// What it tried.
        what: String,
        /// Why it failed.
        reason: String,
    },
    /// A simulator error.
    #[error(transparent)]
    Sim(#[from] SimError),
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
}
