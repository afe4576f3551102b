//! `imitgym._core.Env`: one `imitgym_env::Env`, the GIL released while it works.

use imitgym_env::{
    Action, ActionMode, CacheSetting, Env, EnvConfig, ImitatorSetting, ReproductionLayout,
    ResetOptions, TaskSpec,
};
use imitgym_robot::{HandSpec, ImitatorOptions, Pose};
use imitgym_sim::render::Camera;
use numpy::{IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;

use crate::convert;
use crate::errors::{env_err, guard, raise};

/// How a cache option from Python reads: `None` the default (`IMITGYM_CACHE` or the platform's
/// cache directory), `"off"`, or a directory.
pub fn cache_setting(cache: Option<&str>) -> CacheSetting {
    match cache {
        None => CacheSetting::Default,
        Some("off") => CacheSetting::Off,
        Some(dir) => CacheSetting::Dir(dir.into()),
    }
}

/// The imitator of Python's keywords: none for the DB humanoid; else the URDF file `imitator`,
/// its hand links `hands` (one or two), their `hand_offsets` (m, in each link's frame; zero by
/// default), the directories of its `package://` packages, its `base` pose (`x, y, z` or
/// `x, y, z, roll, pitch, yaw`; by default the pose `imitgym robot check --base auto` finds),
/// and whether it is `counterbalanced` (`ImitatorOptions::counterbalanced`).
#[allow(clippy::too_many_arguments)] // Python's keyword arguments, passed on
pub fn imitator_setting(
    py: Python<'_>,
    imitator: Option<PathBuf>,
    hands: Option<Vec<String>>,
    hand_offsets: Option<Vec<[f64; 3]>>,
    package_paths: Option<Vec<PathBuf>>,
    base: Option<Vec<f64>>,
    counterbalanced: bool,
    cache: &CacheSetting,
) -> PyResult<ImitatorSetting> {
    let bad = |name: &str, why: &str| raise("OptionError", format!("bad option `{name}`: {why}"));
    let Some(path) = imitator else {
        if hands.is_some()
            || hand_offsets.is_some()
            || package_paths.is_some()
            || base.is_some()
            || counterbalanced
        {
            return Err(bad(
                "hands",
                "hands, hand_offsets, package_paths, base and counterbalanced are options of \
                 an imitator: give imitator= (a URDF file) too",
            ));
        }
        return Ok(ImitatorSetting::Db);
    };
    let links = hands.unwrap_or_default();
    if links.is_empty() || links.len() > 2 {
        return Err(bad("hands", "one or two hand links of the URDF"));
    }
    let offsets = hand_offsets.unwrap_or_else(|| vec![[0.0; 3]; links.len()]);
    if offsets.len() != links.len() {
        return Err(bad("hand_offsets", "one [x, y, z] per hand"));
    }
    let hands = links
        .into_iter()
        .zip(offsets)
        .map(|(link, offset)| HandSpec {
            link,
            offset,
            joints: None,
        })
        .collect();
    let base = match base.as_deref() {
        None => None,
        Some(&[x, y, z]) => Some(Pose {
            xyz: [x, y, z],
            rpy: [0.0; 3],
        }),
        Some(&[x, y, z, r, p, w]) => Some(Pose {
            xyz: [x, y, z],
            rpy: [r, p, w],
        }),
        Some(_) => return Err(bad("base", "[x, y, z] or [x, y, z, roll, pitch, yaw]")),
    };
    let mut options = ImitatorOptions {
        hands,
        base: base.unwrap_or_default(),
        packages: package_paths.unwrap_or_default(),
        mesh_cache: imitgym_env::cache::mesh_cache_dir(cache),
        counterbalanced,
        ..ImitatorOptions::default()
    };
    if base.is_none() {
        // `base=None` is `--base auto`: where a hand reaches every place a box can be put at,
        // else (the manipulation tasks then refuse the robot) the best place found.
        let search = py
            .detach(|| imitgym_env::base_pose::auto_base(&path, &options))
            .map_err(env_err)?;
        options.base = search.best.base;
    }
    Ok(ImitatorSetting::Urdf { path, options })
}

/// The options of one reset, from Python's (`layout`: a reproduction layout's name).
pub fn reset_options(layout: Option<&str>) -> PyResult<ResetOptions> {
    Ok(ResetOptions {
        layout: layout
            .map(ReproductionLayout::parse)
            .transpose()
            .map_err(env_err)?,
    })
}

/// A box space as `(shape, low, high)`.
fn space<'py>(py: Python<'py>, b: &imitgym_env::BoxSpace) -> PyResult<Bound<'py, PyTuple>> {
    let shape = PyTuple::new(py, &b.shape)?;
    let low = PyArray1::from_slice(py, &b.low).reshape(b.shape.clone())?;
    let high = PyArray1::from_slice(py, &b.high).reshape(b.shape.clone())?;
    PyTuple::new(py, [shape.into_any(), low.into_any(), high.into_any()])
}

/// A task's description: `id`, `strategy`, `level`, `description`, `demonstrations`,
/// `horizon_s`, `reproduction` (the layout).
pub fn task_dict<'py>(py: Python<'py>, spec: &TaskSpec) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", &spec.id)?;
    d.set_item("strategy", spec.strategy.name())?;
    d.set_item("level", spec.level)?;
    d.set_item("description", &spec.description)?;
    d.set_item("demonstrations", spec.demonstrations)?;
    d.set_item("horizon_s", spec.horizon_s)?;
    d.set_item("reproduction", spec.layout.reproduction.name())?;
    Ok(d)
}

