//! Loading the MJCF scene and resolving its named layout.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_auxiliary::MjVfs;

use crate::SimError;
use crate::layout::{Layout, N_JOINTS};

/// The scene shipped with imitgym (`mjcf/scene.xml`), compiled into the library so that it
/// works from any directory and from the Python wheel.
pub(crate) const SCENE_XML: &str = include_str!("../../../mjcf/scene.xml");
/// The robot, included by [`SCENE_XML`].
const ROBOT_XML: &str = include_str!("../../../mjcf/db_humanoid.xml");

/// The built-in scene's MJCF files, `(name, text)`: `scene.xml`, which includes
/// `db_humanoid.xml`. Written into one directory they load with any MuJoCo 3.17 (the Python
/// benchmark loads them with the `mujoco` package to compare a pure-Python env on the same
/// scene).
pub const BUILTIN_MJCF: [(&str, &str); 2] =
    [("scene.xml", SCENE_XML), ("db_humanoid.xml", ROBOT_XML)];

/// The rest posture, in joint order: arms forward with the elbows bent so that the hands wait
/// 10 cm above the table's front edge, the head tilted down toward the table, trunk and legs
/// straight. An assumption (the paper only says "rest positions"); it is the posture the
/// tracker holds in `crates/sim/tests/tracking.rs` and the IK's null-space pull.
pub const REST_POSTURE: [f64; N_JOINTS] = [
    0.0, 0.0, 0.0, // B_TR, B_TAA, B_TFE
    -0.2, -0.75, 0.0, 1.5, 0.0, 0.0, 0.0, // right arm SFE..WAA
    -0.2, -0.75, 0.0, 1.5, 0.0, 0.0, 0.0, // left arm
    0.35, 0.0, 0.0, // B_HN, B_HT, B_HR
    0.0, 0.0, 0.0, 0.0, // eyes
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, // legs
];

/// A compiled MuJoCo model with imitgym's named layout. Cheap to clone (shared `Arc`s).
#[derive(Debug, Clone)]
pub struct Scene {
    model: Arc<MjModel>,
    layout: Arc<Layout>,
    source: Option<PathBuf>,
    builtin: bool,
}

impl Scene {
    /// The scene shipped with imitgym: the DB humanoid, the table and three boxes.
    pub fn builtin() -> Result<Self, SimError> {
        crate::init();
        let mut vfs = MjVfs::new();
        for (name, text) in BUILTIN_MJCF {
            vfs.add_from_buffer(name, text.as_bytes())
                .map_err(|e| SimError::ModelCompile {
                    path: None,
                    message: format!("virtual file {name}: {e}"),
                })?;
        }
        let model =
            MjModel::from_xml_vfs("scene.xml", &vfs).map_err(|e| SimError::ModelCompile {
                path: None,
                message: model_error(e),
            })?;
        let mut scene = Self::from_model(model, None)?;
        scene.builtin = true;
        Ok(scene)
    }

    /// Loads an MJCF file (its `<include>`s are resolved relative to it).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, SimError> {
        crate::init();
        let path = path.as_ref();
        // MuJoCo's message for a missing file is terse; say which file and why.
        let meta = std::fs::metadata(path).map_err(|e| SimError::ModelFile {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        if !meta.is_file() {
            // MuJoCo would try to read a directory as a file ("File size over 2GB").
            return Err(SimError::ModelFile {
                path: path.to_path_buf(),
                reason: "a directory, not an MJCF file".into(),
            });
        }
        let model = MjModel::from_xml(path).map_err(|e| SimError::ModelCompile {
            path: Some(path.to_path_buf()),
            message: model_error(e),
        })?;
        Self::from_model(model, Some(path.to_path_buf()))
    }

    /// Compiles a self-contained MJCF string (no `<include>` of other files).
    pub fn from_xml_string(xml: &str) -> Result<Self, SimError> {
        crate::init();
        let model = MjModel::from_xml_string(xml).map_err(|e| SimError::ModelCompile {
            path: None,
            message: model_error(e),
        })?;
        Self::from_model(model, None)
    }

    /// A scene of a model compiled elsewhere (it must have imitgym's named layout).
    pub(crate) fn from_compiled(model: MjModel) -> Result<Self, SimError> {
        Self::from_model(model, None)
    }

    /// A scene of another imitator compiled elsewhere ([`Layout::resolve_imitator`]).
    pub(crate) fn from_imitator(model: MjModel) -> Result<Self, SimError> {
        let layout = Layout::resolve_imitator(&model)?;
        Ok(Scene {
            model: Arc::new(model),
            layout: Arc::new(layout),
            source: None,
            builtin: false,
        })
    }

    fn from_model(model: MjModel, source: Option<PathBuf>) -> Result<Self, SimError> {
        let layout = Layout::resolve(&model)?;
        Ok(Scene {
            model: Arc::new(model),
            layout: Arc::new(layout),
            source,
            builtin: false,
        })
    }

    /// Whether this is [`Scene::builtin`] (whose content is fixed by the build, so that what is
    /// computed on it can be cached by the build's identity alone).
    pub fn is_builtin(&self) -> bool {
        self.builtin
    }

    /// The compiled model.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }

    /// The named layout.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The named layout, shared.
    pub(crate) fn layout_arc(&self) -> Arc<Layout> {
        Arc::clone(&self.layout)
    }

    /// The file the scene came from, if any.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// Physics time step (s).
    pub fn timestep(&self) -> f64 {
        self.model.opt().timestep
    }

    /// Total mass of the robot (every body except the world, the table and the boxes), kg.
    pub fn robot_mass(&self) -> f64 {
        let masses = self.model.body_mass();
        let roots = self.model.body_rootid();
        let pelvis = self.model.name_to_id(MjtObjBase::mjOBJ_BODY, "pelvis");
        (0..masses.len())
            .filter(|&b| pelvis.is_some_and(|p| roots[b] as usize == p))
            .map(|b| masses[b])
            .sum()
    }

    /// Id of the camera with this name.
    pub fn camera_id(&self, name: &str) -> Result<usize, SimError> {
        camera_id(&self.model, name)
    }

    /// The largest frame the model's offscreen buffer allows (`<visual><global offwidth
    /// offheight>`).
    pub fn max_frame_size(&self) -> (u32, u32) {
        let g = &self.model.vis().global;
        (g.offwidth as u32, g.offheight as u32)
    }

    /// The names of the model's cameras, in model order.
    pub fn camera_names(&self) -> Vec<&str> {
        (0..self.model.ffi().ncam as usize)
            .filter_map(|c| self.model.id_to_name(MjtObjBase::mjOBJ_CAMERA, c))
            .collect()
    }
}

/// Id of `model`'s camera `name`.
pub(crate) fn camera_id(model: &MjModel, name: &str) -> Result<usize, SimError> {
    model
        .name_to_id(MjtObjBase::mjOBJ_CAMERA, name)
        .ok_or_else(|| SimError::UnknownCamera {
            name: name.to_string(),
            cameras: (0..model.ffi().ncam as usize)
                .filter_map(|c| model.id_to_name(MjtObjBase::mjOBJ_CAMERA, c))
                .map(str::to_string)
                .collect(),
        })
}

pub(crate) fn model_error(e: MjModelError) -> String {
    match e {
        MjModelError::LoadFailed(message) => message,
        other => other.to_string(),
    }
}
