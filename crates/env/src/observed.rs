//! What an imitator may see of an episode, and what only the harness may know.
//!
//! The benchmark's fairness rests on this split. [`Observed`] is the episode as the paper's
//! robot perceived it (Section 3.2): the five demonstrations as recorded (boxes at 60 Hz,
//! joints and hands at 100 Hz, with derivatives; for gestures the four noisy joint channels
//! only), their event segmentation by the env's perception ([`crate::events`]), the robot's
//! own body (shoulders, joint ranges), the control period, the horizon and the spaces, and
//! whether it is a manipulation or a gesture episode. It holds neither the task id (which
//! names the strategy), nor the seed, nor what the demonstrator did.
//!
//! [`GroundTruth`] is the answer: strategy, invariant, pushes, letters, variations, layouts,
//! the seed. [`crate::Env::ground_truth`] gives it to the harness; agents under evaluation
//! get [`Observed`] only (see [`crate::Agent`]), and agents that take the truth are
//! [`crate::PrivilegedAgent`]s, labelled so in every report.
//!
//! What an agent may read compiles:
//! ```
//! fn fine(o: &imitgym_env::Observed) -> (usize, usize, f64) {
//!     (o.demonstrations.len(), o.horizon, o.demonstrations[0].events().len() as f64 * o.dt)
//! }
//! ```
//! ```compile_fail
//! // The observed view has no seed ...
//! fn peek(o: &imitgym_env::Observed) -> u64 { o.seed }
//! ```
//! ```compile_fail
//! // ... and no task id.
//! fn peek(o: &imitgym_env::Observed) -> String { o.task.clone() }
//! ```
//! ```compile_fail
//! // An observed demonstration has no pushes.
//! fn peek(d: &imitgym_env::ObservedDemonstration) -> usize { d.pushes.len() }
//! ```
//! ```compile_fail
//! // The seed-to-invariant path is private.
//! use rand::SeedableRng;
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
//! let _ = imitgym_env::Invariant::draw(imitgym_env::StrategyKind::S11, &mut rng);
//! ```

use std::sync::Arc;

use imitgym_sim::{JointValues, Recording};
use ndarray::{Array1, Array2};
use serde::Serialize;
use serde::ser::SerializeStruct;

use crate::demonstrator::Push;
use crate::events::Event;
use crate::gesture::{GESTURE_JOINTS, GestureVariation, Letter};
use crate::invariant::Invariant;
use crate::layout::BoxLayout;
use crate::spaces::{ActionMode, BoxSpace, DictSpace};
use crate::task::StrategyKind;

/// Whether an episode is about boxes (levels 1–3) or a gesture (level 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum EpisodeKind {
    /// The demonstrator moves boxes; the demonstrations are recordings with events.
    Manipulation,
    /// The demonstrator draws in the air; the demonstrations are joint channels.
    Gesture,
}

/// One demonstration as the imitator perceived it.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // one per demonstration, five per episode, shared in an Arc
pub enum ObservedDemonstration {
    /// A manipulation: the recorded dataset D = {X̄, X̄_O, Θ̄} and its events.
    Manipulation {
        /// Boxes at 60 Hz, joints, hands and hand–box contacts at 100 Hz, with derivatives.
        recording: Recording,
        /// The event segmentation of the recording (hits with box, direction, hand and
        /// close-far), by the env's perception.
        events: Vec<Event>,
    },
    /// A gesture: the four joint channels of the drawing arm ([`GESTURE_JOINTS`]), with the
    /// sensor noise of the paper's motion-capture suit.
    Gesture {
        /// Sample times (s, from 0, 100 Hz).
        time: Array1<f64>,
        /// Joint angles (rad), shape (T, 4), columns in [`GESTURE_JOINTS`] order.
        joints: Array2<f64>,
    },
}

impl ObservedDemonstration {
    /// The events (none for a gesture).
    pub fn events(&self) -> &[Event] {
        match self {
            ObservedDemonstration::Manipulation { events, .. } => events,
            ObservedDemonstration::Gesture { .. } => &[],
        }
    }

    /// The recording of a manipulation demonstration.
    pub fn recording(&self) -> Option<&Recording> {
        match self {
            ObservedDemonstration::Manipulation { recording, .. } => Some(recording),
            ObservedDemonstration::Gesture { .. } => None,
        }
    }
}

/// Serialises a [`Recording`]'s arrays (as nested lists) under their field names.
pub(crate) fn serialize_recording<S: serde::Serializer>(
    r: &Recording,
    serializer: S,
) -> Result<S::Ok, S::Error> {
    let mut s = serializer.serialize_struct("Recording", 12)?;
    s.serialize_field("box_time", &r.box_time)?;
    s.serialize_field("box_pos", &r.box_pos)?;
    s.serialize_field("box_vel", &r.box_vel)?;
    s.serialize_field("box_acc", &r.box_acc)?;
    s.serialize_field("joint_time", &r.joint_time)?;
    s.serialize_field("joint_pos", &r.joint_pos)?;
    s.serialize_field("joint_vel", &r.joint_vel)?;
    s.serialize_field("joint_acc", &r.joint_acc)?;
    s.serialize_field("hand_pos", &r.hand_pos)?;
    s.serialize_field("hand_vel", &r.hand_vel)?;
    s.serialize_field("hand_acc", &r.hand_acc)?;
    s.serialize_field("contacts", &r.contacts)?;
    s.end()
}

struct RecordingSer<'a>(&'a Recording);

impl Serialize for RecordingSer<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serialize_recording(self.0, serializer)
    }
}

