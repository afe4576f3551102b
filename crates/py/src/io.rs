//! Reading users' files from Python: demonstration events and gesture examples (`.npz`), a
//! scene (MJCF) and a robot (URDF), each through the Rust reader the CLI uses, with its typed
//! errors. Conversion only.

use std::path::{Path, PathBuf};

use imitgym_robot::{HandSpec, Imitator, ImitatorOptions};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert;
use crate::errors::{env_err, guard, raise};

/// The events of every demonstration in a `.npz` (`imitgym demonstrate`'s format), one dict
/// of columns per demonstration (as `convert::events`).
#[pyfunction]
pub fn read_events<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyList>> {
    guard("read_demonstration_events", || {
        let demos = py
            .detach(|| imitgym_env::read_events_npz(&path))
            .map_err(env_err)?;
        let out = PyList::empty(py);
        for d in &demos {
            out.append(convert::events(py, d)?)?;
        }
        Ok(out)
    })
}

/// The labelled examples of a gesture `.npz` (`imitgym gestures`' format), resampled to
/// 100 Hz: dicts of `label`, `key`, `time` (T,) and `channels` (T, C).
#[pyfunction]
pub fn read_gestures<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyList>> {
    guard("read_gesture_examples", || {
        let examples = py
            .detach(|| imitgym_agents::paper::dataset::read_gesture_npz(&path))
            .map_err(|e| raise("FileError", e.to_string()))?;
        let out = PyList::empty(py);
        for e in examples {
            let d = PyDict::new(py);
            d.set_item("label", &e.label)?;
            d.set_item("key", &e.key)?;
            d.set_item("time", e.time.into_pyarray(py))?;
            d.set_item("channels", e.channels.into_pyarray(py))?;
            out.append(d)?;
        }
        Ok(out)
    })
}

/// Loads an MJCF scene as the env would (compiled by MuJoCo, imitgym's named layout resolved):
/// its `joints`, `cameras` and `timestep`.
#[pyfunction]
pub fn load_scene<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyDict>> {
    guard("load_scene", || {
        let scene = py
            .detach(|| imitgym_sim::Scene::from_file(&path))
            .map_err(|e| sim_err(&path, e))?;
        let d = PyDict::new(py);
        let joints: Vec<&str> = scene
            .layout()
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        d.set_item("joints", joints)?;
        d.set_item("cameras", scene.camera_names())?;
        d.set_item("timestep", scene.timestep())?;
        Ok(d)
    })
}

/// Reads a URDF as an imitator (the hands named by their tip links) and checks that its MJCF
/// compiles in the imitgym world: its actuated `joints` (name, type, range or None), `hands`
/// (site, link, joint chain), `warnings` and `mjcf`.
#[pyfunction]
#[pyo3(signature = (path, hands, package_paths = Vec::new()))]
pub fn load_robot<'py>(
    py: Python<'py>,
    path: PathBuf,
    hands: Vec<String>,
    package_paths: Vec<PathBuf>,
) -> PyResult<Bound<'py, PyDict>> {
    guard("load_robot", || {
        let options = ImitatorOptions {
            hands: hands.iter().map(HandSpec::at).collect(),
            packages: package_paths,
            ..ImitatorOptions::default()
        };
        let imitator = py
            .detach(|| Imitator::from_file(&path, &options))
            .map_err(|e| raise("RobotError", e.to_string()))?;
        py.detach(|| imitgym_sim::compile_world_with(imitator.mjcf()))
            .map_err(|e| sim_err(&path, e))?;
        let d = PyDict::new(py);
        let joints = PyList::empty(py);
        for j in imitator.actuated_joints() {
            joints.append((j.name.as_str(), j.kind.name(), j.range))?;
        }
        d.set_item("joints", joints)?;
        let hands = PyList::empty(py);
        for h in imitator.hands() {
            hands.append((h.site, h.link.as_str(), h.joints.clone()))?;
        }
        d.set_item("hands", hands)?;
        let warnings: Vec<String> = imitator.warnings().iter().map(|w| w.to_string()).collect();
        d.set_item("warnings", warnings)?;
        d.set_item("mjcf", imitator.mjcf())?;
        Ok(d)
    })
}

/// A scene's error, naming the file: `FileError` when it cannot be read, `ModelError` when it
/// is not a model imitgym can use.
fn sim_err(path: &Path, e: imitgym_sim::SimError) -> PyErr {
    let class = match e {
        imitgym_sim::SimError::ModelFile { .. } => "FileError",
        _ => "ModelError",
    };
    let text = e.to_string();
    let named = if text.contains(&path.display().to_string()) {
        text
    } else {
        format!("{}: {text}", path.display())
    };
    raise(class, named)
}
