//! `imitgym._core.VecEnv`: `imitgym_env::VecEnv` with gymnasium's `NEXT_STEP` autoreset, the
//! GIL released while its threads step.

use imitgym_env::{Action, ActionMode, AutoReset, Env, EnvConfig, VecEnv};
use numpy::{PyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::env::{cache_setting, imitator_setting, reset_options};
use crate::errors::{env_err, guard, raise};
use std::path::PathBuf;

/// N envs of one task stepped in parallel on threads.
#[pyclass(module = "imitgym._core", name = "VecEnv")]
pub struct PyVecEnv {
    venv: VecEnv,
    mode: ActionMode,
    /// The imitator's actuated joints and hands (the action's shape).
    dims: (usize, usize),
}

#[pymethods]
impl PyVecEnv {
    /// `num_envs` envs of `task` on `threads` threads (0: one per core, at most `num_envs`),
    /// reproduced by the DB humanoid or by the URDF robot `imitator` (as `Env`'s keywords,
    /// [`crate::env::imitator_setting`]).
    #[new]
    #[pyo3(signature = (
        task,
        num_envs,
        action_mode = "joint_position",
        threads = 0,
        cache = None,
        imitator = None,
        hands = None,
        hand_offsets = None,
        package_paths = None,
        base = None,
        counterbalanced = false,
    ))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn new(
        py: Python<'_>,
        task: &str,
        num_envs: usize,
        action_mode: &str,
        threads: usize,
        cache: Option<&str>,
        imitator: Option<PathBuf>,
        hands: Option<Vec<String>>,
        hand_offsets: Option<Vec<[f64; 3]>>,
        package_paths: Option<Vec<PathBuf>>,
        base: Option<Vec<f64>>,
        counterbalanced: bool,
    ) -> PyResult<Self> {
        guard("VecEnv()", || {
            let cache = cache_setting(cache);
            let mut config = EnvConfig::new(task).with_cache(cache.clone());
            config.imitator = imitator_setting(
                py,
                imitator,
                hands,
                hand_offsets,
                package_paths,
                base,
                counterbalanced,
                &cache,
            )?;
            let mode = ActionMode::parse(action_mode).map_err(env_err)?;
            config.action_mode = mode;
            let threads = match threads {
                0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
                t => t,
            };
            let (venv, dims) = py
                .detach(|| {
                    let one = Env::new(&config)?;
                    let dims = (one.imitator().joint_names.len(), one.imitator().hands());
                    let venv =
                        VecEnv::with_autoreset(&config, num_envs, threads, AutoReset::NextStep)?;
                    Ok::<_, imitgym_env::EnvError>((venv, dims))
                })
                .map_err(env_err)?;
            Ok(PyVecEnv { venv, mode, dims })
        })
    }

    /// Number of sub-envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.venv.len()
    }

    /// Resets every sub-env (sub-env i with `sub_seed(seed, i, 0)`): `(observations, observed)`,
    /// the observations stacked, `observed` a list of N observed dicts.
    #[pyo3(signature = (seed, layout = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: u64,
        layout: Option<&str>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyList>)> {
        guard("VecEnv.reset", || {
            let options = reset_options(layout)?;
            let venv = &mut self.venv;
            let out = py.detach(|| venv.reset(seed, options)).map_err(env_err)?;
            let obs: Vec<_> = out.iter().map(|(o, _)| o).collect();
            let observed = PyList::empty(py);
            for (_, o) in &out {
                observed.append(convert::observed(py, o)?)?;
            }
            Ok((convert::observations(py, &obs)?, observed))
        })
    }

    /// One step of every sub-env, `actions` of shape (N, action length): `(observations,
    /// rewards, terminated, truncated, diverged, events)`. `events` lists only the sub-envs
    /// with more to say, as `(i, info)`: an episode's end (`info` has `score` and
    /// `reproduction`; or `panicked`, its step's panic message), or a reset in this step (its episode ended in the previous one; its
    /// action was ignored), `{"observed": ...}`, the new episode's observed view (and
    /// `"skipped_seeds"`, `[(seed, error)]`, when seeds before it could not be reset).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyDict>,
        Bound<'py, numpy::PyArray1<f64>>,
        Bound<'py, numpy::PyArray1<bool>>,
        Bound<'py, numpy::PyArray1<bool>>,
        Bound<'py, numpy::PyArray1<bool>>,
        Bound<'py, PyList>,
    )> {
        guard("VecEnv.step", || {
            let shape = actions.shape();
            let (n, len) = (self.venv.len(), self.mode.len(self.dims.0, self.dims.1));
            if shape != [n, len] {
                return Err(raise(
                    "ActionError",
                    format!(
                        "actions of shape ({}, {}) for {n} envs in {} mode: expected ({n}, {len})",
                        shape[0],
                        shape[1],
                        self.mode.name(),
                    ),
                ));
            }
            let flat = actions.as_slice().map_err(|e| {
                raise(
                    "ActionError",
                    format!("the actions array: {e} (pass a C-contiguous array)"),
                )
            })?;
            let batch: Vec<Action> = flat
                .chunks(len)
                .map(|row| Action::from_flat(self.mode, row, self.dims.0, self.dims.1))
                .collect::<Result<_, _>>()
                .map_err(env_err)?;
            let venv = &mut self.venv;
            let out = py.detach(|| venv.step_owned(batch)).map_err(env_err)?;
            let obs: Vec<_> = out.iter().map(|s| &s.step.observation).collect();
            let rewards: Vec<f64> = out.iter().map(|s| s.step.reward).collect();
            let terminated: Vec<bool> = out.iter().map(|s| s.step.terminated).collect();
            let truncated: Vec<bool> = out.iter().map(|s| s.step.truncated).collect();
            let diverged: Vec<bool> = out.iter().map(|s| s.step.info.diverged).collect();
            let events = PyList::empty(py);
            for (i, s) in out.iter().enumerate() {
                if let Some((_, observed)) = &s.reset {
                    let d = PyDict::new(py);
                    d.set_item("observed", convert::observed(py, observed)?)?;
                    if !s.skipped.is_empty() {
                        // Seeds whose reset failed, skipped for the next (`AUTORESET_ATTEMPTS`).
                        d.set_item("skipped_seeds", s.skipped.clone())?;
                    }
                    events.append((i, d))?;
                } else if s.step.info.score.is_some() || s.step.info.panicked.is_some() {
                    events.append((i, convert::step_info(py, &s.step.info)?))?;
                }
            }
            Ok((
                convert::observations(py, &obs)?,
                PyArray1::from_vec(py, rewards),
                PyArray1::from_vec(py, terminated),
                PyArray1::from_vec(py, truncated),
                PyArray1::from_vec(py, diverged),
                events,
            ))
        })
    }
}

/// Fault injection for the Python tests (the extension built with `test-build`): sub-env
/// `index`'s resets with `seed` fail, as a seed whose demonstrations cannot be made does.
#[cfg(feature = "test-build")]
#[pyfunction]
pub fn _inject_reset_failure(venv: &mut PyVecEnv, index: usize, seed: u64) -> PyResult<()> {
    venv.venv
        .inject_reset_failure(index, seed)
        .map_err(crate::errors::env_err)
}