impl Serialize for ObservedDemonstration {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            ObservedDemonstration::Manipulation { recording, events } => {
                let mut s = serializer.serialize_struct("ObservedDemonstration", 3)?;
                s.serialize_field("kind", "manipulation")?;
                s.serialize_field("recording", &RecordingSer(recording))?;
                s.serialize_field("events", events)?;
                s.end()
            }
            ObservedDemonstration::Gesture { time, joints } => {
                let mut s = serializer.serialize_struct("ObservedDemonstration", 4)?;
                s.serialize_field("kind", "gesture")?;
                s.serialize_field("joint_names", &GESTURE_JOINTS)?;
                s.serialize_field("time", time)?;
                s.serialize_field("joints", joints)?;
                s.end()
            }
        }
    }
}

/// The episode as the imitator may see it. Cheap to clone (the demonstrations are shared).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Observed {
    /// Manipulation or gesture.
    pub kind: EpisodeKind,
    /// The demonstrations, in the order they were performed.
    pub demonstrations: Arc<[ObservedDemonstration]>,
    /// The demonstrator's shoulder positions at rest (m; right, left): the reference of
    /// close-far in the demonstrations.
    pub shoulders: [[f64; 3]; 2],
    /// The imitator's joint ranges (rad, m for a slide), in its joint order (the SL order,
    /// [`imitgym_sim::JOINT_NAMES`], on the DB humanoid).
    pub joint_ranges: Vec<[f64; 2]>,
    /// The imitator: its name, joints and hands.
    pub imitator: ImitatorView,
    /// Control period (s).
    pub dt: f64,
    /// Control steps in the reproduction.
    pub horizon: usize,
    /// How the imitator acts.
    pub action_mode: ActionMode,
    /// The action space.
    pub action_space: BoxSpace,
    /// The observation space.
    pub observation_space: DictSpace,
}

/// What an agent is told of the robot it reproduces with (the demonstrator is always the DB
/// humanoid).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImitatorView {
    /// `db` for the DB humanoid, else the URDF's robot name.
    pub name: String,
    /// Its actuated joints, in action and observation order.
    pub joint_names: Vec<String>,
    /// Its shoulders at rest (m), one per hand (right, then left): the reference of close-far
    /// in its reproduction. One entry for a one-armed imitator.
    pub shoulders: Vec<[f64; 3]>,
    /// For an imitator from URDF, the joints each hand's IK moves (what
    /// [`crate::HandTargetIk::new`] takes); `None` for the DB humanoid (its trunk and arms).
    pub hand_chains: Option<Vec<Vec<String>>>,
}

impl ImitatorView {
    /// Whether the imitator is the DB humanoid (which has no hands' chains of its own: its
    /// trunk and arms).
    pub fn is_db(&self) -> bool {
        self.hand_chains.is_none()
    }

    /// Number of hands.
    pub fn hands(&self) -> usize {
        self.shoulders.len()
    }
}

impl Observed {
    /// Maps joint angles to a `joint_position` action in [−1, 1] (clipped) over the joint ranges.
    pub fn normalize_joint_position(&self, q: &[f64]) -> Vec<f64> {
        normalize_joint_position(&self.joint_ranges, q)
    }

    /// The inverse of [`Observed::normalize_joint_position`] (values outside [−1, 1] clipped).
    pub fn denormalize_joint_position(&self, a: &[f64]) -> JointValues {
        denormalize_joint_position(&self.joint_ranges, a)
    }
}

/// See [`Observed::normalize_joint_position`].
pub(crate) fn normalize_joint_position(ranges: &[[f64; 2]], q: &[f64]) -> Vec<f64> {
    ranges
        .iter()
        .zip(q)
        .map(|([lo, hi], q)| (2.0 * (q - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0))
        .collect()
}

/// See [`Observed::denormalize_joint_position`].
pub(crate) fn denormalize_joint_position(ranges: &[[f64; 2]], a: &[f64]) -> JointValues {
    let mut q = JointValues::with_len(ranges.len());
    for (i, (q, [lo, hi])) in q.iter_mut().zip(ranges).enumerate() {
        *q = lo + (a.get(i).copied().unwrap_or(0.0).clamp(-1.0, 1.0) + 1.0) * 0.5 * (hi - lo);
    }
    q
}

/// What the demonstrator did in one demonstration (ground truth).
#[derive(Debug, Clone, PartialEq)]
pub struct DemonstrationTruth {
    /// The layout it started from.
    pub layout: BoxLayout,
    /// The pushes, in order (empty for gestures).
    pub pushes: Vec<Push>,
    /// For gestures: the letter, how this performance varied, and the noise-free recording.
    pub gesture: Option<GestureTruth>,
}

/// The truth of one gesture demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct GestureTruth {
    /// The letter drawn.
    pub letter: Letter,
    /// Amplitude, speed, warp and noise of this performance.
    pub variation: GestureVariation,
    /// What the recorder saw, before the sensor noise was added.
    pub recording: Recording,
}

/// Everything true about an episode: for the harness and for privileged agents only.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// The task id.
    pub task: String,
    /// The episode's seed.
    pub seed: u64,
    /// The invariant the demonstrations share (its strategy is the true one, also for
    /// `discover`).
    pub invariant: Invariant,
    /// What the demonstrator did, per demonstration.
    pub demonstrations: Arc<[DemonstrationTruth]>,
    /// Where the boxes stood when the reproduction began.
    pub reproduction_layout: BoxLayout,
    /// A relocated reproduction of a manipulation episode whose layout was drawn around what
    /// was recorded ([`crate::layout::BoxLayout::relocated`]) rather than reserved before the
    /// demonstrations: none could be demonstrated around ([`crate::RESERVED_LAYOUT_ATTEMPTS`]),
    /// or the reserved one was not clear of what was recorded.
    pub reproduction_layout_redrawn: bool,
}

impl GroundTruth {
    /// The true strategy.
    pub fn strategy(&self) -> StrategyKind {
        self.invariant.strategy()
    }
}