/// What `step` returns: `(observation, reward, terminated, truncated, info)`.
type StepTuple<'py> = (Bound<'py, PyDict>, f64, bool, bool, Bound<'py, PyDict>);

/// One imitation environment (see `imitgym.ImitgymEnv` for the gymnasium interface).
#[pyclass(module = "imitgym._core", name = "Env")]
pub struct PyEnv {
    env: Env,
}

/// The action of `mode` in `values` (float64, C-contiguous, flat) for a robot with `joints`
/// joints and `hands` hands, checked by Rust.
pub fn action(
    mode: ActionMode,
    joints: usize,
    hands: usize,
    values: &PyReadonlyArray1<'_, f64>,
) -> PyResult<Action> {
    let v = values
        .as_slice()
        .map_err(|e| raise("ActionError", format!("the action array: {e}")))?;
    Action::from_flat(mode, v, joints, hands).map_err(env_err)
}

#[pymethods]
impl PyEnv {
    /// An env of `task` (a built-in id or a task TOML file), reproduced by the DB humanoid or,
    /// with `imitator`, by that URDF robot (see [`imitator_setting`]).
    #[new]
    #[pyo3(signature = (
        task,
        action_mode = "joint_position",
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
        action_mode: &str,
        cache: Option<&str>,
        imitator: Option<PathBuf>,
        hands: Option<Vec<String>>,
        hand_offsets: Option<Vec<[f64; 3]>>,
        package_paths: Option<Vec<PathBuf>>,
        base: Option<Vec<f64>>,
        counterbalanced: bool,
    ) -> PyResult<Self> {
        guard("Env()", || {
            let cache = cache_setting(cache);
            let mut config = EnvConfig::new(task).with_cache(cache.clone());
            config.action_mode = ActionMode::parse(action_mode).map_err(env_err)?;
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
            let env = py.detach(|| Env::new(&config)).map_err(env_err)?;
            Ok(PyEnv { env })
        })
    }

    /// The task's description (see [`task_dict`]).
    fn task<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        task_dict(py, self.env.spec())
    }

    /// Control steps per episode.
    #[getter]
    fn horizon(&self) -> usize {
        self.env.horizon()
    }

    /// Control period (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.env.dt()
    }

    /// The action mode's name.
    #[getter]
    fn action_mode(&self) -> &'static str {
        self.env.action_mode().name()
    }

    /// The observation space: a list of `(name, shape, low, high)`, in observation order.
    fn observation_space<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Vec<(String, Bound<'py, PyTuple>)>> {
        self.env
            .observation_space()
            .entries
            .iter()
            .map(|b| Ok((b.name.to_string(), space(py, b)?)))
            .collect()
    }

    /// The action space: `(shape, low, high)`.
    fn action_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        space(py, &self.env.action_space())
    }

    /// Starts an episode: `(observation, observed)`.
    #[pyo3(signature = (seed = None, layout = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        layout: Option<&str>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        guard("Env.reset", || {
            let options = reset_options(layout)?;
            let env = &mut self.env;
            let (first, observed) = py.detach(|| env.reset(seed, options)).map_err(env_err)?;
            Ok((
                convert::observation(py, &first)?,
                convert::observed(py, &observed)?,
            ))
        })
    }

    /// One control step: `(observation, reward, terminated, truncated, info)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<StepTuple<'py>> {
        guard("Env.step", || {
            let imitator = self.env.imitator();
            let (joints, hands) = (imitator.joint_names.len(), imitator.hands());
            let action = self::action(self.env.action_mode(), joints, hands, &action)?;
            let env = &mut self.env;
            let step = py.detach(|| env.step(&action)).map_err(env_err)?;
            Ok((
                convert::observation(py, &step.observation)?,
                step.reward,
                step.terminated,
                step.truncated,
                convert::step_info(py, &step.info)?,
            ))
        })
    }

    /// The largest frame `render` makes, `(width, height)`: the offscreen buffer of the scene
    /// the imitator reproduces in (`<visual><global offwidth offheight>`).
    #[getter]
    fn max_frame_size(&self) -> (u32, u32) {
        self.env.scene().max_frame_size()
    }

    /// The current state rendered from the named `camera` (OSMesa) with `profile` (`full` or
    /// `rollout`): `(height, width, 3)` uint8. An unknown camera or a frame beyond
    /// `max_frame_size` is an `OptionError`.
    #[pyo3(signature = (camera, width, height, profile = "full"))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        camera: &str,
        width: u32,
        height: u32,
        profile: &str,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        guard("Env.render", || {
            let camera = Camera::Named(camera.to_string());
            let profile = imitgym_sim::render::RenderProfile::from_name(profile)
                .map_err(|e| raise("OptionError", e.to_string()))?;
            let env = &self.env;
            let image = py
                .detach(|| env.render_with(&camera, width, height, profile))
                .map_err(env_err)?;
            let (w, h) = image.dimensions();
            let a = ndarray::Array3::from_shape_vec((h as usize, w as usize, 3), image.into_raw())
                .map_err(|e| raise("RenderError", e.to_string()))?;
            Ok(a.into_pyarray(py))
        })
    }

    /// The current observation.
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::observation(py, &self.env.observe())
    }
}
