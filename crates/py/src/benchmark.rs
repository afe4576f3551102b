//! `imitgym._core.benchmark` and `merge_reports`: the Rust harness over Rust agents (by name)
//! and Python agents (through [`PyAgent`]), reports as JSON text.

use imitgym_agents::paper::PaperAgent;
use imitgym_agents::{
    AgentSpec, AnyAgent, BenchmarkOptions, Report, Table1, benchmark as run, reference_agent,
};
use imitgym_env::{
    Action, ActionMode, Agent, AgentError, Discovery, Observation, Observed, Reproduction,
};
use numpy::PyArrayMethods;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyList;

use crate::convert;
use crate::env::{imitator_setting, reset_options};
use crate::errors::{env_err, guard, harness_err, raise};
use imitgym_env::CacheSetting;
use std::path::PathBuf;

/// A Python object with `observe(observed)`, `act(observation)`, `report()` (and optionally
/// `finish(reproduction)`) as an [`Agent`]: each call takes the GIL, converts (the observed
/// view and the reproduction in the shapes `ImitgymEnv` gives, see [`PythonShapes`]), and
/// calls.
struct PyAgent {
    object: Py<PyAny>,
    mode: ActionMode,
    /// The imitator's joints and hands, from the observed view.
    dims: (usize, usize),
    discovery: Option<Discovery>,
}

/// The Python layer's shapes of what the env hands an agent, `imitgym._convert.observed` and
/// `imitgym._convert.reproduction` (the events as a structured array of `EVENT_DTYPE`): a
/// Python agent in the benchmark sees what `ImitgymEnv`'s infos give.
struct PythonShapes {
    observed: Py<PyAny>,
    reproduction: Py<PyAny>,
}

/// [`PythonShapes`], looked up once.
fn python_shapes(py: Python<'_>) -> PyResult<&'static PythonShapes> {
    static SHAPES: PyOnceLock<PythonShapes> = PyOnceLock::new();
    SHAPES.get_or_try_init(py, || {
        let module = py.import("imitgym._convert")?;
        PyResult::Ok(PythonShapes {
            observed: module.getattr("observed")?.unbind(),
            reproduction: module.getattr("reproduction")?.unbind(),
        })
    })
}

/// A Python exception as an agent error: its type, message and traceback.
fn agent_error(py: Python<'_>, e: PyErr) -> AgentError {
    let tb = e
        .traceback(py)
        .and_then(|t| t.format().ok())
        .unwrap_or_default();
    format!(
        "{}{tb}",
        e.into_value(py)
            .bind(py)
            .repr()
            .map_or_else(|_| "an exception".into(), |r| r.to_string())
    )
    .into()
}

impl PyAgent {
    fn call<T>(
        &self,
        f: impl FnOnce(Python<'_>, &Bound<'_, PyAny>) -> PyResult<T>,
    ) -> Result<T, AgentError> {
        Python::attach(|py| f(py, self.object.bind(py)).map_err(|e| agent_error(py, e)))
    }
}

impl Agent for PyAgent {
    fn observe(&mut self, observed: &Observed, _first: &Observation) -> Result<(), AgentError> {
        self.mode = observed.action_mode;
        self.dims = (observed.joint_ranges.len(), observed.imitator.hands());
        self.discovery = None;
        self.call(|py, agent| {
            let shapes = python_shapes(py)?;
            let observed = shapes
                .observed
                .bind(py)
                .call1((convert::observed(py, observed)?,))?;
            agent.call_method1("observe", (observed,))?;
            Ok(())
        })
    }

    fn act(&mut self, observation: &Observation) -> Result<Action, AgentError> {
        let values: Vec<f64> = self.call(|py, agent| {
            let a = agent.call_method1("act", (convert::observation(py, observation)?,))?;
            let np = py.import("numpy")?;
            let flat = np
                .call_method1("asarray", (a, "float64"))?
                .call_method0("ravel")?;
            let arr = flat.cast_into::<numpy::PyArray1<f64>>()?;
            Ok(arr.to_vec()?)
        })?;
        Ok(Action::from_flat(
            self.mode,
            &values,
            self.dims.0,
            self.dims.1,
        )?)
    }

    fn finish(&mut self, reproduction: &Reproduction) -> Result<(), AgentError> {
        let json = self.call(|py, agent| {
            if agent.hasattr("finish")? {
                let shapes = python_shapes(py)?;
                let reproduction = shapes
                    .reproduction
                    .bind(py)
                    .call1((convert::reproduction(py, reproduction)?,))?;
                agent.call_method1("finish", (reproduction,))?;
            }
            let report = agent.call_method0("report")?;
            if report.is_none() {
                return Ok(None);
            }
            Ok(Some(convert::json_dumps(&report)?))
        })?;
        self.discovery = match json {
            None => None,
            Some(text) => Some(serde_json::from_str(&text).map_err(|e| {
                format!("the agent's report() is not a valid discovery ({e}): {text}")
            })?),
        };
        Ok(())
    }

    fn report(&self) -> Option<Discovery> {
        self.discovery.clone()
    }
}

/// Runs the benchmark: `agents` a list of `(name, agent)`, where `agent` is `None` for the Rust
/// agent of that name and otherwise a Python object, copied (`copy.deepcopy`) for each
/// episode. Returns the report's JSON.
#[pyfunction]
#[pyo3(signature = (
    agents,
    tasks,
    trials,
    seed = 0,
    first_trial = 0,
    workers = 0,
    layout = None,
    progress = false,
    imitator = None,
    hands = None,
    hand_offsets = None,
    package_paths = None,
    base = None,
    counterbalanced = false,
    action_mode = None,
))]
#[allow(clippy::too_many_arguments)]
pub fn benchmark(
    py: Python<'_>,
    agents: Vec<(String, Option<Py<PyAny>>)>,
    tasks: Vec<String>,
    trials: usize,
    seed: u64,
    first_trial: usize,
    workers: usize,
    layout: Option<&str>,
    progress: bool,
    imitator: Option<PathBuf>,
    hands: Option<Vec<String>>,
    hand_offsets: Option<Vec<[f64; 3]>>,
    package_paths: Option<Vec<PathBuf>>,
    base: Option<Vec<f64>>,
    counterbalanced: bool,
    action_mode: Option<&str>,
) -> PyResult<String> {
    guard("benchmark", || {
        let imitator = imitator_setting(
            py,
            imitator,
            hands,
            hand_offsets,
            package_paths,
            base,
            counterbalanced,
            &CacheSetting::Default,
        )?;
        // The paper's agent drives another robot by its hands (`imitgym table1 --imitator`).
        let action_mode = match action_mode {
            Some(m) => ActionMode::parse(m).map_err(env_err)?,
            None => PaperAgent::action_mode_for(&imitator),
        };
        let deepcopy: Py<PyAny> = py.import("copy")?.getattr("deepcopy")?.unbind();
        let mut specs = Vec::with_capacity(agents.len());
        for (name, object) in agents {
            match object {
                None => specs.push(reference_agent(&name).map_err(harness_err)?),
                Some(prototype) => {
                    let deepcopy = deepcopy.clone_ref(py);
                    specs.push(AgentSpec::new(&name, move |_cx| {
                        let object = Python::attach(|py| {
                            deepcopy
                                .call1(py, (prototype.bind(py),))
                                .map_err(|e| agent_error(py, e))
                        })?;
                        Ok(AnyAgent::Plain(Box::new(PyAgent {
                            object,
                            mode: ActionMode::default(),
                            dims: (imitgym_sim::N_JOINTS, 2),
                            discovery: None,
                        })))
                    }));
                }
            }
        }
        let options = BenchmarkOptions {
            seed,
            trials,
            first_trial,
            workers,
            reset: reset_options(layout)?,
            progress,
            imitator,
            action_mode,
            ..BenchmarkOptions::default()
        };
        let report = run_interruptibly(py, &specs, &tasks, &options)?;
        Ok(report.to_json())
    })
}

