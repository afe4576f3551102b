//! Rust errors as the exception classes of `imitgym.errors`, and panics caught at the boundary.

use std::panic::{AssertUnwindSafe, catch_unwind};

use imitgym_agents::HarnessError;
use imitgym_env::{EnvError, panic_message};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyType;

/// The exception class called `name` in `imitgym.errors` (defined in Python so that classes
/// can also derive from `ValueError`, `OSError` and gymnasium's errors).
fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyType>> {
    static MODULE: PyOnceLock<Py<PyModule>> = PyOnceLock::new();
    let module =
        MODULE.get_or_try_init(py, || PyResult::Ok(py.import("imitgym.errors")?.unbind()))?;
    Ok(module.bind(py).getattr(name)?.cast_into()?)
}

/// An exception of class `name` with `message`; if the class cannot be found (the extension
/// imported without its package), a `RuntimeError` that says so.
pub fn raise(name: &str, message: String) -> PyErr {
    Python::attach(|py| match class(py, name) {
        Ok(ty) => PyErr::from_type(ty, message),
        Err(e) => pyo3::exceptions::PyRuntimeError::new_err(format!(
            "{message} (and imitgym.errors.{name} is not importable: {e})"
        )),
    })
}

/// The class of `imitgym.errors` that an env error maps to.
fn env_class(e: &EnvError) -> &'static str {
    match e {
        EnvError::UnknownTask { .. } => "UnknownTaskError",
        EnvError::TaskSpec { .. } => "TaskSpecError",
        EnvError::ActionLength { .. }
        | EnvError::ActionNotFinite { .. }
        | EnvError::ActionMode { .. }
        | EnvError::BatchSize { .. } => "ActionError",
        EnvError::Option { .. } => "OptionError",
        EnvError::NotRunning { .. } => "ResetNeeded",
        EnvError::Demonstrator { .. } => "DemonstratorError",
        EnvError::Cache { .. } | EnvError::Write { .. } | EnvError::Read { .. } => "FileError",
        EnvError::WorkerPanicked { .. } | EnvError::SubEnvPanicked { .. } => "InternalError",
        EnvError::Sim(imitgym_sim::SimError::Render { .. }) => "RenderError",
        // What a caller asks `render` for: a camera the model lacks, a frame beyond its
        // offscreen buffer, an unknown profile; a bad `IMITGYM_GL` is the renderer's set-up.
        EnvError::Sim(imitgym_sim::SimError::UnknownCamera { .. })
        | EnvError::Sim(imitgym_sim::SimError::OutOfRange {
            what: "frame size" | "render profile",
            ..
        }) => "OptionError",
        EnvError::Sim(imitgym_sim::SimError::OutOfRange {
            what: "IMITGYM_GL", ..
        }) => "RenderError",
        EnvError::Robot(_) => "RobotError",
        EnvError::NotApplicable { .. } => "OptionError",
        _ => "SimulationError",
    }
}

/// An env error as its Python exception.
pub fn env_err(e: EnvError) -> PyErr {
    raise(env_class(&e), e.to_string())
}

/// A harness error as its Python exception.
pub fn harness_err(e: HarnessError) -> PyErr {
    let name = match &e {
        HarnessError::Env(inner) => env_class(inner),
        HarnessError::UnknownAgent { .. } => "UnknownAgentError",
        HarnessError::Option { .. } => "OptionError",
        HarnessError::Parse { .. } => "ReportError",
        HarnessError::Write { .. } => "FileError",
        _ => "BenchmarkError",
    };
    raise(name, e.to_string())
}

/// Runs `f`, turning a Rust panic into `imitgym.errors.InternalError` (pyo3 would raise its
/// `PanicException`, which derives from `BaseException` and escapes `except Exception`).
pub fn guard<T>(what: &str, f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|p| {
        Err(raise(
            "InternalError",
            format!(
                "imitgym panicked in {what}: {} (please report this)",
                panic_message(p.as_ref())
            ),
        ))
    })
}
