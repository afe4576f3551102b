//! Rust values as Python values: observations and recordings as dicts of NumPy arrays (made by
//! rust-numpy, one copy each), the observed view as a dict, scores and reports as JSON-shaped
//! values.

use imitgym_env::gesture::GESTURE_JOINTS;
use imitgym_env::{
    Event, Observation, Observed, ObservedDemonstration, Reproduction, Score, StepInfo,
};
use imitgym_sim::{JOINT_NAMES, N_BOXES, N_JOINTS, Recording};
use ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// One observation: `joint_pos` (30,), `joint_vel` (30,), `hand_pos` (2, 3), `box_pose` (3, 7),
/// `box_vel` (3, 6), `time` (1,), float64, in the order of the observation space.
pub fn observation<'py>(py: Python<'py>, o: &Observation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("joint_pos", PyArray1::from_slice(py, &o.joint_pos))?;
    d.set_item("joint_vel", PyArray1::from_slice(py, &o.joint_vel))?;
    d.set_item(
        "hand_pos",
        Array2::from(o.hand_pos.to_vec()).into_pyarray(py),
    )?;
    d.set_item(
        "box_pose",
        Array2::from(o.box_pose.to_vec()).into_pyarray(py),
    )?;
    d.set_item("box_vel", Array2::from(o.box_vel.to_vec()).into_pyarray(py))?;
    d.set_item("time", PyArray1::from_slice(py, &[o.time]))?;
    Ok(d)
}

/// N observations stacked: each entry of [`observation`] with a leading axis of length N.
pub fn observations<'py>(py: Python<'py>, obs: &[&Observation]) -> PyResult<Bound<'py, PyDict>> {
    let n = obs.len();
    let stack = |width: usize, f: &dyn Fn(&Observation) -> &[f64]| {
        let mut v = Vec::with_capacity(n * width);
        for o in obs {
            v.extend_from_slice(f(o));
        }
        v
    };
    let d = PyDict::new(py);
    let put = |name: &str, shape: Vec<usize>, v: Vec<f64>| -> PyResult<()> {
        let a = ndarray::ArrayD::from_shape_vec(shape, v)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        d.set_item(name, a.into_pyarray(py))
    };
    put(
        "joint_pos",
        vec![n, N_JOINTS],
        stack(N_JOINTS, &|o| &o.joint_pos),
    )?;
    put(
        "joint_vel",
        vec![n, N_JOINTS],
        stack(N_JOINTS, &|o| &o.joint_vel),
    )?;
    put(
        "hand_pos",
        vec![n, 2, 3],
        stack(6, &|o| o.hand_pos.as_flattened()),
    )?;
    put(
        "box_pose",
        vec![n, N_BOXES, 7],
        stack(7 * N_BOXES, &|o| o.box_pose.as_flattened()),
    )?;
    put(
        "box_vel",
        vec![n, N_BOXES, 6],
        stack(6 * N_BOXES, &|o| o.box_vel.as_flattened()),
    )?;
    put("time", vec![n, 1], obs.iter().map(|o| o.time).collect())?;
    Ok(d)
}

/// A recording's arrays under the recorder's field names (times (T,), boxes (T, 3, 3), joints
/// (T, 30), hands (T, 2, 3), contacts (T, 2, 3) bool).
fn recording<'py>(py: Python<'py>, r: &Recording, d: &Bound<'py, PyDict>) -> PyResult<()> {
    d.set_item("box_time", r.box_time.to_pyarray(py))?;
    d.set_item("box_pos", r.box_pos.to_pyarray(py))?;
    d.set_item("box_vel", r.box_vel.to_pyarray(py))?;
    d.set_item("box_acc", r.box_acc.to_pyarray(py))?;
    d.set_item("joint_time", r.joint_time.to_pyarray(py))?;
    d.set_item("joint_pos", r.joint_pos.to_pyarray(py))?;
    d.set_item("joint_vel", r.joint_vel.to_pyarray(py))?;
    d.set_item("joint_acc", r.joint_acc.to_pyarray(py))?;
    d.set_item("hand_pos", r.hand_pos.to_pyarray(py))?;
    d.set_item("hand_vel", r.hand_vel.to_pyarray(py))?;
    d.set_item("hand_acc", r.hand_acc.to_pyarray(py))?;
    d.set_item("contacts", r.contacts.to_pyarray(py))?;
    Ok(())
}

