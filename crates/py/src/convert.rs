//! Rust values as Python values: observations and recordings as dicts of NumPy arrays (made by
//! rust-numpy, one copy each), the observed view as a dict, scores and reports as JSON-shaped
//! values.

use imitgym_env::gesture::GESTURE_JOINTS;
use imitgym_env::{
    Event, ImitatorView, Observation, Observed, ObservedDemonstration, Reproduction, Score,
    StepInfo,
};
use imitgym_sim::{HandValues, JOINT_NAMES, JointValues, N_BOXES, N_JOINTS, Recording};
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
    // The imitator's joints and hands (the DB humanoid's 30 and 2, or a URDF robot's): the
    // same in every sub-env.
    let (joints, hands) = obs
        .first()
        .map_or((N_JOINTS, 2), |o| (o.joint_pos.len(), o.hand_pos.len()));
    put(
        "joint_pos",
        vec![n, joints],
        stack(joints, &|o| &o.joint_pos),
    )?;
    put(
        "joint_vel",
        vec![n, joints],
        stack(joints, &|o| &o.joint_vel),
    )?;
    put(
        "hand_pos",
        vec![n, hands, 3],
        stack(3 * hands, &|o| o.hand_pos.as_flattened()),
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
pub fn events<'py>(py: Python<'py>, events: &[Event]) -> PyResult<Bound<'py, PyDict>> {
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
    // The imitator's own body: its joints (the DB humanoid's SL names by default), its hands'
    // shoulders; `shoulders` above are the demonstrator's.
    d.set_item("joint_names", o.imitator.joint_names.clone())?;
    d.set_item("imitator", o.imitator.name.as_str())?;
    d.set_item(
        "imitator_shoulders",
        Array2::from(o.imitator.shoulders.clone()).into_pyarray(py),
    )?;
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

/// A step's info: `diverged`, at the end of the episode `score` and `reproduction`, and
/// `panicked` (the message) for a vector env's sub-env whose step panicked.
pub fn step_info<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("diverged", info.diverged)?;
    if let Some(m) = &info.panicked {
        d.set_item("panicked", m)?;
    }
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

// Python values as Rust values: what a Python caller hands a Rust agent (the dicts above, or
// the same shapes from the caller's own data), checked array by array.

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};

/// The array `key` of `d` as float64 (or bool) of `ndim` dimensions.
fn array<'py, T: numpy::Element + Clone>(
    d: &Bound<'py, PyDict>,
    key: &str,
    shape: &[Option<usize>],
) -> PyResult<ndarray::ArrayD<T>> {
    let bad = |why: String| crate::errors::raise("DataError", format!("`{key}`: {why}"));
    let value = d
        .get_item(key)?
        .ok_or_else(|| crate::errors::raise("DataError", format!("missing `{key}`")))?;
    // Any array-like of a convertible dtype, made aligned and C-contiguous (a field of a
    // packed structured array is neither, and rust-numpy reads only aligned memory).
    let py = d.py();
    let value = py
        .import("numpy")?
        .call_method1("require", (value, numpy::dtype::<T>(py), "CA"))
        .map_err(|e| {
            bad(format!(
                "not convertible to {}: {e}",
                std::any::type_name::<T>()
            ))
        })?;
    let a = value
        .cast_into::<PyArrayDyn<T>>()
        .map_err(|_| bad(format!("not a {} NumPy array", std::any::type_name::<T>())))?;
    let got = a.shape().to_vec();
    let fits = got.len() == shape.len()
        && got
            .iter()
            .zip(shape)
            .all(|(g, s)| s.is_none_or(|s| s == *g));
    if !fits {
        return Err(bad(format!(
            "shape {got:?}, expected {shape:?} (None: any)"
        )));
    }
    if got.contains(&0) {
        // No element: made here (a view of none, `a[:0]`, can have strides that ndarray's
        // checks refuse).
        return ndarray::ArrayD::from_shape_vec(ndarray::IxDyn(&got), Vec::new())
            .map_err(|e| bad(e.to_string()));
    }
    Ok(a.readonly().as_array().to_owned())
}

fn dim<T, D: ndarray::Dimension>(a: ndarray::ArrayD<T>) -> ndarray::Array<T, D> {
    a.into_dimensionality::<D>().expect("the shape was checked")
}

/// A `DataError` unless each of `arrays` (name, rows) has as many rows as `first` (name,
/// rows): `per` says what a row is (`"time stamp"`, `"event"`).
fn same_rows(first: (&str, usize), arrays: &[(&str, usize)], per: &str) -> PyResult<()> {
    let (head, n) = first;
    match arrays.iter().find(|(_, rows)| *rows != n) {
        Some((key, rows)) => Err(crate::errors::raise(
            "DataError",
            format!("`{key}` has {rows} rows and `{head}` {n}: one row per {per} in both"),
        )),
        None => Ok(()),
    }
}