/// How often a running benchmark lets Python look at its signals (s): a Ctrl-C is seen within
/// this, and the run then stops after the episodes under way.
const SIGNAL_CHECK_S: f64 = 0.1;

/// The harness on a thread of its own, this one waiting with the GIL released and, every
/// [`SIGNAL_CHECK_S`], looking at Python's signals (which only the main thread can): a
/// Ctrl-C cancels the run ([`imitgym_agents::Cancel`]), waits for the episodes under way, and
/// is raised as Python's `KeyboardInterrupt`. Run on the calling thread, a benchmark could not
/// be interrupted until its last episode.
fn run_interruptibly(
    py: Python<'_>,
    specs: &[AgentSpec],
    tasks: &[String],
    options: &BenchmarkOptions,
) -> PyResult<Report> {
    let joined = std::thread::scope(|s| {
        let handle = s.spawn(|| run(specs, tasks, options));
        let wait = |limit: Option<std::time::Duration>| {
            let t0 = std::time::Instant::now();
            while !handle.is_finished() && limit.is_none_or(|l| t0.elapsed() < l) {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            handle.is_finished()
        };
        let check = std::time::Duration::from_secs_f64(SIGNAL_CHECK_S);
        while !py.detach(|| wait(Some(check))) {
            if let Err(interrupt) = py.check_signals() {
                options.cancel.cancel();
                py.detach(|| wait(None));
                let _ = handle.join();
                return Err(interrupt);
            }
        }
        Ok(handle.join())
    })?;
    match joined {
        Ok(report) => report.map_err(harness_err),
        // A panic outside the episodes (which the harness records): `guard` reports it.
        Err(panic) => std::panic::resume_unwind(panic),
    }
}

/// Joins the JSON reports of parts of one benchmark (`imitgym_agents::Report::merge`).
#[pyfunction]
pub fn merge_reports(
    parts: Bound<'_, PyList>,
    workers: usize,
    wall_time_s: f64,
) -> PyResult<String> {
    guard("merge_reports", || {
        let mut reports = Vec::with_capacity(parts.len());
        for p in parts.iter() {
            let text: String = p
                .extract()
                .map_err(|_| raise("ReportError", "merge_reports takes JSON texts".into()))?;
            reports.push(Report::from_json(&text).map_err(harness_err)?);
        }
        Ok(Report::merge(reports, workers, wall_time_s)
            .map_err(harness_err)?
            .to_json())
    })
}

/// Table 1 pooled from a report's JSON (`imitgym_agents::Table1::from_report`): `(json,
/// markdown)`, the JSON being the report's with `levels`, `confusion` and `paper` added, the
/// Markdown a row per level for `agents`.
#[pyfunction]
pub fn table1(report: &str, agents: Vec<String>) -> PyResult<(String, String)> {
    guard("table1", || {
        let table = Table1::from_report(Report::from_json(report).map_err(harness_err)?);
        Ok((table.to_json(), table.markdown(&agents)))
    })
}
