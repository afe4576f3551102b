//! `imitgym._core.Agent`: a Rust agent (the paper's, a reference one) stepped from Python.

use std::sync::{Mutex, MutexGuard};

use imitgym_agents::{AgentContext, AgentSpec, AnyAgent, reference_agent};
use imitgym_env::{Agent, Observed, Reproduction};
use imitgym_sim::Scene;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::sync::MutexExt;
use pyo3::types::PyDict;

use crate::convert;
use crate::errors::{env_err, guard, harness_err, raise};

/// A Rust agent by name, made for trial `trial` (its own random choices' seed), as the harness
/// makes it: a fresh agent of the same spec for every episode, so that what the spec keeps
/// across episodes (the paper's agent's letter models, trained once) is kept here too.
#[pyclass(module = "imitgym._core", name = "Agent")]
pub struct PyRustAgent {
    spec: AgentSpec,
    trial: usize,
    /// The built-in scene, the context of every agent the spec makes.
    scene: Scene,
    /// Locked with `lock_py_attached` only: `act` holds the lock while the agent runs with the
    /// GIL released, and a thread that waited for it with the GIL held would keep `act` from
    /// taking the GIL back.
    state: Mutex<State>,
}

/// The agent and where it is in its episode.
struct State {
    agent: Box<dyn Agent>,
    /// The episode watched by `observe`, handed to the agent with the first observation.
    pending: Option<Observed>,
    /// Whether the agent has been handed an episode (the next one needs a fresh agent).
    used: bool,
}

fn agent_failure(what: &str, e: impl std::fmt::Display) -> PyErr {
    raise("BenchmarkError", format!("the agent failed to {what}: {e}"))
}

/// An agent of `spec` for trial `trial` in `scene`; one that reads the ground truth is an
/// `OptionError`.
fn make(spec: &AgentSpec, scene: &Scene, trial: usize) -> PyResult<Box<dyn Agent>> {
    let agent =
        (spec.factory)(&AgentContext { scene, trial }).map_err(|e| agent_failure("start", e))?;
    let AnyAgent::Plain(agent) = agent else {
        return Err(raise(
            "OptionError",
            format!(
                "`{}` reads the ground truth: it runs only in imitgym.benchmark",
                spec.name
            ),
        ));
    };
    Ok(agent)
}

impl PyRustAgent {
    /// The state, waited for with the GIL released (see the field `state`).
    fn lock(&self, py: Python<'_>) -> PyResult<MutexGuard<'_, State>> {
        self.state.lock_py_attached(py).map_err(|_| {
            raise(
                "InternalError",
                "the agent's lock is poisoned (an earlier call panicked)".into(),
            )
        })
    }
}

#[pymethods]
impl PyRustAgent {
    /// The Rust agent called `name` (see `imitgym.REFERENCE_AGENTS` and the paper's names) for
    /// trial `trial` (the harness's trial of that number seeds its choices the same way).
    #[new]
    #[pyo3(signature = (name, trial = 0))]
    fn new(py: Python<'_>, name: &str, trial: usize) -> PyResult<Self> {
        guard("Agent()", || {
            let spec = reference_agent(name).map_err(harness_err)?;
            let (scene, agent) = py.detach(|| {
                let scene = Scene::builtin().map_err(|e| env_err(e.into()))?;
                let agent = make(&spec, &scene, trial)?;
                PyResult::Ok((scene, agent))
            })?;
            Ok(PyRustAgent {
                spec,
                trial,
                scene,
                state: Mutex::new(State {
                    agent,
                    pending: None,
                    used: false,
                }),
            })
        })
    }

    /// The agent's name.
    #[getter]
    fn name(&self) -> &str {
        &self.spec.name
    }

    /// Watches a new episode (the observed dict of `ImitgymEnv.reset`, events as columns),
    /// with a fresh agent if this one has had an episode.
    fn observe(&self, py: Python<'_>, observed: &Bound<'_, PyDict>) -> PyResult<()> {
        guard("Agent.observe", || {
            let o = convert::observed_from(observed)?;
            let mut state = self.lock(py)?;
            if state.used {
                let (spec, scene, trial) = (&self.spec, &self.scene, self.trial);
                state.agent = py.detach(|| make(spec, scene, trial))?;
                state.used = false;
            }
            state.pending = Some(o);
            Ok(())
        })
    }

    /// The action for this observation (the first after `observe` starts the episode).
    fn act<'py>(
        &self,
        py: Python<'py>,
        observation: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        guard("Agent.act", || {
            let obs = convert::observation_from(observation)?;
            let mut locked = self.lock(py)?;
            let state = &mut *locked;
            let pending = state.pending.take();
            state.used |= pending.is_some();
            let agent = &mut state.agent;
            let action = py.detach(|| {
                if let Some(observed) = &pending {
                    agent.observe(observed, &obs).map_err(|e| e.to_string())?;
                }
                agent.act(&obs).map_err(|e| e.to_string())
            });
            let action = action.map_err(|e| agent_failure("act", e))?;
            Ok(ndarray::Array1::from(action.values().to_vec()).into_pyarray(py))
        })
    }

    /// Sees the reproduction (the `reproduction` of the last step's info) at the episode's end.
    fn finish(&self, py: Python<'_>, reproduction: &Bound<'_, PyDict>) -> PyResult<()> {
        guard("Agent.finish", || {
            let r: Reproduction = convert::reproduction_from(reproduction)?;
            let mut locked = self.lock(py)?;
            let agent = &mut locked.agent;
            py.detach(|| agent.finish(&r))
                .map_err(|e| agent_failure("finish", e))
        })
    }

    /// What the agent discovered, as JSON (`null` before it has observed an episode).
    fn report_json(&self, py: Python<'_>) -> PyResult<String> {
        guard("Agent.report", || {
            let report = self.lock(py)?.agent.report();
            serde_json::to_string(&report).map_err(|e| raise("ReportError", e.to_string()))
        })
    }
}
