#![doc = include_str!("../README.md")]

mod error;
mod hands;
mod mesh;
mod mesh_convert;
mod mjcf;
mod model;
mod preflight;
mod warning;

use std::path::{Path, PathBuf};

pub use error::RobotError;
pub use hands::{HAND_SITES, HandChain, HandSpec, SHOULDER_SITES, resolve_hands};
pub use mesh::{MeshContent, MeshFile, MeshResolver, default_mesh_cache};
pub use mesh_convert::{MAX_MESH_TRIANGLES, MeshPart};
pub use model::{
    Geometry, Inertial, Joint, JointKind, Link, MAX_LINKS, Mimic, Pose, RobotModel, Shape,
};
pub use warning::Warning;

/// Mass of a moving body the URDF gives none (kg): light enough not to change a real robot's
/// dynamics, heavy enough for MuJoCo (which refuses massless moving bodies) at the 2 ms step.
/// Measured by `tests/tests/urdf_imitators.rs` (the test robots hold their rest posture).
pub const DEFAULT_MASS: f64 = 0.01;

/// Principal moments of that default mass (kg m²): a 1 kg/m³-scale 3 cm body.
pub const DEFAULT_INERTIA: f64 = 1e-6;

/// Motor limit of an actuated joint whose URDF gives no positive `effort` (N m, or N for a
/// slide): the DB humanoid's arm torque limit (`docs/ARCHITECTURE.md`).
pub const DEFAULT_EFFORT: f64 = 100.0;

/// Armature of every generated joint (kg m²): URDF has no such field. It stands for the
/// motors' reflected inertia and keeps light distal links well conditioned at the 2 ms step,
/// like the DB humanoid's own 0.05 on the arms; the tracking controller compensates it (it
/// reads the mass matrix). Measured with [`DEFAULT_MASS`].
pub const ARMATURE: f64 = 0.01;

/// The least spread of a body's mass along each principal axis (m) when its inertia is
/// repaired ([`InertiaRepair::Spread`]): 1 mm, below any real link's and enough for MuJoCo
/// (its moments then are at least 2 · mass · 1e-6 kg m², well above its 1e-15 floor, and
/// the joints' [`ARMATURE`] dominates them). Measured by the corpus test, whose iCub has
/// moving bodies of zero inertia (`tests/tests/robot_corpus.rs`).
pub const MIN_SPREAD: f64 = 1e-3;

/// What to do with a body whose inertia is not physical: a principal moment not positive
/// or the triangle inequality broken (published URDFs have all three; MuJoCo refuses them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InertiaRepair {
    /// Raise each second moment of mass to at least `mass · MIN_SPREAD²` on the same axes,
    /// with a [`Warning::InertiaRepaired`] naming the link (the default).
    #[default]
    Spread,
    /// Refuse the robot ([`RobotError::BadInertia`]).
    Refuse,
}

/// Names the imitgym scene (`mjcf/scene.xml`) already uses for bodies, joints, geoms, lights
/// and cameras: a URDF link or joint of one of these names would clash with it.
pub const SCENE_NAMES: [&str; 11] = [
    "world",
    "floor",
    "table",
    "table_top",
    "box_green",
    "box_pink",
    "box_blue",
    "key",
    "fill",
    "overview",
    "top",
];

/// How to make an imitator of a URDF.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImitatorOptions {
    /// One or two hands.
    pub hands: Vec<HandSpec>,
    /// Where the URDF's root link goes in the world (default: the origin, where the DB
    /// humanoid's pelvis stands, 0.15 m behind the table's front edge).
    pub base: Pose,
    /// Directories holding the URDF's `package://` packages (then `ROS_PACKAGE_PATH`).
    pub packages: Vec<PathBuf>,
    /// Where meshes MuJoCo cannot load are converted to (default [`default_mesh_cache`]).
    pub mesh_cache: Option<PathBuf>,
    /// What to do with a non-physical inertia.
    pub inertia: InertiaRepair,
    /// Whether the robot's weight is carried outside its motors (MuJoCo's `gravcomp` on every
    /// link: a passive force, which the motors' torque limits do not bound), as a
    /// counterbalance its URDF does not describe carries it: Baxter's shoulder springs, the
    /// PR2's counterweights. Off by default: the motors then hold the robot up within their
    /// `<limit effort>`, and a robot whose motors cannot hold its arm raised flails (Baxter's
    /// 50 N m shoulders; the README's corpus table has it both ways). The rest posture is the
    /// same either way (`imitgym_sim`'s rest: let down where the motors alone could not hold
    /// it).
    pub counterbalanced: bool,
}

