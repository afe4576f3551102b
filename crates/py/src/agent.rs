//! `imitgym._core.Agent`: a Rust agent (the paper's, a reference one) stepped from Python.

use std::sync::Mutex;

use imitgym_agents::{AgentContext, AnyAgent, reference_agent};
use imitgym_env::{Agent, Observed, Reproduction};
use imitgym_sim::Scene;
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert;
use crate::errors::{env_err, guard, harness_err, raise};

/// A Rust agent by name, made for trial `trial` (its own random choices' seed).
#[pyclass(module = "imitgym._core", name = "Agent")]
pub struct PyRustAgent {
    name: String,
    agent: Mutex<Box<dyn Agent>>,
    /// The episode watched by `observe`, handed to the agent with the first observation.
    pending: Mutex<Option<Observed>>,
}

fn agent_failure(what: &str, e: impl std::fmt::Display) -> PyErr {
    raise("BenchmarkError", format!("the agent failed to {what}: {e}"))
}

#[pymethods]
impl PyRustAgent {
    /// The Rust agent called `name` (see `imitgym.REFERENCE_AGENTS` and the paper's names).
    #[new]
    #[pyo3(signature = (name, trial = 0))]
    fn new(py: Python<'_>, name: &str, trial: usize) -> PyResult<Self> {
        guard("Agent()", || {
            let spec = reference_agent(name).map_err(harness_err)?;
            let agent = py.detach(|| {
                let scene = Scene::builtin().map_err(|e| env_err(e.into()))?;
                (spec.factory)(&AgentContext {
                    scene: &scene,
                    trial,
                })
                .map_err(|e| agent_failure("start", e))
            })?;
            let AnyAgent::Plain(agent) = agent else {
                return Err(raise(
                    "OptionError",
                    format!("`{name}` reads the ground truth: it runs only in imitgym.benchmark"),
                ));
            };
            Ok(PyRustAgent {
                name: name.to_string(),
                agent: Mutex::new(agent),
                pending: Mutex::new(None),
            })
        })
    }

    /// The agent's name.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// Watches a new episode (the observed dict of `ImitgymEnv.reset`, events as columns).
    fn observe(&self, observed: &Bound<'_, PyDict>) -> PyResult<()> {
        guard("Agent.observe", || {
            let o = convert::observed_from(observed)?;
            *self
                .pending
                .lock()
                .map_err(|_| raise("InternalError", "poisoned".into()))? = Some(o);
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
            let pending = self
                .pending
                .lock()
                .map_err(|_| raise("InternalError", "poisoned".into()))?
                .take();
            let mut agent = self
                .agent
                .lock()
                .map_err(|_| raise("InternalError", "poisoned".into()))?;
            let agent = &mut *agent;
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
    fn finish(&self, reproduction: &Bound<'_, PyDict>) -> PyResult<()> {
        guard("Agent.finish", || {
            let r: Reproduction = convert::reproduction_from(reproduction)?;
            let mut agent = self
                .agent
                .lock()
                .map_err(|_| raise("InternalError", "poisoned".into()))?;
            agent.finish(&r).map_err(|e| agent_failure("finish", e))
        })
    }

    /// What the agent discovered, as JSON (`null` before it has observed an episode).
    fn report_json(&self) -> PyResult<String> {
        guard("Agent.report", || {
            let agent = self
                .agent
                .lock()
                .map_err(|_| raise("InternalError", "poisoned".into()))?;
            serde_json::to_string(&agent.report()).map_err(|e| raise("ReportError", e.to_string()))
        })
    }
}