/// Events as columns (the `.npz` export's, `imitgym_env::EVENT_COLUMNS`): `start`, `end` (s),
/// `box` (0..3), `direction` (1..8), `hand` (0 right, 1 left), `closer` (bool),
/// `displacement` (n, 2) (m).
fn events<'py>(py: Python<'py>, events: &[Event]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&Event) -> f64| Array1::from_iter(events.iter().map(f));
    d.set_item("start", col(&|e| e.start).into_pyarray(py))?;
    d.set_item("end", col(&|e| e.end).into_pyarray(py))?;
    let ints = |f: &dyn Fn(&Event) -> i64| Array1::from_iter(events.iter().map(f));
    d.set_item("box", ints(&|e| e.box_index as i64).into_pyarray(py))?;
    d.set_item(
        "direction",
        ints(&|e| i64::from(e.direction.number())).into_pyarray(py),
    )?;
    d.set_item("hand", ints(&|e| e.hand.index() as i64).into_pyarray(py))?;
    let closer: Array1<bool> = events.iter().map(|e| e.closer).collect();
    d.set_item("closer", closer.into_pyarray(py))?;
    let disp = Array2::from(events.iter().map(|e| e.displacement).collect::<Vec<_>>());
    d.set_item("displacement", disp.into_pyarray(py))?;
    Ok(d)
}

/// One observed demonstration: `kind`, then a manipulation's recording arrays and `events`, or
/// a gesture's `time` (T,), `joints` (T, 4) and `joint_names`.
fn demonstration<'py>(
    py: Python<'py>,
    demo: &ObservedDemonstration,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match demo {
        ObservedDemonstration::Manipulation {
            recording: r,
            events: ev,
        } => {
            d.set_item("kind", "manipulation")?;
            recording(py, r, &d)?;
            d.set_item("events", events(py, ev)?)?;
        }
        ObservedDemonstration::Gesture { time, joints } => {
            d.set_item("kind", "gesture")?;
            d.set_item("time", time.to_pyarray(py))?;
            d.set_item("joints", joints.to_pyarray(py))?;
            d.set_item("joint_names", GESTURE_JOINTS.to_vec())?;
        }
    }
    Ok(d)
}

/// The observed view: `kind`, `demonstrations` (a list of [`demonstration`] dicts), `shoulders`
/// (2, 3), `joint_ranges` (30, 2), `joint_names`, `dt`, `horizon`, `action_mode`. Nothing of
/// the ground truth is in `Observed`, so nothing of it can be here.
pub fn observed<'py>(py: Python<'py>, o: &Observed) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let kind = match o.kind {
        imitgym_env::EpisodeKind::Manipulation => "manipulation",
        imitgym_env::EpisodeKind::Gesture => "gesture",
    };
    d.set_item("kind", kind)?;
    let demos = PyList::empty(py);
    for demo in o.demonstrations.iter() {
        demos.append(demonstration(py, demo)?)?;
    }
    d.set_item("demonstrations", demos)?;
    d.set_item(
        "shoulders",
        Array2::from(o.shoulders.to_vec()).into_pyarray(py),
    )?;
    d.set_item(
        "joint_ranges",
        Array2::from(o.joint_ranges.clone()).into_pyarray(py),
    )?;
    d.set_item("joint_names", JOINT_NAMES.to_vec())?;
    d.set_item("dt", o.dt)?;
    d.set_item("horizon", o.horizon)?;
    d.set_item("action_mode", o.action_mode.name())?;
    Ok(d)
}

/// A score: `error_percent`, `success`, `terms` (name -> value).
fn score<'py>(py: Python<'py>, s: &Score) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("error_percent", s.error_percent)?;
    d.set_item("success", s.success)?;
    let terms = PyDict::new(py);
    for (k, v) in &s.terms {
        terms.set_item(*k, *v)?;
    }
    d.set_item("terms", terms)?;
    Ok(d)
}

/// The reproduction D′: its recording's arrays and `events`.
pub fn reproduction<'py>(py: Python<'py>, r: &Reproduction) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    recording(py, &r.recording, &d)?;
    d.set_item("events", events(py, &r.events)?)?;
    Ok(d)
}

/// A step's info: `diverged`, and at the end of the episode `score` and `reproduction`.
pub fn step_info<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("diverged", info.diverged)?;
    if let Some(s) = &info.score {
        d.set_item("score", score(py, s)?)?;
    }
    if let Some(r) = &info.reproduction {
        d.set_item("reproduction", reproduction(py, r)?)?;
    }
    Ok(d)
}

/// Python values as JSON text (`json.dumps`).
pub fn json_dumps(value: &Bound<'_, PyAny>) -> PyResult<String> {
    value
        .py()
        .import("json")?
        .call_method1("dumps", (value,))?
        .extract()
}