/// A URDF robot made ready for the scene: checked, its hands' chains found, its MJCF written.
#[derive(Debug, Clone)]
pub struct Imitator {
    model: RobotModel,
    hands: Vec<HandChain>,
    base: Pose,
    mjcf: String,
    warnings: Vec<Warning>,
}

impl Imitator {
    /// Reads `urdf` and makes the imitator `options` describe.
    pub fn from_file(
        urdf: impl AsRef<Path>,
        options: &ImitatorOptions,
    ) -> Result<Self, RobotError> {
        let model = RobotModel::from_file(urdf, &options.packages, options.mesh_cache.as_deref())?;
        let imitator = Self::build(model, &options.hands, options.base, options.counterbalanced)?;
        if options.inertia == InertiaRepair::Refuse
            && let Some(Warning::InertiaRepaired { link, moments }) = imitator
                .warnings
                .iter()
                .find(|w| matches!(w, Warning::InertiaRepaired { .. }))
        {
            return Err(RobotError::BadInertia {
                link: link.clone(),
                moments: *moments,
            });
        }
        Ok(imitator)
    }

    /// The imitator of a checked `model` with `hands`, its root at `base` (not counterbalanced:
    /// see [`ImitatorOptions::counterbalanced`]).
    pub fn new(model: RobotModel, hands: &[HandSpec], base: Pose) -> Result<Self, RobotError> {
        Self::build(model, hands, base, false)
    }

    fn build(
        model: RobotModel,
        hands: &[HandSpec],
        base: Pose,
        counterbalanced: bool,
    ) -> Result<Self, RobotError> {
        for l in &model.links {
            if l.name != "world" && SCENE_NAMES.contains(&l.name.as_str()) {
                return Err(RobotError::NameClash {
                    kind: "link",
                    name: l.name.clone(),
                });
            }
        }
        for j in &model.joints {
            if SCENE_NAMES.contains(&j.name.as_str()) {
                return Err(RobotError::NameClash {
                    kind: "joint",
                    name: j.name.clone(),
                });
            }
        }
        for (field, v) in [("base xyz", base.xyz), ("base rpy", base.rpy)] {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(RobotError::BadNumber {
                    element: "imitator",
                    name: model.name.clone(),
                    field,
                    value: *x,
                    expected: "finite",
                });
            }
        }
        let hands = resolve_hands(&model, hands)?;
        let (mjcf, written) = mjcf::write(&model, &hands, &base, counterbalanced);
        let mut warnings = model.warnings.clone();
        warnings.extend(written);
        Ok(Imitator {
            model,
            hands,
            base,
            mjcf,
            warnings,
        })
    }

    /// The checked robot.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The hands, in order (the first is the scene's `r_hand`).
    pub fn hands(&self) -> &[HandChain] {
        &self.hands
    }

    /// The root link's pose in the world.
    pub fn base(&self) -> Pose {
        self.base
    }

    /// The joints a motor drives, in the order of the MJCF's actuators (and of the action).
    pub fn actuated_joints(&self) -> Vec<&Joint> {
        self.model.actuated().collect()
    }

    /// The MJCF robot: a `<mujoco>` document that compiles alone and can be included in the
    /// imitgym scene in place of the DB humanoid. Mesh files are referenced by their resolved
    /// paths.
    pub fn mjcf(&self) -> &str {
        &self.mjcf
    }

    /// Everything the conversion changed (reading and writing).
    pub fn warnings(&self) -> &[Warning] {
        &self.warnings
    }
}