/// A [`Recording`] from the arrays [`recording`] writes: the box arrays with a row per
/// `box_time` stamp, the joint and hand arrays and `contacts` with a row per `joint_time` one.
fn recording_from<'py>(d: &Bound<'py, PyDict>) -> PyResult<Recording> {
    let r = recording_arrays(d)?;
    same_rows(
        ("box_time", r.box_time.len()),
        &[
            ("box_pos", r.box_pos.shape()[0]),
            ("box_vel", r.box_vel.shape()[0]),
            ("box_acc", r.box_acc.shape()[0]),
        ],
        "time stamp",
    )?;
    same_rows(
        ("joint_time", r.joint_time.len()),
        &[
            ("joint_pos", r.joint_pos.shape()[0]),
            ("joint_vel", r.joint_vel.shape()[0]),
            ("joint_acc", r.joint_acc.shape()[0]),
            ("hand_pos", r.hand_pos.shape()[0]),
            ("hand_vel", r.hand_vel.shape()[0]),
            ("hand_acc", r.hand_acc.shape()[0]),
            ("contacts", r.contacts.shape()[0]),
        ],
        "time stamp",
    )?;
    Ok(r)
}

/// A `DataError` if `events` were segmented from an empty `recording`: an event is measured
/// on the samples around it.
fn events_have_samples(recording: &Recording, events: &[Event]) -> PyResult<()> {
    if events.is_empty() {
        return Ok(());
    }
    for (key, n) in [
        ("box_time", recording.box_time.len()),
        ("joint_time", recording.joint_time.len()),
    ] {
        if n == 0 {
            return Err(crate::errors::raise(
                "DataError",
                format!(
                    "`{key}`: no samples, but the recording has {} events",
                    events.len()
                ),
            ));
        }
    }
    Ok(())
}

/// The arrays of a [`Recording`], each of its shape (the time axes not compared yet).
fn recording_arrays<'py>(d: &Bound<'py, PyDict>) -> PyResult<Recording> {
    use ndarray::{Ix1, Ix2, Ix3};
    let t = |k| array::<f64>(d, k, &[None]).map(dim::<f64, Ix1>);
    let boxes = |k| array::<f64>(d, k, &[None, Some(N_BOXES), Some(3)]).map(dim::<f64, Ix3>);
    let joints = |k| array::<f64>(d, k, &[None, Some(N_JOINTS)]).map(dim::<f64, Ix2>);
    let hands = |k| array::<f64>(d, k, &[None, Some(2), Some(3)]).map(dim::<f64, Ix3>);
    Ok(Recording {
        box_time: t("box_time")?,
        box_pos: boxes("box_pos")?,
        box_vel: boxes("box_vel")?,
        box_acc: boxes("box_acc")?,
        joint_time: t("joint_time")?,
        joint_pos: joints("joint_pos")?,
        joint_vel: joints("joint_vel")?,
        joint_acc: joints("joint_acc")?,
        hand_pos: hands("hand_pos")?,
        hand_vel: hands("hand_vel")?,
        hand_acc: hands("hand_acc")?,
        contacts: dim(array::<bool>(
            d,
            "contacts",
            &[None, Some(2), Some(N_BOXES)],
        )?),
    })
}

/// Events from the columns [`events`] writes.
fn events_from<'py>(d: &Bound<'py, PyDict>) -> PyResult<Vec<Event>> {
    let f = |k| array::<f64>(d, k, &[None]);
    let i = |k| array::<i64>(d, k, &[None]);
    let (start, end) = (f("start")?, f("end")?);
    let (boxes, directions, hands) = (i("box")?, i("direction")?, i("hand")?);
    let closer = array::<bool>(d, "closer", &[None])?;
    let disp = array::<f64>(d, "displacement", &[None, Some(2)])?;
    let n = start.len();
    same_rows(
        ("start", n),
        &[
            ("end", end.len()),
            ("box", boxes.len()),
            ("direction", directions.len()),
            ("hand", hands.len()),
            ("closer", closer.len()),
            ("displacement", disp.shape()[0]),
        ],
        "event",
    )?;
    (0..n)
        .map(|k| {
            let bad = |what: &str| crate::errors::raise("DataError", format!("event {k}: {what}"));
            let box_index = usize::try_from(boxes[k])
                .ok()
                .filter(|b| *b < N_BOXES)
                .ok_or_else(|| bad("box outside 0..3"))?;
            let direction = u8::try_from(directions[k])
                .ok()
                .and_then(imitgym_env::Direction::from_number)
                .ok_or_else(|| bad("direction outside 1..8"))?;
            let hand = match hands[k] {
                0 => imitgym_sim::Hand::Right,
                1 => imitgym_sim::Hand::Left,
                _ => return Err(bad("hand not 0 (right) or 1 (left)")),
            };
            for (key, t) in [("start", start[k]), ("end", end[k])] {
                if !t.is_finite() {
                    return Err(bad(&format!("`{key}` = {t} is not finite")));
                }
            }
            Ok(Event {
                start: start[k],
                end: end[k],
                box_index,
                direction,
                hand,
                closer: closer[k],
                displacement: [disp[[k, 0]], disp[[k, 1]]],
            })
        })
        .collect()
}

fn dict_item<'py>(d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| crate::errors::raise("DataError", format!("missing `{key}`")))
}

