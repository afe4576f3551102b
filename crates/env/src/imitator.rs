//! Which robot reproduces the demonstrations: the DB humanoid (the paper's imitator) or a
//! robot of the user's from a URDF (`imitgym-robot`). The demonstrator is always the DB
//! humanoid; the imitator's scene is the same world (table, boxes, cameras) with its robot in
//! the humanoid's place.

use std::path::PathBuf;

use imitgym_robot::{Imitator, ImitatorOptions};
use imitgym_sim::{Hand, Scene};

use crate::EnvError;
use crate::task::{StrategyKind, TaskSpec};

/// Which robot reproduces the demonstrations.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ImitatorSetting {
    /// The DB humanoid, as in the paper.
    #[default]
    Db,
    /// A robot from a URDF file, with its hands (one or two tip links), base pose and package
    /// directories.
    Urdf {
        /// The URDF file.
        path: PathBuf,
        /// Hands, base pose, package directories.
        options: ImitatorOptions,
    },
}

/// The imitator an env reproduces with: its scene and, for the `hand_targets` mode, the
/// joints each hand's IK moves.
#[derive(Debug, Clone)]
pub(crate) struct ImitatorBody {
    /// `db`, or the URDF's robot name.
    pub(crate) name: String,
    /// The world with this robot (the built-in scene for the DB humanoid).
    pub(crate) scene: Scene,
    /// For a URDF robot, the joints of each hand's chain (robot joint names); `None` for the
    /// DB humanoid, whose chains are its trunk and arms.
    pub(crate) chains: Option<Vec<Vec<String>>>,
    /// For a URDF robot, a digest of its MJCF (what its reach is remembered by).
    pub(crate) digest: u128,
}

impl ImitatorBody {
    /// The imitator of `setting`; `db_scene` is the DB humanoid's scene (the demonstrator's).
    pub(crate) fn make(setting: &ImitatorSetting, db_scene: &Scene) -> Result<Self, EnvError> {
        match setting {
            ImitatorSetting::Db => Ok(ImitatorBody {
                name: "db".into(),
                scene: db_scene.clone(),
                chains: None,
                digest: 0,
            }),
            ImitatorSetting::Urdf { path, options } => {
                let robot = Imitator::from_file(path, options)?;
                Ok(ImitatorBody {
                    name: robot.model().name.clone(),
                    scene: Scene::imitator(robot.mjcf())?,
                    chains: Some(robot.hands().iter().map(|h| h.joints.clone()).collect()),
                    digest: xxhash_rust::xxh3::xxh3_128(robot.mjcf().as_bytes()),
                })
            }
        }
    }

    /// Whether this is the DB humanoid.
    pub(crate) fn is_db(&self) -> bool {
        self.chains.is_none()
    }

    /// Number of hands.
    pub(crate) fn hands(&self) -> usize {
        self.scene.layout().hand_sites.len()
    }

    /// Refuses a task this imitator cannot be scored on ([`task_applicable`]), and a task with
    /// boxes when a hand of a URDF robot has no colliding geometry near its point
    /// ([`imitgym_sim::Simulation::hand_contact_gap`] over half a box) or no hand reaches
    /// every place a box can be put at from its base ([`crate::base_pose::reach_points`],
    /// checked by the env's hand IK).
    pub(crate) fn check_task(&self, spec: &TaskSpec) -> Result<(), EnvError> {
        let refuse = |reason: String| EnvError::NotApplicable {
            task: spec.id.clone(),
            imitator: self.name.clone(),
            reason,
        };
        task_applicable(spec.strategy, self.hands()).map_err(|r| refuse(r.into()))?;
        if let Some(chains) = &self.chains
            && spec.strategy != StrategyKind::S4
        {
            if let Some((_, why)) = hands_that_cannot_push(&self.scene)?.into_iter().next() {
                return Err(refuse(why));
            }
            let (reached, of) = crate::base_pose::places_reached(&self.scene, self.digest, chains)?;
            if reached < of {
                return Err(refuse(format!(
                    "from its base a hand reaches only {reached} of the {of} places a box can be \
                     put at (mount it elsewhere: `imitgym robot check --base auto` looks for a \
                     pose)"
                )));
            }
        }
        Ok(())
    }
}

/// The hands of `scene`'s robot that have nothing to touch a box with: no colliding geometry
/// within half a box of their point ([`imitgym_sim::Simulation::hand_contact_gap`] at rest),
/// each with why in a sentence; such a hand passes through what it pushes, and the tasks with
/// boxes refuse the robot (`imitgym robot check` warns).
pub fn hands_that_cannot_push(scene: &Scene) -> Result<Vec<(Hand, String)>, EnvError> {
    let layout = scene.layout();
    let half_box = layout.boxes[0].half_size;
    let at_rest = imitgym_sim::Simulation::new(scene);
    let mut out = Vec::new();
    for &hand in layout.hands() {
        let gap = at_rest.hand_contact_gap(hand)?;
        if gap > half_box {
            let nearest = if gap.is_finite() {
                format!("{gap:.3} m away")
            } else {
                "none".into()
            };
            out.push((
                hand,
                format!(
                    "its {} hand has no colliding geometry within half a box ({half_box:.3} m) \
                     of its hand point (nearest: {nearest}; a link whose URDF has no \
                     <collision>): it would pass through the boxes",
                    hand.name()
                ),
            ));
        }
    }
    Ok(out)
}

/// Whether a task of `strategy` can be scored with an imitator of `hands` hands, and if not,
/// why: the hand tasks (which hand, the closer hand, and discovery, which may draw them) need
/// two. (Gestures are scored on another imitator's hand path.)
pub fn task_applicable(strategy: StrategyKind, hands: usize) -> Result<(), &'static str> {
    match strategy {
        StrategyKind::S31 | StrategyKind::S32 if hands < 2 => {
            Err("the invariant is which hand pushes, and this imitator has one hand")
        }
        StrategyKind::Discover if hands < 2 => Err(
            "the invariant drawn may be which hand pushes (s31, s32), and this imitator has one \
             hand",
        ),
        _ => Ok(()),
    }
}
