//! `imitgym._core`, the extension module of the `imitgym` Python package: conversion and error
//! mapping over the Rust crates, no logic (see the crate README).

mod agent;
mod benchmark;
mod convert;
mod env;
mod errors;
mod io;
mod vec_env;

use imitgym_env::TaskSpec;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The built-in task ids.
#[pyfunction]
fn task_ids() -> Vec<&'static str> {
    TaskSpec::builtin_ids()
}

/// A task's description (a built-in id or a task TOML file), read without making an env.
#[pyfunction]
fn task_info<'py>(py: Python<'py>, task: &str) -> PyResult<Bound<'py, PyDict>> {
    errors::guard("task_info", || {
        let spec = TaskSpec::load(task).map_err(errors::env_err)?;
        env::task_dict(py, &spec)
    })
}

/// The seed of sub-env `index`'s episode `episode` under `base` (`imitgym_env::sub_seed`).
#[pyfunction]
fn sub_seed(base: u64, index: usize, episode: u64) -> u64 {
    imitgym_env::sub_seed(base, index, episode)
}

/// The seed of trial `trial` of a benchmark with seed `seed` (`imitgym_agents::episode_seed`).
#[pyfunction]
fn episode_seed(seed: u64, trial: usize) -> u64 {
    imitgym_agents::episode_seed(seed, trial)
}

/// The control period of the built-in scene (s): its timestep times the frame skip. Loads the
/// scene.
#[pyfunction]
fn control_dt(py: Python<'_>) -> PyResult<f64> {
    errors::guard("control_dt", || {
        let scene = py
            .detach(imitgym_sim::Scene::builtin)
            .map_err(|e| errors::env_err(e.into()))?;
        Ok(scene.timestep() * imitgym_sim::FRAME_SKIP as f64)
    })
}

/// The built-in scene's MJCF files as `(name, text)` (`scene.xml` includes `db_humanoid.xml`).
#[pyfunction]
fn scene_files() -> Vec<(&'static str, &'static str)> {
    imitgym_sim::BUILTIN_MJCF.to_vec()
}

/// The agents `imitgym table1` runs by default.
#[pyfunction]
fn table1_agents() -> Vec<String> {
    imitgym_agents::table1_agents()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // The process's `mujoco` package, if any, shares this libmujoco: leave its log handler be.
    imitgym_sim::defer_to_host();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("BEST_PAPER_AGENT", imitgym_agents::BEST_PAPER_AGENT)?;
    m.add(
        "REFERENCE_AGENTS",
        imitgym_agents::REFERENCE_AGENTS.to_vec(),
    )?;
    m.add_class::<env::PyEnv>()?;
    m.add_class::<vec_env::PyVecEnv>()?;
    // Set, not added: kept out of `__all__` (and the stubs), as the tests' alone.
    #[cfg(feature = "test-build")]
    m.setattr(
        "_inject_reset_failure",
        wrap_pyfunction!(vec_env::_inject_reset_failure, m)?,
    )?;
    m.add_class::<agent::PyRustAgent>()?;
    m.add_function(wrap_pyfunction!(task_ids, m)?)?;
    m.add_function(wrap_pyfunction!(io::read_events, m)?)?;
    m.add_function(wrap_pyfunction!(io::read_gestures, m)?)?;
    m.add_function(wrap_pyfunction!(io::load_scene, m)?)?;
    m.add_function(wrap_pyfunction!(io::load_robot, m)?)?;
    m.add_function(wrap_pyfunction!(control_dt, m)?)?;
    m.add_function(wrap_pyfunction!(scene_files, m)?)?;
    m.add_function(wrap_pyfunction!(task_info, m)?)?;
    m.add_function(wrap_pyfunction!(sub_seed, m)?)?;
    m.add_function(wrap_pyfunction!(episode_seed, m)?)?;
    m.add_function(wrap_pyfunction!(table1_agents, m)?)?;
    m.add_function(wrap_pyfunction!(benchmark::benchmark, m)?)?;
    m.add_function(wrap_pyfunction!(benchmark::merge_reports, m)?)?;
    m.add_function(wrap_pyfunction!(benchmark::table1, m)?)?;
    Ok(())
}