/// An [`Observed`] from the dict [`observed`] writes (events as columns).
pub fn observed_from<'py>(d: &Bound<'py, PyDict>) -> PyResult<Observed> {
    use imitgym_env::{ActionMode, EpisodeKind};
    let kind = match dict_item(d, "kind")?.extract::<String>()?.as_str() {
        "manipulation" => EpisodeKind::Manipulation,
        "gesture" => EpisodeKind::Gesture,
        other => {
            return Err(crate::errors::raise(
                "DataError",
                format!("unknown kind `{other}`"),
            ));
        }
    };
    let mut demonstrations = Vec::new();
    for demo in dict_item(d, "demonstrations")?.try_iter()? {
        let demo = demo?.cast_into::<PyDict>()?;
        demonstrations.push(match kind {
            EpisodeKind::Manipulation => {
                let recording = recording_from(&demo)?;
                let events = events_from(&dict_item(&demo, "events")?.cast_into::<PyDict>()?)?;
                events_have_samples(&recording, &events)?;
                ObservedDemonstration::Manipulation { recording, events }
            }
            EpisodeKind::Gesture => {
                let time: ndarray::Array1<f64> = dim(array::<f64>(&demo, "time", &[None])?);
                let joints: ndarray::Array2<f64> = dim(array::<f64>(
                    &demo,
                    "joints",
                    &[None, Some(GESTURE_JOINTS.len())],
                )?);
                same_rows(
                    ("time", time.len()),
                    &[("joints", joints.nrows())],
                    "time stamp",
                )?;
                ObservedDemonstration::Gesture { time, joints }
            }
        });
    }
    let shoulders: ndarray::Array2<f64> = dim(array::<f64>(d, "shoulders", &[Some(2), Some(3)])?);
    let ranges: ndarray::Array2<f64> =
        dim(array::<f64>(d, "joint_ranges", &[Some(N_JOINTS), Some(2)])?);
    let dt: f64 = dict_item(d, "dt")?.extract()?;
    let horizon: usize = dict_item(d, "horizon")?.extract()?;
    let mode = ActionMode::parse(&dict_item(d, "action_mode")?.extract::<String>()?)
        .map_err(crate::errors::env_err)?;
    let shoulders = [
        [shoulders[[0, 0]], shoulders[[0, 1]], shoulders[[0, 2]]],
        [shoulders[[1, 0]], shoulders[[1, 1]], shoulders[[1, 2]]],
    ];
    let joint_ranges: Vec<[f64; 2]> = ranges.rows().into_iter().map(|r| [r[0], r[1]]).collect();
    let observation_space = Observation::space(
        &joint_ranges,
        &Observation::db_hand_bounds(&shoulders),
        horizon as f64 * dt,
    );
    // The Python front reproduces with the DB humanoid.
    let imitator = ImitatorView {
        name: "db".into(),
        joint_names: JOINT_NAMES.iter().map(|n| n.to_string()).collect(),
        shoulders: shoulders.to_vec(),
        hand_chains: None,
    };
    Ok(Observed {
        kind,
        demonstrations: demonstrations.into(),
        shoulders,
        joint_ranges,
        imitator,
        dt,
        horizon,
        action_mode: mode,
        action_space: mode.space(N_JOINTS, 2, &imitgym_env::HandTargetBox::default()),
        observation_space,
    })
}

/// An [`Observation`] from the dict [`observation`] writes.
pub fn observation_from<'py>(d: &Bound<'py, PyDict>) -> PyResult<Observation> {
    let flat = |k: &str, shape: &[Option<usize>]| -> PyResult<Vec<f64>> {
        Ok(array::<f64>(d, k, shape)?.iter().copied().collect())
    };
    let jp = flat("joint_pos", &[Some(N_JOINTS)])?;
    let jv = flat("joint_vel", &[Some(N_JOINTS)])?;
    let hp = flat("hand_pos", &[Some(2), Some(3)])?;
    let bp = flat("box_pose", &[Some(N_BOXES), Some(7)])?;
    let bv = flat("box_vel", &[Some(N_BOXES), Some(6)])?;
    let t = flat("time", &[Some(1)])?;
    Ok(Observation {
        time: t[0],
        joint_pos: JointValues::from_slice(&jp),
        joint_vel: JointValues::from_slice(&jv),
        hand_pos: HandValues::from_slice(&[[hp[0], hp[1], hp[2]], [hp[3], hp[4], hp[5]]]),
        box_pose: std::array::from_fn(|b| std::array::from_fn(|k| bp[7 * b + k])),
        box_vel: std::array::from_fn(|b| std::array::from_fn(|k| bv[6 * b + k])),
    })
}

/// A [`Reproduction`] from the dict [`reproduction`] writes (events as columns).
pub fn reproduction_from<'py>(d: &Bound<'py, PyDict>) -> PyResult<Reproduction> {
    let recording = recording_from(d)?;
    let events = events_from(&dict_item(d, "events")?.cast_into::<PyDict>()?)?;
    events_have_samples(&recording, &events)?;
    Ok(Reproduction { recording, events })
}
