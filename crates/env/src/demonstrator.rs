//! The scripted demonstrator: performs the task five times, each in a freshly jittered and
//! shuffled layout, varying everything that is not the invariant.

use imitgym_sim::{
    BoxPose, Clearance, Command, Hand, IkMethod, JointReference, JointTrajectory, N_BOXES,
    N_JOINTS, REST_POSTURE, ReachError, ReachPlanner, Recorder, Recording, Scene, Simulation,
    Sweep,
};
use rand::Rng;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rayon::prelude::*;
use std::collections::{BTreeSet, HashMap};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::EnvError;
use crate::aim::{PushDrift, starting_aim};
use crate::direction::Direction;
use crate::events::{Event, is_closer, segment};
use crate::invariant::Invariant;
use crate::layout::{BoxLayout, RELOCATION_ARM_CLEARANCE, Stroke, point_segment};
use crate::observed::{DemonstrationTruth, GestureTruth, ObservedDemonstration};

/// The paper's hand–object distance |C| (m): "three points, located 10 cm to the right of the
/// box, at the center of the box and 10 cm to the left of the box" (Section 3.1).
pub const HAND_OBJECT_DISTANCE: f64 = 0.10;
/// Height above the box centre of the approach and retreat points (m), so that the hand comes
/// down behind the box instead of sweeping across the table.
pub const APPROACH_HEIGHT: f64 = 0.10;
/// Duration of each leg of a push (s): 10 cm legs at a peak speed of about 47 cm/s (minimum
/// jerk). The paper gives no timing; a push (all its legs, the return and the settling: 371
/// control steps) is what a reset costs, so the legs are as brisk as a person's. At 0.6 s the
/// same pushes took 560 steps and moved the boxes as far.
pub const LEG_TIME_S: f64 = 0.4;
/// Duration of the first leg, from rest to above the run-up point (s): up to 40 cm.
pub const APPROACH_TIME_S: f64 = 0.6;
/// Duration of the return to above the hand's rest position (s).
pub const RETURN_TIME_S: f64 = 0.5;
/// Held still at the end of a demonstration (s), so that the boxes come to rest.
pub const SETTLE_S: f64 = 0.2;
/// How far a push carries the box's centre (m): the hand ends 10 cm past the box's start,
/// pushing the box ahead of its plate (half the box plus half the plate); measured 13.6–14.1 cm
/// in `crates/sim/tests/reach.rs`, and at the demonstrator's speeds ([`LEG_TIME_S`]) a median
/// of 14.3 cm (11.9–19.0) over the 30 pushes of hand-choice seeds 1 and 2 (`imitgym
/// demonstrate`, the events' dx, dy).
pub const PUSH_TRAVEL: f64 = 0.145;
/// Minimum distance (m) between another box's centre and the path of the pushed box or of the
/// hand's run-up: one box width plus margin, so that a push never touches a second box.
pub const CLEARANCE: f64 = 0.10;
/// A box that moved less than this (m) during someone else's push was left alone (well below
/// the segmentation's hit threshold).
pub const UNTOUCHED_TOLERANCE: f64 = 0.005;
/// Layouts the demonstrator tries for one demonstration before giving up: a fixed direction or
/// order is not always clear and reachable in every arrangement, and the last demonstration
/// must also give every nuisance a second value (`crates/agents/tests/benchmark.rs` runs
/// every task through it). A layout in which no push can start the demonstration costs only
/// planning, so the bound is generous: with three pushes in a fixed direction (box-direction,
/// seed 0, d6) 24 layouts were not enough.
pub const MAX_LAYOUT_ATTEMPTS: usize = 64;
/// Least distance (m) that a planned push may bring either arm's geoms (hand, forearm, upper
/// arm) to a box other than the pushed one, checked on the plan (every [`CLEARANCE_STRIDE`]
/// control steps) before it is simulated, so that pushes bound to knock another box are not
/// simulated at all. Zero: the plan's geoms must not overlap the box. Measured on hand-choice
/// and box-sequence, seed 1 (82 planned pushes, each also simulated): of the 31 plans that
/// overlapped a box, 28 moved it in simulation; of the 51 that did not, 2 did; a 1 cm margin
/// would have caught those 2 but also rejected 10 pushes that went as planned.
pub const PLANNED_CLEARANCE: f64 = 0.0;
/// Plans that the look-ahead of one push may make (`Demonstrator::completable`): the later
/// pushes of a demonstration are planned on the predicted box positions before a push is
/// simulated; past this many plans it stops looking and lets the simulation decide (box-sequence
/// seed 1 made 500 plans, 10 s, without a bound; `imitgym demonstrate` prints the profile).
pub const LOOKAHEAD_PLANS: usize = 24;
/// Look-ahead judgements kept before the memo is cleared (memory bound only).
const LOOKAHEAD_MEMO: usize = 4096;
/// Plans kept before the plan memo is cleared (memory bound only: a plan is about 24 kB, so
/// 512 are 12 MB). The look-ahead plans the same push again and again (hand-closest seed 3:
/// 3 000 plans, 720 of them different), and every plan is made on a fresh QP solver, so a
/// remembered plan is exactly the one planning again would make.
const PLAN_MEMO: usize = 512;
/// Plans whose arm poses are kept before the sweep memo is cleared (memory bound only: a
/// plan's sweep is about 35 kB, the four colliding arm geoms (a forearm capsule and a hand box
/// each side) at about 90 postures, so 128 are 4.5 MB, freed with the plans after each set of
/// demonstrations; hand-closest seed 2005's peak resident memory went from 88 to 105 MB with
/// its six demonstrators' memos). The look-ahead checks the same plan
/// against other boxes again and again (hand-closest seed 2005: 1 888 checks of 433 plans),
/// and a sweep holds exactly the poses `mj_kinematics` gives at each of its postures.
const SWEEP_MEMO: usize = 128;

/// What a push's plan is a function of: the start posture, the box position, the direction,
/// the hand and the aim (as bits).
type PlanKey = ([u64; N_JOINTS], [u64; 3], usize, usize, u64);
/// Control steps between the postures of a plan checked against [`PLANNED_CLEARANCE`].
pub const CLEARANCE_STRIDE: usize = 4;
/// Margin (m) beyond [`RELOCATION_ARM_CLEARANCE`] that a planned push keeps from the reserved
/// reproduction boxes ([`BoxLayout::reserved`]): the plan is checked every
/// [`CLEARANCE_STRIDE`] control steps and tracked within millimetres, and the recorded motion
/// is checked against [`RELOCATION_ARM_CLEARANCE`] afterwards (`Env::reset`), so the plan keeps
/// a centimetre more.
pub const RESERVED_PLAN_MARGIN: f64 = 0.01;

/// How far inside its 45° sector (rad) a push's displacement must be for the demonstrator to
/// keep it: 5°. The verification measures the box's displacement over the whole push, the
/// perception (`crate::events`) over the spell in which the box moved faster than
/// [`MOVING_SPEED`](crate::events::MOVING_SPEED), sampled at 60 Hz; the slow creep outside that
/// spell turns the direction by a degree or two. Without a margin, 2 of the 350 episodes of
/// the 50-seed run of `crates/agents/tests/benchmark.rs` (hand-choice and discover) had a push
/// within a degree of a sector boundary, perceived in the neighbouring direction.
pub const DIRECTION_MARGIN: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// How much nearer (m) one shoulder must be than the other to a box the demonstrator pushes:
/// 1 cm. The demonstrator records close-far where it planned the push, the perception
/// (`crate::events`) where the box started to move, a few millimetres on; the difference of
/// the two distances changes by at most twice the box's displacement, so 1 cm covers 5 mm.
/// Without it, 1 of the 350 episodes of the 50-seed run of `crates/agents/tests/benchmark.rs`
/// (box-direction seed 9439201701055786312, demonstration 4) had a push recorded "closer" and
/// perceived "farther".
pub const CLOSE_FAR_MARGIN: f64 = 0.01;

/// Whether a box at `p` is nearer one shoulder than the other by [`CLOSE_FAR_MARGIN`].
pub fn close_far_is_clear(p: [f64; 3], shoulders: &[[f64; 3]; 2]) -> bool {
    let d = |s: &[f64; 3]| (0..3).map(|k| (s[k] - p[k]).powi(2)).sum::<f64>().sqrt();
    (d(&shoulders[0]) - d(&shoulders[1])).abs() >= CLOSE_FAR_MARGIN
}

/// Margin (m) between a pushed box's final centre and the table's edges.
pub const TABLE_EDGE_MARGIN: f64 = 0.06;
/// Table top extent in x and y (m), from `mjcf/scene.xml`.
pub const TABLE_X: [f64; 2] = [0.15, 0.75];
/// Table top half-width in y (m).
pub const TABLE_HALF_Y: f64 = 0.45;

/// How the demonstrator's motions are sent to the controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tracking {
    /// Position, velocity and acceleration of the planned trajectory (the demonstrator).
    Feedforward,
    /// Joint targets only, one per control step, as an imitator's `joint_position` actions
    /// would be (the oracle agent).
    Hold,
}

/// One push: which box, which way, which hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Push {
    /// The box.
    pub box_index: usize,
    /// The direction.
    pub direction: Direction,
    /// The hand.
    pub hand: Hand,
    /// Whether that hand was the closer one (ground truth of close-far).
    pub closer: bool,
}

/// One demonstration: what was recorded, what was done, and the segmentation.
#[derive(Debug, Clone)]
pub struct Demonstration {
    /// The recorded dataset D = {X̄, X̄_O, Θ̄}.
    pub recording: Recording,
    /// The layout it started from.
    pub layout: BoxLayout,
    /// What the demonstrator did, in order (ground truth; empty for gestures).
    pub pushes: Vec<Push>,
    /// The event segmentation of the recording.
    pub events: Vec<Event>,
    /// For gestures: the letter's performance, with the four noisy joint recordings.
    pub gesture: Option<crate::gesture::GestureDemo>,
}

/// A property of the pushes that is not the invariant: it must take at least two values within
/// every episode, so that the invariant is the one thing all five demonstrations share (the
/// unique maximum of the paper's eq. 5–8, and of the sequence frequency for s12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Nuisance {
    /// Which box was moved.
    Box,
    /// The compass direction it was moved in.
    Direction,
    /// The hand that moved it.
    Hand,
    /// Whether that hand was the closer one.
    CloseFar,
    /// The order in which a demonstration moved the three boxes.
    Order,
}

impl Nuisance {
    /// The nuisances of `invariant`: everything a demonstration does that the invariant leaves
    /// free.
    pub fn of(invariant: &Invariant) -> &'static [Nuisance] {
        use Nuisance::*;
        match invariant {
            Invariant::Box(_) | Invariant::Sequence(_) => &[Direction, Hand, CloseFar],
            // Every box is moved in each demonstration (`pushes_per_demonstration`), so the
            // order in which they are moved is free too: if it never changed, the sequence
            // frequency (s12) would tie with the invariant.
            Invariant::Direction(_) => &[Box, Hand, CloseFar, Order],
            Invariant::Hand(_) => &[Box, Direction, CloseFar, Order],
            Invariant::ClosestHand => &[Box, Direction, Hand, Order],
            Invariant::Letter(_) => &[],
        }
    }

    /// The distinct values this nuisance takes over `demos` (the pushes of each
    /// demonstration). An order is only counted for a demonstration that moved all three boxes.
    pub fn values<'a>(self, demos: impl IntoIterator<Item = &'a [Push]>) -> BTreeSet<usize> {
        let mut values = BTreeSet::new();
        for pushes in demos {
            match self {
                Nuisance::Order => {
                    if pushes.len() == N_BOXES {
                        values.insert(pushes.iter().fold(0, |acc, p| acc * N_BOXES + p.box_index));
                    }
                }
                _ => values.extend(pushes.iter().map(|p| match self {
                    Nuisance::Box => p.box_index,
                    Nuisance::Direction => p.direction.index(),
                    Nuisance::Hand => p.hand.index(),
                    _ => usize::from(p.closer),
                })),
            }
        }
        values
    }

    /// The nuisances of `invariant` that take fewer than two values over `demos`.
    pub fn unvaried<'a>(
        invariant: &Invariant,
        demos: impl IntoIterator<Item = &'a [Push]> + Clone,
    ) -> Vec<Nuisance> {
        Self::of(invariant)
            .iter()
            .copied()
            .filter(|n| n.values(demos.clone()).len() < 2)
            .collect()
    }
}

impl Demonstration {
    /// Splits the demonstration into what the imitator perceived and what was true.
    pub fn split(self) -> (ObservedDemonstration, DemonstrationTruth) {
        match self.gesture {
            Some(g) => (
                ObservedDemonstration::Gesture {
                    time: g.time,
                    joints: g.joints,
                },
                DemonstrationTruth {
                    layout: self.layout,
                    pushes: self.pushes,
                    gesture: Some(GestureTruth {
                        letter: g.letter,
                        variation: g.variation,
                        recording: g.recording,
                    }),
                },
            ),
            None => (
                ObservedDemonstration::Manipulation {
                    recording: self.recording,
                    events: self.events,
                },
                DemonstrationTruth {
                    layout: self.layout,
                    pushes: self.pushes,
                    gesture: None,
                },
            ),
        }
    }
}

/// Performs pushes with the reach primitive (QP IK on arm and trunk).
pub struct Demonstrator {
    planners: [ReachPlanner; 2],
    clearance: Clearance,
    control_dt: f64,
    lookahead_budget: usize,
    /// Aim correction (rad) of each hand's pushes in each direction ([`MAX_AIM`]), learnt
    /// from its pushes or set ([`Demonstrator::set_aim`]).
    aim: [[f64; 8]; 2],
    /// Whether pushes are aimed against [`crate::aim::DRIFT`]'s predicted drift before the
    /// correction: while [`Demonstrator::demonstrate`] runs (the demonstrator's own knowledge
    /// of its body), never for an agent's use.
    aimed_from_start: bool,
    /// Look-ahead plans already judged, by (box, direction, hand, box positions).
    lookahead_memo: HashMap<(usize, usize, usize, [u64; 3 * N_BOXES]), bool>,
    /// Plans made since the last [`Demonstrator::forget`] ([`PLAN_MEMO`]; `None`: unreachable).
    plan_memo: HashMap<PlanKey, Option<JointTrajectory>>,
    /// The arms' geom poses along the plans checked since the last [`Demonstrator::forget`]
    /// ([`Demonstrator::least_clearance`]), by the plans' bits ([`SWEEP_MEMO`]).
    sweep_memo: HashMap<Vec<u64>, Sweep>,
    shoulders: [[f64; 3]; 2],
    rest_hands: [[f64; 3]; 2],
    /// The reserved reproduction boxes that the demonstration under way keeps clear of.
    reserved: Option<[BoxPose; N_BOXES]>,
    /// Height of a box's centre resting on the table (m).
    box_z: f64,
    profile: DemonstratorProfile,
    /// The scene and IK method, for the helpers.
    scene: Scene,
    ik: IkMethod,
    /// Demonstrators (each with its simulation) that perform the first `n − 1` demonstrations
    /// of a set at once, made when first needed ([`Demonstrator::demonstrate`]).
    helpers: Vec<Helper>,
    /// Whether the last demonstration of a set is performed beside the others
    /// ([`Demonstrator::set_last_beside`]).
    last_beside: bool,
}

/// A demonstrator of the first demonstrations of a set, with its own simulation.
struct Helper {
    demonstrator: Demonstrator,
    sim: Simulation,
}

impl std::fmt::Debug for Demonstrator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Demonstrator")
            .field("shoulders", &self.shoulders)
            .finish()
    }
}

/// One control step toward joint target `to` from the previous target `from`, as an
/// imitator's `joint_position` action is executed: the reference moves from `from` to `to`
/// at constant speed over the step (the servo interpolates between 100 Hz commands), so that
/// a smooth stream of targets is tracked without lag and a constant target is held.
pub fn step_toward(
    sim: &mut Simulation,
    from: &[f64],
    to: &[f64],
) -> Result<imitgym_sim::StepOutcome, EnvError> {
    let dt = sim.control_dt();
    let mut qd = imitgym_sim::JointValues::with_len(from.len().min(to.len()));
    for ((v, a), b) in qd.iter_mut().zip(from).zip(to) {
        *v = (b - a) / dt;
    }
    Ok(sim.step(Command::Track(JointReference {
        q: from,
        qd: Some(&qd),
        qdd: None,
    }))?)
}

/// The DB humanoid's posture now, as the demonstrator's planners take it (an error when the
/// simulation's robot is another imitator).
pub(crate) fn db_posture(sim: &Simulation) -> Result<[f64; N_JOINTS], EnvError> {
    let q = sim.joint_positions();
    q[..].try_into().map_err(|_| {
        EnvError::demonstrator(format!(
            "the demonstrator is the DB humanoid ({N_JOINTS} joints); this robot has {}",
            q.len()
        ))
    })
}

/// A planned push: the hand's legs from rest through the paper's three points and back above
/// the hand's rest position, then the joint-space return to the exact rest posture.
#[derive(Debug, Clone)]
pub struct PushPlan {
    /// The push and the return above the table.
    pub push: JointTrajectory,
    /// The last stretch back to [`REST_POSTURE`] ([`LEG_TIME_S`]).
    pub back: JointTrajectory,
}

impl PushPlan {
    /// `push`, then the last few millimetres from its end back to the exact rest posture in
    /// joint space, in [`LEG_TIME_S`].
    ///
    /// # Errors
    /// A non-finite end posture.
    pub fn returning(push: JointTrajectory) -> Result<Self, imitgym_sim::SimError> {
        let (_, knots) = push.knots();
        let q_end = *knots.last().expect("a trajectory has knots");
        let back = JointTrajectory::from_knots(
            vec![0.0, LEG_TIME_S],
            vec![q_end, REST_POSTURE],
            &[true, true],
        )?;
        Ok(PushPlan { push, back })
    }

    /// The joint targets of the plan, one per control step of `dt`, as an imitator's
    /// `joint_position` actions send them (each the plan's posture at the end of its step),
    /// then [`SETTLE_S`] more at rest: exactly what the oracle's rehearsal sends.
    pub fn targets(&self, dt: f64) -> Vec<[f64; N_JOINTS]> {
        let mut out = Vec::new();
        for (t, settle) in [(&self.push, 0.0), (&self.back, SETTLE_S)] {
            let steps = ((t.duration() + settle) / dt).ceil() as usize;
            out.extend((0..steps).map(|s| t.sample((s + 1) as f64 * dt).0));
        }
        out
    }
}

/// A candidate push: which box, which way, which hand.
pub type Candidate = (usize, Direction, Hand);

/// Chooses candidate pushes for push number `k`, given where the boxes are and the pushes done
/// so far in this demonstration, in order of preference.
pub type Chooser<'a> = dyn FnMut(usize, &[[f64; 3]; N_BOXES], &[Push]) -> Vec<Candidate> + 'a;

/// What [`Demonstrator::execute_pushes`] did: the pushes, and the joint targets it sent.
pub type Executed = (Vec<Push>, Vec<[f64; N_JOINTS]>);

/// Where the demonstrator's time went: counts of what it tried and why it rejected it, and the
/// time spent planning (IK) and simulating. Reset by [`Demonstrator::demonstrate`] and
/// [`Demonstrator::execute_pushes`] accumulates into it; read with [`Demonstrator::profile`].
/// [`crate::Env::demonstrator_profile`] sums it over the sets of demonstrations a reset tried;
/// `imitgym demonstrate` prints it and `imitgym bench env` reports it per task. Its times are
/// summed over the threads that performed the demonstrations (the first ones of a set are
/// performed at once), so they add up to more than the wall time.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct DemonstratorProfile {
    /// Reserved reproduction layouts drawn before the demonstrations succeeded
    /// ([`crate::RESERVED_LAYOUT_ATTEMPTS`]; 0 for a gesture or a demonstrator driven
    /// directly; set by the env).
    pub reserved_layouts: usize,
    /// Sets of five demonstrations performed (the env's; one per reserved layout tried, and
    /// more when no relocated layout fits the demonstrations). The counts below are summed
    /// over all of them.
    pub demonstration_sets: usize,
    /// Why each set the env threw away was thrown away, in order (set by the env; empty when
    /// its first set was kept): the demonstrator's error around the set's reserved layout, or
    /// no relocated layout around the set. What costs a reset most when it is slow.
    pub discarded_sets: Vec<String>,
    /// Time the env spent checking reserved and relocated reproduction layouts (planning
    /// whether each box can be pushed there), outside the demonstrations.
    #[serde(serialize_with = "seconds")]
    pub layout_checks: Duration,
    /// Layouts drawn (a demonstration that finds no way in its layout draws another).
    pub layouts: usize,
    /// Sets whose last demonstration, performed beside the others as if they had varied every
    /// nuisance, was kept because they had ([`Demonstrator::set_last_beside`]); in a set where
    /// they had not, its work is counted as waste and it is performed again after them.
    pub last_beside: usize,
    /// Candidate pushes looked at.
    pub candidates: usize,
    /// Candidates rejected by geometry before planning ([`Demonstrator::push_is_clear`]).
    pub not_clear: usize,
    /// Clear candidates after which the remaining pushes of the demonstration could not all
    /// be clear (checked on predicted box positions, before planning).
    pub dead_end: usize,
    /// Candidates the IK could not reach.
    pub unreachable: usize,
    /// Planned pushes whose arms would pass within [`PLANNED_CLEARANCE`] of a box other than
    /// the pushed one (checked on the plan, before simulating).
    pub too_close: usize,
    /// Candidates whose stroke, or planned arms, would pass near a reserved reproduction box
    /// ([`BoxLayout::reserved`]; strokes before planning, arms after).
    pub reserved: usize,
    /// Pushes simulated.
    pub simulated: usize,
    /// Simulated pushes stopped early because a box other than the pushed one moved.
    pub aborted_other_box: usize,
    /// Simulated pushes rejected at the end: the box did not go the planned way, or the
    /// planned hand was not the one that touched it most.
    pub rejected_at_end: usize,
    /// Pushes kept (in demonstrations that were completed, of sets that were delivered).
    pub kept: usize,
    /// Demonstrations whose every push went as planned but whose recording the perception
    /// segments otherwise ([`Demonstrator::perform`]): performed again in another layout.
    pub misperceived: usize,
    /// Pushes that went as planned in a demonstration that could not be completed afterwards,
    /// or in a set of demonstrations the env threw away ([`DemonstratorProfile::discarded`]).
    pub abandoned: usize,
    /// Control steps simulated in pushes that were kept: the physics floor of the
    /// demonstrations.
    pub control_steps_kept: usize,
    /// Control steps simulated in pushes that were thrown away.
    pub control_steps_wasted: usize,
    /// Time MuJoCo's physics took over the control steps of the pushes that were kept
    /// ([`Simulation::physics_time`]: `mj_step1` and `mj_step2` alone, timed as the pushes ran):
    /// the physics floor of the demonstrations, which `imitgym bench env` compares a reset with.
    #[serde(serialize_with = "seconds")]
    pub physics_kept: Duration,
    /// Time MuJoCo's physics took over the pushes that were thrown away.
    #[serde(serialize_with = "seconds")]
    pub physics_wasted: Duration,
    /// Time spent planning (IK).
    #[serde(serialize_with = "seconds")]
    pub planning: Duration,
    /// Time spent checking plans against [`PLANNED_CLEARANCE`].
    #[serde(serialize_with = "seconds")]
    pub checking: Duration,
    /// Time spent simulating and checking.
    #[serde(serialize_with = "seconds")]
    pub simulating: Duration,
    /// Every simulated push that moved its box, with the aim it was turned by and the box's
    /// deviation: what [`crate::aim::fit_drift`] fits [`crate::aim::DRIFT`] to.
    #[serde(skip)]
    pub drifts: Vec<PushDrift>,
}

impl DemonstratorProfile {
    /// Adds `other`'s counts and times to these (not the env's own fields:
    /// `reserved_layouts`, `demonstration_sets`, `discarded_sets`, `layout_checks`).
    pub fn add(&mut self, other: &DemonstratorProfile) {
        // Destructured, so that a new field cannot be forgotten here.
        let DemonstratorProfile {
            reserved_layouts: _,
            demonstration_sets: _,
            discarded_sets: _,
            layout_checks: _,
            layouts,
            last_beside,
            candidates,
            not_clear,
            dead_end,
            unreachable,
            too_close,
            reserved,
            simulated,
            aborted_other_box,
            misperceived,
            rejected_at_end,
            kept,
            abandoned,
            control_steps_kept,
            control_steps_wasted,
            physics_kept,
            physics_wasted,
            planning,
            checking,
            simulating,
            drifts,
        } = other;
        self.layouts += layouts;
        self.last_beside += last_beside;
        self.candidates += candidates;
        self.not_clear += not_clear;
        self.dead_end += dead_end;
        self.unreachable += unreachable;
        self.too_close += too_close;
        self.reserved += reserved;
        self.simulated += simulated;
        self.aborted_other_box += aborted_other_box;
        self.misperceived += misperceived;
        self.rejected_at_end += rejected_at_end;
        self.kept += kept;
        self.abandoned += abandoned;
        self.control_steps_kept += control_steps_kept;
        self.control_steps_wasted += control_steps_wasted;
        self.physics_kept += *physics_kept;
        self.physics_wasted += *physics_wasted;
        self.planning += *planning;
        self.checking += *checking;
        self.simulating += *simulating;
        self.drifts.extend_from_slice(drifts);
    }

    /// These counts for a set of demonstrations that was thrown away (the env's, when no way
    /// was found around its reserved layout, or no relocated layout around the set): its kept
    /// pushes, their control steps and their physics are abandoned, wasted.
    pub fn discarded(&self) -> DemonstratorProfile {
        let mut p = self.clone();
        p.abandon(p.kept, p.control_steps_kept, p.physics_kept);
        p.last_beside = 0;
        p
    }

    /// Moves `pushes` kept pushes, their `steps` control steps and their `physics` from the
    /// kept counts to the abandoned and wasted ones.
    fn abandon(&mut self, pushes: usize, steps: usize, physics: Duration) {
        self.kept -= pushes;
        self.abandoned += pushes;
        self.control_steps_kept -= steps;
        self.control_steps_wasted += steps;
        self.physics_kept -= physics;
        self.physics_wasted += physics;
    }

    /// What became of the candidates, in one line (for error messages).
    pub fn rejections(&self) -> String {
        format!(
            "of {} candidate pushes: {} not clear, {} near the reserved reproduction boxes, {} \
             dead ends, {} unreachable, {} too close to another box; {} simulated, {} went wrong; \
             {} demonstrations perceived otherwise than done",
            self.candidates,
            self.not_clear,
            self.reserved,
            self.dead_end,
            self.unreachable,
            self.too_close,
            self.simulated,
            self.aborted_other_box + self.rejected_at_end,
            self.misperceived,
        )
    }
}

fn seconds<S: serde::Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

/// Jitter (m) of the `attempt`-th layout (from 1) drawn for one demonstration: the task's
/// `jitter` at first, growing by a quarter of it with each failed layout up to
/// [`MAX_LAYOUT_JITTER`], so that a demonstration the slots do not allow (three pushes in a
/// direction that sends one box into another's path) finds an arrangement that does.
pub fn layout_jitter(jitter: f64, attempt: usize) -> f64 {
    if jitter <= 0.0 {
        return jitter;
    }
    (jitter * (1.0 + (attempt.saturating_sub(1)) as f64 / 4.0)).min(MAX_LAYOUT_JITTER.max(jitter))
}

/// Largest jitter (m) [`layout_jitter`] grows to: boxes 19 cm apart stay at least 7 cm apart,
/// and every push is still checked for clearance.
pub const MAX_LAYOUT_JITTER: f64 = 0.06;

/// Largest aim correction (rad): a hand's pushes in one direction can carry the box off to
/// one side (the right hand pulling a box toward the body and to the right sends it about 25°
/// further right, into the next compass sector: box-direction seed 0, d6), so like a person the
/// demonstrator aims against the drift it saw, by [`AIM_GAIN`] of it each time, within this.
pub const MAX_AIM: f64 = 0.35;
/// Share of a push's observed drift that the next push of that hand in that direction aims
/// against.
pub const AIM_GAIN: f64 = 0.7;

/// Where the boxes at `boxes` stand after box `b` is pushed in `d`, as planned: carried
/// [`PUSH_TRAVEL`] along `d`, the others where they were. The demonstrator's look-ahead, and the
/// paper's agent's room for the pushes after one.
pub fn predicted_after(boxes: &[[f64; 3]; N_BOXES], b: usize, d: Direction) -> [[f64; 3]; N_BOXES] {
    let u = d.unit();
    let mut out = *boxes;
    out[b][0] += PUSH_TRAVEL * u[0];
    out[b][1] += PUSH_TRAVEL * u[1];
    out
}

/// Whether the perceived `events` are the `pushes`, one for one, in order: the same box,
/// direction, hand and close-far.
fn events_show_pushes(events: &[Event], pushes: &[Push]) -> bool {
    events.len() == pushes.len()
        && events.iter().zip(pushes).all(|(e, p)| {
            e.box_index == p.box_index
                && e.direction == p.direction
                && e.hand == p.hand
                && e.closer == p.closer
        })
}

/// Pushes in one demonstration of `invariant`: one for the box (s11), three otherwise.
///
/// s11 moves one specific box; s12 the three boxes in order; and the paper's demonstrator
/// "moves all boxes" for the direction and hand–box strategies (Section 3), so s21, s31 and
/// s32 push each of the three boxes once (15 events per episode), in an order that varies
/// ([`Nuisance::Order`]).
pub fn pushes_per_demonstration(invariant: &Invariant) -> usize {
    match invariant {
        Invariant::Box(_) => 1,
        Invariant::Letter(_) => 0,
        _ => N_BOXES,
    }
}

/// Every push (box, direction, hand) that shows `invariant` as push number `k` of a
/// demonstration, for boxes at `boxes`, after the pushes `done` of the same demonstration, in a
/// fixed order (box, then direction, then hand). When every box is to be moved, the boxes
/// already pushed are left out.
pub fn candidate_pushes(
    invariant: &Invariant,
    k: usize,
    boxes: &[[f64; 3]; N_BOXES],
    shoulders: &[[f64; 3]; 2],
    done: &[Push],
) -> Vec<Candidate> {
    let all_boxes = pushes_per_demonstration(invariant) == N_BOXES;
    let mut all = Vec::new();
    for (b, &at) in boxes.iter().enumerate() {
        if all_boxes && done.iter().any(|p| p.box_index == b) {
            continue;
        }
        for d in Direction::ALL {
            for h in Hand::BOTH {
                let allowed = match *invariant {
                    Invariant::Box(t) => b == t,
                    Invariant::Sequence(order) => order.get(k) == Some(&b),
                    Invariant::Direction(t) => d == t,
                    Invariant::Hand(t) => h == t,
                    Invariant::ClosestHand => is_closer(h, at, shoulders),
                    Invariant::Letter(_) => false,
                };
                if allowed {
                    all.push((b, d, h));
                }
            }
        }
    }
    all
}

/// What a demonstration of a set knows of the demonstrations before it, for the nuisances it
/// should vary ([`Demonstrator::demonstrate`]).
#[derive(Debug, Clone, Copy)]
enum Before<'a> {
    /// Their pushes (none for the first demonstrations, performed at once).
    Pushes(&'a [&'a [Push]]),
    /// Only that between them they vary every nuisance: every candidate varies as much as any.
    Varied,
}

impl Demonstrator {
    /// A demonstrator for `scene`.
    pub fn new(scene: &Scene) -> Result<Self, EnvError> {
        Self::with_ik(scene, IkMethod::Qp)
    }

    /// A demonstrator whose reach planners solve their knots with `ik` (the env's own
    /// demonstrator always uses the QP; an agent that plans with the demonstrator's planner
    /// may choose the paper's pseudo-inverse, [`IkMethod::PseudoInverse`]).
    pub fn with_ik(scene: &Scene, ik: IkMethod) -> Result<Self, EnvError> {
        let planners = [
            ReachPlanner::with_method(scene, Hand::Right, true, ik)?,
            ReachPlanner::with_method(scene, Hand::Left, true, ik)?,
        ];
        let sim = Simulation::new(scene);
        let layout = scene.layout();
        Ok(Demonstrator {
            reserved: None,
            box_z: layout.table_height + layout.boxes[0].half_size,
            planners,
            clearance: Clearance::new(scene),
            control_dt: sim.control_dt(),
            lookahead_budget: 0,
            aim: [[0.0; 8]; 2],
            aimed_from_start: false,
            lookahead_memo: HashMap::new(),
            plan_memo: HashMap::new(),
            sweep_memo: HashMap::new(),
            shoulders: [
                sim.shoulder_position(Hand::Right)?,
                sim.shoulder_position(Hand::Left)?,
            ],
            rest_hands: [
                sim.hand_position(Hand::Right)?,
                sim.hand_position(Hand::Left)?,
            ],
            profile: DemonstratorProfile::default(),
            scene: scene.clone(),
            ik,
            helpers: Vec::new(),
            last_beside: true,
        })
    }

    /// The helpers for the first `count` demonstrations of a set, made if missing.
    fn helpers(&mut self, count: usize) -> Result<&mut [Helper], EnvError> {
        while self.helpers.len() < count {
            self.helpers.push(Helper {
                demonstrator: Demonstrator::with_ik(&self.scene, self.ik)?,
                sim: Simulation::new(&self.scene),
            });
        }
        Ok(&mut self.helpers[..count])
    }

    /// Forgets what earlier pushes taught it (its aim corrections, [`MAX_AIM`]; its planners'
    /// QP solvers are built afresh) and clears its profile, so that what follows depends on nothing done before: called by
    /// [`Demonstrator::demonstrate`]; a caller of [`Demonstrator::execute_pushes`] that wants
    /// results independent of its history calls it first.
    pub fn forget(&mut self) {
        for p in &mut self.planners {
            p.reset();
        }
        self.profile = DemonstratorProfile::default();
        self.aim = [[0.0; 8]; 2];
        self.lookahead_memo.clear();
        self.plan_memo.clear();
        self.sweep_memo.clear();
    }

    /// Whether [`Demonstrator::demonstrate`] performs the last demonstration of a set beside
    /// the others, on the guess that they vary every nuisance between them (the default), or
    /// only after them. The demonstrations are the same either way, bit for bit
    /// (`crates/env/tests/parallel_demonstrations.rs`); only the time differs.
    pub fn set_last_beside(&mut self, on: bool) {
        self.last_beside = on;
    }

    /// The largest joint-limit violation (rad) of any configuration its planners' IK visited
    /// since the last [`Demonstrator::forget`]: 0 with the QP, which keeps the limits; the
    /// pseudo-inverse keeps none ([`IkMethod::PseudoInverse`]).
    pub fn planned_limit_violation(&self) -> f64 {
        self.planners
            .iter()
            .map(ReachPlanner::max_limit_violation)
            .fold(0.0, f64::max)
    }

    /// Aims `hand`'s pushes in `d` by `aim` rad (counter-clockwise; within ±[`MAX_AIM`]): the
    /// stroke is turned by it, against a drift of the box to the other side. The demonstrator
    /// learns its corrections from its own pushes, after the starting aims of
    /// [`crate::aim::DRIFT`] (which only [`Demonstrator::demonstrate`] uses); an imitator can
    /// set them from what it saw, and they are then the whole aim.
    pub fn set_aim(&mut self, hand: Hand, d: Direction, aim: f64) {
        if aim.is_finite() {
            self.aim[hand.index()][d.index()] = aim.clamp(-MAX_AIM, MAX_AIM);
        }
    }

    /// Where the time of the last [`Demonstrator::demonstrate`] went (and of every
    /// [`Demonstrator::execute_pushes`] since).
    pub fn profile(&self) -> &DemonstratorProfile {
        &self.profile
    }

    /// Shoulder positions at rest (right, left): the reference for close-far.
    pub fn shoulders(&self) -> [[f64; 3]; 2] {
        self.shoulders
    }

    /// Whether pushing box `b` in `d` is geometrically clear given where the boxes are now.
    pub fn push_is_clear(boxes: &[[f64; 3]; N_BOXES], b: usize, d: Direction) -> bool {
        let u = d.unit();
        let p = [boxes[b][0], boxes[b][1]];
        let start = [
            p[0] - HAND_OBJECT_DISTANCE * u[0],
            p[1] - HAND_OBJECT_DISTANCE * u[1],
        ];
        let end = [p[0] + PUSH_TRAVEL * u[0], p[1] + PUSH_TRAVEL * u[1]];
        let on_table = end[0] >= TABLE_X[0] + TABLE_EDGE_MARGIN
            && end[0] <= TABLE_X[1] - TABLE_EDGE_MARGIN
            && end[1].abs() <= TABLE_HALF_Y - TABLE_EDGE_MARGIN;
        on_table
            && (0..N_BOXES)
                .filter(|&o| o != b)
                .all(|o| point_segment([boxes[o][0], boxes[o][1]], start, end) > CLEARANCE)
    }

    /// Whether the pushes `done` so far can be followed by pushes up to `n_pushes` that are
    /// clear ([`Demonstrator::push_is_clear`]), reachable, and whose plans keep
    /// [`PLANNED_CLEARANCE`] from the other boxes, the boxes standing at `boxes` (predicted:
    /// each push carries its box [`PUSH_TRAVEL`] along its direction; orientations `quats`). A
    /// push after which the demonstration cannot be completed (in a fixed direction, pushing
    /// the wrong box first blocks the others) is then not simulated at all: planning is cheap
    /// next to simulating.
    fn completable(
        &mut self,
        choose: &mut Chooser<'_>,
        n_pushes: usize,
        boxes: &[[f64; 3]; N_BOXES],
        quats: &[[f64; 4]; N_BOXES],
        done: &[Push],
    ) -> Result<bool, EnvError> {
        let k = done.len();
        if k >= n_pushes || self.lookahead_budget == 0 {
            // Out of budget: let the simulation decide.
            return Ok(true);
        }
        for (b, d, hand) in choose(k, boxes, done) {
            if !Self::push_is_clear(boxes, b, d) || !self.stroke_passes_reserved(boxes[b], d) {
                continue;
            }
            if self.lookahead_budget == 0 {
                return Ok(true);
            }
            let key = (
                b,
                d.index(),
                hand.index(),
                std::array::from_fn(|i| boxes[i / 3][i % 3].to_bits()),
            );
            let feasible = match self.lookahead_memo.get(&key) {
                Some(&f) => f,
                None => {
                    self.lookahead_budget -= 1;
                    let f = match self.plan_push_and_return(&REST_POSTURE, boxes[b], d, hand)? {
                        None => false,
                        Some(plan) => {
                            let poses: [BoxPose; N_BOXES] = std::array::from_fn(|o| BoxPose {
                                pos: boxes[o],
                                quat: quats[o],
                            });
                            let (others, reserved) =
                                self.least_clearance(&plan.push, &plan.back, &poses, b)?;
                            others >= PLANNED_CLEARANCE
                                && reserved >= RELOCATION_ARM_CLEARANCE + RESERVED_PLAN_MARGIN
                        }
                    };
                    self.lookahead_memo.insert(key, f);
                    f
                }
            };
            if !feasible {
                continue;
            }
            let push = Push {
                box_index: b,
                direction: d,
                hand,
                closer: is_closer(hand, boxes[b], &self.shoulders),
            };
            let after = [done, &[push]].concat();
            if self.completable(
                choose,
                n_pushes,
                &predicted_after(boxes, b, d),
                quats,
                &after,
            )? {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// Whether box `b` of boxes standing at `boxes` (square to the axes, at rest, the robot at
    /// rest) can be pushed some way: in some direction with room ([`Demonstrator::push_is_clear`])
    /// by some hand whose planned push reaches it and keeps [`PLANNED_CLEARANCE`] from the other
    /// boxes. Planned only, not simulated, and as a fresh demonstrator would (without the aim
    /// corrections it learnt): what a reproduction layout must allow of each box.
    pub fn can_push(&mut self, boxes: &[[f64; 3]; N_BOXES], b: usize) -> Result<bool, EnvError> {
        for p in &mut self.planners {
            p.reset();
        }
        self.without_corrections(false, |d| d.can_push_unaimed(boxes, b))
    }

    /// Runs `f` with no aim corrections and the starting aims on or off (`aimed_from_start`),
    /// then puts back what this demonstrator had learnt or been told.
    fn without_corrections<R>(
        &mut self,
        aimed_from_start: bool,
        f: impl FnOnce(&mut Self) -> R,
    ) -> R {
        let aim = std::mem::take(&mut self.aim);
        let aimed = std::mem::replace(&mut self.aimed_from_start, aimed_from_start);
        let out = f(self);
        self.aim = aim;
        self.aimed_from_start = aimed;
        out
    }

    fn can_push_unaimed(
        &mut self,
        boxes: &[[f64; 3]; N_BOXES],
        b: usize,
    ) -> Result<bool, EnvError> {
        let poses: [BoxPose; N_BOXES] = std::array::from_fn(|o| BoxPose {
            pos: boxes[o],
            quat: [1.0, 0.0, 0.0, 0.0],
        });
        for d in Direction::ALL {
            if !Self::push_is_clear(boxes, b, d) || !self.stroke_passes_reserved(boxes[b], d) {
                continue;
            }
            for hand in Hand::BOTH {
                if let Some(plan) = self.plan_push_and_return(&REST_POSTURE, boxes[b], d, hand)? {
                    let (others, _) = self.least_clearance(&plan.push, &plan.back, &poses, b)?;
                    if others >= PLANNED_CLEARANCE {
                        return Ok(true);
                    }
                }
            }
        }
        Ok(false)
    }

    /// Plans a push of box `b` of the boxes at `boxes` in `d` with `hand`, from the rest
    /// posture and back ([`Demonstrator::plan_push_and_return`]), and keeps it only if the
    /// arms' geoms keep [`PLANNED_CLEARANCE`] from the other boxes along the plan: what an
    /// imitator can check with the robot's own kinematics before it acts, without simulating.
    /// `Ok(None)` if a point is out of reach or the plan passes through another box. The
    /// room for the box's own travel is [`Demonstrator::push_is_clear`]'s question.
    pub fn plan_clear_push(
        &mut self,
        boxes: &[BoxPose; N_BOXES],
        b: usize,
        d: Direction,
        hand: Hand,
    ) -> Result<Option<PushPlan>, EnvError> {
        let Some(plan) = self.plan_push_and_return(&REST_POSTURE, boxes[b].pos, d, hand)? else {
            return Ok(None);
        };
        let (others, _) = self.least_clearance(&plan.push, &plan.back, boxes, b)?;
        Ok((others >= PLANNED_CLEARANCE).then_some(plan))
    }

    /// Whether the stroke of a push of the box at `at` in `d` keeps clear of every reserved
    /// reproduction box ([`Stroke::passes`]); true when none is reserved.
    fn stroke_passes_reserved(&self, at: [f64; 3], d: Direction) -> bool {
        self.reserved.is_none_or(|r| {
            let stroke = Stroke::of_push([at[0], at[1]], d);
            r.iter().all(|p| stroke.passes([p.pos[0], p.pos[1]]))
        })
    }

    /// The least distance between the arms and a box other than `b` (at `boxes`), and between
    /// the arms and the reserved reproduction boxes, over the postures of the plan `traj` then
    /// `back`, every [`CLEARANCE_STRIDE`] control steps, each capped at 5 cm. The arms' poses
    /// along a plan are computed once ([`Clearance::arm_sweep`], kept in the sweep memo) and
    /// measured against each placement of the boxes: the distances of a `mj_kinematics` per
    /// posture and placement, without them.
    fn least_clearance(
        &mut self,
        traj: &JointTrajectory,
        back: &JointTrajectory,
        boxes: &[BoxPose; N_BOXES],
        b: usize,
    ) -> Result<(f64, f64), EnvError> {
        const CAP: f64 = 0.05;
        let mut key = Vec::new();
        traj.append_bits(&mut key);
        back.append_bits(&mut key);
        if !self.sweep_memo.contains_key(&key) {
            let dt = self.control_dt;
            let mut postures = Vec::new();
            for t in [traj, back] {
                let steps = (t.duration() / dt).ceil() as usize;
                for s in (0..=steps).step_by(CLEARANCE_STRIDE) {
                    postures.push(t.sample((s as f64 * dt).min(t.duration())).0);
                }
            }
            let sweep = self
                .clearance
                .arm_sweep(postures.iter().map(|q| q.as_slice()))?;
            if self.sweep_memo.len() >= SWEEP_MEMO {
                self.sweep_memo.clear();
            }
            self.sweep_memo.insert(key.clone(), sweep);
        }
        let sweep = &self.sweep_memo[&key];
        // The minimum of the same distances in another order: the same number.
        let placed = self.clearance.place(boxes)?;
        let mut others = CAP;
        for o in (0..N_BOXES).filter(|&o| o != b) {
            others = others.min(self.clearance.least_to_box(sweep, o, &placed, CAP)?);
        }
        let mut reserved = CAP;
        if let Some(r) = &self.reserved {
            let placed = self.clearance.place(r)?;
            for o in 0..N_BOXES {
                reserved = reserved.min(self.clearance.least_to_box(sweep, o, &placed, CAP)?);
            }
        }
        Ok((others, reserved))
    }

    /// Updates the aim of `hand`'s pushes in `d` from how far box `b` (at `before`) went off
    /// the direction `d` in the push just simulated ([`AIM_GAIN`], [`MAX_AIM`]).
    fn learn_aim(
        &mut self,
        sim: &Simulation,
        before: &[[f64; 3]; N_BOXES],
        b: usize,
        d: Direction,
        hand: Hand,
    ) -> Result<(), EnvError> {
        let p1 = sim.box_pose(b)?.pos;
        let (dx, dy) = (p1[0] - before[b][0], p1[1] - before[b][1]);
        if dx.hypot(dy) < 2.0 * crate::events::MIN_HIT_DISPLACEMENT {
            return Ok(());
        }
        let drift = d.deviation(dx, dy);
        self.profile.drifts.push(PushDrift {
            hand,
            direction: d,
            at: [before[b][0], before[b][1]],
            aim: self.aim_for(hand, d, before[b]),
            deviation: drift,
        });
        let aim = &mut self.aim[hand.index()][d.index()];
        *aim = (*aim - AIM_GAIN * drift).clamp(-MAX_AIM, MAX_AIM);
        Ok(())
    }

    /// The angle (rad, counter-clockwise) `hand`'s stroke pushing a box at `at` in `d` is
    /// turned by: the learnt or set correction, after the starting aim against the predicted
    /// drift when demonstrating ([`crate::aim::starting_aim`]), within ±[`MAX_AIM`].
    fn aim_for(&self, hand: Hand, d: Direction, at: [f64; 3]) -> f64 {
        let start = if self.aimed_from_start {
            starting_aim(hand, d, [at[0], at[1]])
        } else {
            0.0
        };
        (start + self.aim[hand.index()][d.index()]).clamp(-MAX_AIM, MAX_AIM)
    }

    /// Whether a box other than `b` has moved more than [`UNTOUCHED_TOLERANCE`] from `before`.
    fn other_box_moved(
        sim: &Simulation,
        before: &[[f64; 3]; N_BOXES],
        b: usize,
    ) -> Result<bool, EnvError> {
        for (o, p0) in before.iter().enumerate() {
            if o != b {
                let p1 = sim.box_pose(o)?.pos;
                if (p1[0] - p0[0]).hypot(p1[1] - p0[1]) > UNTOUCHED_TOLERANCE {
                    return Ok(true);
                }
            }
        }
        Ok(false)
    }

    /// Whether, after a push of box `b` in `d` from `before`, only `b` moved, by at least
    /// [`MIN_HIT_DISPLACEMENT`](crate::events::MIN_HIT_DISPLACEMENT) and in direction `d`, at
    /// least [`DIRECTION_MARGIN`] inside its sector.
    fn push_went_as_planned(
        sim: &Simulation,
        before: &[[f64; 3]; N_BOXES],
        b: usize,
        d: Direction,
    ) -> Result<bool, EnvError> {
        let p1 = sim.box_pose(b)?.pos;
        let (dx, dy) = (p1[0] - before[b][0], p1[1] - before[b][1]);
        let off = d.deviation(dx, dy).abs();
        Ok(dx.hypot(dy) >= 2.0 * crate::events::MIN_HIT_DISPLACEMENT
            && off <= std::f64::consts::FRAC_PI_8 - DIRECTION_MARGIN
            && !Self::other_box_moved(sim, before, b)?)
    }

    /// The hand's legs for pushing a box at `p` in `d`, each `(point, duration)`: down behind the
    /// run-up point, then one straight stroke through the paper's three points X_O − C, X_O,
    /// X_O + C (the hand passes X_O at full speed, half-way), then up.
    pub fn push_legs(p: [f64; 3], d: Direction) -> [([f64; 3], f64); 4] {
        Self::aimed_legs(p, d.unit())
    }

    /// [`Demonstrator::push_legs`] along the planar unit vector `u`.
    pub fn aimed_legs(p: [f64; 3], u: [f64; 2]) -> [([f64; 3], f64); 4] {
        let at = |s: f64, up: f64| [p[0] + s * u[0], p[1] + s * u[1], p[2] + up];
        let c = HAND_OBJECT_DISTANCE;
        [
            (at(-c, APPROACH_HEIGHT), APPROACH_TIME_S),
            (at(-c, 0.0), LEG_TIME_S),
            (at(c, 0.0), 2.0 * LEG_TIME_S),
            (at(c, APPROACH_HEIGHT), LEG_TIME_S),
        ]
    }

    /// Plans a push from `q_start` and the way back, above the table, to the hand's rest
    /// position (an idle hand hovering over the table would be in the way of the next push);
    /// `Ok(None)` if the IK cannot reach a point.
    pub fn plan_push(
        &mut self,
        q_start: &[f64; N_JOINTS],
        box_pos: [f64; 3],
        d: Direction,
        hand: Hand,
    ) -> Result<Option<JointTrajectory>, EnvError> {
        let aim = self.aim_for(hand, d, box_pos);
        let u = d.unit();
        let (sin, cos) = aim.sin_cos();
        let aimed = [u[0] * cos - u[1] * sin, u[0] * sin + u[1] * cos];
        let mut legs = Self::aimed_legs(box_pos, aimed).to_vec();
        let r = self.rest_hands[hand.index()];
        let top = legs[3].0[2].max(r[2]);
        legs.push(([r[0], r[1], top], RETURN_TIME_S));
        legs.push((r, LEG_TIME_S));
        let key: PlanKey = (
            q_start.map(f64::to_bits),
            box_pos.map(f64::to_bits),
            d.index(),
            hand.index(),
            aim.to_bits(),
        );
        if let Some(plan) = self.plan_memo.get(&key) {
            return Ok(plan.clone());
        }
        let planner = &mut self.planners[hand.index()];
        // A fresh solver: the plan depends on its inputs alone, so the memo is exact.
        planner.reset_solver();
        let plan = match planner.plan_legs(q_start, &legs) {
            Ok(t) => Some(t),
            Err(ReachError::Unreachable { .. }) => None,
            Err(e) => return Err(e.into()),
        };
        if self.plan_memo.len() >= PLAN_MEMO {
            self.plan_memo.clear();
        }
        self.plan_memo.insert(key, plan.clone());
        Ok(plan)
    }

    /// [`Demonstrator::plan_push_and_return`] as [`Demonstrator::demonstrate`] plans a push
    /// before it has learnt anything: aimed against the drift [`crate::aim::DRIFT`] predicts,
    /// without corrections (whatever this demonstrator has learnt or been told). What the
    /// env's reserved reproduction layout is drawn around (`relocation::reserved_layout`).
    pub fn plan_demonstrated_push(
        &mut self,
        box_pos: [f64; 3],
        d: Direction,
        hand: Hand,
    ) -> Result<Option<PushPlan>, EnvError> {
        self.without_corrections(true, |s| {
            s.plan_push_and_return(&REST_POSTURE, box_pos, d, hand)
        })
    }

    /// [`Demonstrator::plan_push`], then the last few millimetres back to the exact rest
    /// posture in joint space; `Ok(None)` if the IK cannot reach a point.
    pub fn plan_push_and_return(
        &mut self,
        q_start: &[f64; N_JOINTS],
        box_pos: [f64; 3],
        d: Direction,
        hand: Hand,
    ) -> Result<Option<PushPlan>, EnvError> {
        let Some(push) = self.plan_push(q_start, box_pos, d, hand)? else {
            return Ok(None);
        };
        Ok(Some(PushPlan::returning(push)?))
    }

    /// Performs one demonstration in `layout`: pushes chosen one after another by `choose`,
    /// which gets the current box positions and returns candidate (box, direction, hand)
    /// triples in order of preference; the first one that is clear and reachable is done.
    /// `n_pushes` pushes, then back to rest. Recorded from the start. `Ok(None)` when some push
    /// has no clear, reachable candidate in this layout.
    pub fn perform(
        &mut self,
        sim: &mut Simulation,
        layout: &BoxLayout,
        n_pushes: usize,
        mut choose: impl FnMut(usize, &[[f64; 3]; N_BOXES], &[Push]) -> Vec<Candidate>,
    ) -> Result<Option<Demonstration>, EnvError> {
        sim.reset();
        layout.apply(sim)?;
        sim.start_recording(Recorder::new());
        let (steps_before, physics_before) =
            (self.profile.control_steps_kept, self.profile.physics_kept);
        let Some((pushes, _)) =
            self.execute_pushes(sim, n_pushes, &mut choose, Tracking::Feedforward)?
        else {
            sim.finish_recording();
            return Ok(None);
        };
        let recording = sim.finish_recording().expect("recording was started");
        let events = segment(&recording, &self.shoulders);
        // What is perceived must be what was done: a brush of the idle hand that moved the
        // pushed box after the push (hand-choice seeds 14403548633079611848 and
        // 4060727381956801163 of the 50-seed benchmark: an extra event of the other hand)
        // passes the physical checks but not the segmentation. The layout is given up, as
        // for a push that went wrong.
        if !events_show_pushes(&events, &pushes) {
            let p = &mut self.profile;
            p.misperceived += 1;
            let (steps, physics) = (
                p.control_steps_kept - steps_before,
                p.physics_kept - physics_before,
            );
            p.abandon(pushes.len(), steps, physics);
            return Ok(None);
        }
        Ok(Some(Demonstration {
            recording,
            layout: layout.clone(),
            pushes,
            events,
            gesture: None,
        }))
    }

    /// Performs `n_pushes` pushes from the rest posture in the current state of `sim`, each
    /// verified physically and retried with the next candidate if it went wrong; `Ok(None)`
    /// when some push has no clear, reachable candidate. Returns the pushes and the joint
    /// targets sent at each control step.
    pub fn execute_pushes(
        &mut self,
        sim: &mut Simulation,
        n_pushes: usize,
        choose: &mut Chooser<'_>,
        tracking: Tracking,
    ) -> Result<Option<Executed>, EnvError> {
        let mut q = REST_POSTURE;
        let mut pushes = Vec::new();
        let mut targets = Vec::new();
        let mut kept_steps = 0;
        let mut kept_physics = Duration::ZERO;
        for k in 0..n_pushes {
            let poses: [BoxPose; N_BOXES] = {
                let mut p = [BoxPose {
                    pos: [0.0; 3],
                    quat: [1.0, 0.0, 0.0, 0.0],
                }; N_BOXES];
                for (b, pose) in p.iter_mut().enumerate() {
                    *pose = sim.box_pose(b)?;
                }
                p
            };
            let boxes: [[f64; 3]; N_BOXES] = poses.map(|p| p.pos);
            let quats: [[f64; 4]; N_BOXES] = poses.map(|p| p.quat);
            let mut done = false;
            for (b, d, hand) in choose(k, &boxes, &pushes) {
                self.profile.candidates += 1;
                if !Self::push_is_clear(&boxes, b, d) {
                    self.profile.not_clear += 1;
                    continue;
                }
                if !self.stroke_passes_reserved(boxes[b], d) {
                    self.profile.reserved += 1;
                    continue;
                }
                let hypothetical = Push {
                    box_index: b,
                    direction: d,
                    hand,
                    closer: is_closer(hand, boxes[b], &self.shoulders),
                };
                let after = [pushes.as_slice(), &[hypothetical]].concat();
                let planning = Instant::now();
                self.lookahead_budget = LOOKAHEAD_PLANS;
                if pushes.is_empty() && self.lookahead_memo.len() > LOOKAHEAD_MEMO {
                    self.lookahead_memo.clear();
                }
                let completable = self.completable(
                    choose,
                    n_pushes,
                    &predicted_after(&boxes, b, d),
                    &quats,
                    &after,
                )?;
                self.profile.planning += planning.elapsed();
                if !completable {
                    self.profile.dead_end += 1;
                    continue;
                }
                let planning = Instant::now();
                let plan = self.plan_push_and_return(&q, boxes[b], d, hand)?;
                self.profile.planning += planning.elapsed();
                let Some(PushPlan { push: traj, back }) = plan else {
                    self.profile.unreachable += 1;
                    continue;
                };
                let planning = Instant::now();
                let (others, reserved) = self.least_clearance(&traj, &back, &poses, b)?;
                self.profile.checking += planning.elapsed();
                if others < PLANNED_CLEARANCE {
                    self.profile.too_close += 1;
                    continue;
                }
                if reserved < RELOCATION_ARM_CLEARANCE + RESERVED_PLAN_MARGIN {
                    self.profile.reserved += 1;
                    continue;
                }
                let simulating = Instant::now();
                let physics_before = sim.physics_time();
                self.profile.simulated += 1;
                let saved = sim.checkpoint();
                let mut touched = [[0usize; N_BOXES]; 2];
                let mut sent = Vec::new();
                let mut control_steps = 0;
                let mut other_box_moved = false;
                // Every push starts and ends at rest, so the previous target is the rest posture.
                let mut prev = REST_POSTURE;
                'legs: for (t, settle) in [(&traj, 0.0), (&back, SETTLE_S)] {
                    let dt = sim.control_dt();
                    let steps = ((t.duration() + settle) / dt).ceil() as usize;
                    for s in 0..steps {
                        let outcome = match tracking {
                            Tracking::Feedforward => {
                                let (q, qd, qdd) = t.sample(s as f64 * dt);
                                let r = JointReference {
                                    q: &q,
                                    qd: Some(&qd),
                                    qdd: Some(&qdd),
                                };
                                sim.step(Command::Track(r))?
                            }
                            Tracking::Hold => {
                                let q = t.sample((s + 1) as f64 * dt).0;
                                let out = step_toward(sim, &prev, &q)?;
                                prev = q;
                                sent.push(q);
                                out
                            }
                        };
                        control_steps += 1;
                        if let Some(div) = outcome.diverged {
                            return Err(EnvError::demonstrator(format!(
                                "push {k}: the physics diverged ({div:?})"
                            )));
                        }
                        let now = sim.hand_box_contacts();
                        for h in 0..2 {
                            for o in 0..N_BOXES {
                                touched[h][o] += usize::from(now[h][o]);
                            }
                        }
                        // A box other than the pushed one that has moved fails the push
                        // whatever follows (boxes do not slide back), so stop here instead of
                        // simulating the rest of it.
                        if Self::other_box_moved(sim, &boxes, b)? {
                            other_box_moved = true;
                            break 'legs;
                        }
                    }
                }
                self.profile.simulating += simulating.elapsed();
                let physics = sim.physics_time() - physics_before;
                // Like a person who fumbles, try again another way if the push went wrong: the
                // box went astray, another box moved, or the planned hand was not the one that
                // touched the box most (the segmentation gives a hit to that hand). A brush of
                // the idle hand (which the trunk swings along) against a box that stays put
                // does no harm. The physical contacts and displacements, not the segmentation,
                // decide.
                let (mine, other) = (touched[hand.index()][b], touched[hand.other().index()][b]);
                if other_box_moved {
                    self.profile.aborted_other_box += 1;
                    self.profile.control_steps_wasted += control_steps;
                    self.profile.physics_wasted += physics;
                    sim.restore(&saved)?;
                    continue;
                }
                self.learn_aim(sim, &boxes, b, d, hand)?;
                if mine == 0 || other >= mine || !Self::push_went_as_planned(sim, &boxes, b, d)? {
                    self.profile.rejected_at_end += 1;
                    self.profile.control_steps_wasted += control_steps;
                    self.profile.physics_wasted += physics;
                    sim.restore(&saved)?;
                    continue;
                }
                self.profile.kept += 1;
                self.profile.control_steps_kept += control_steps;
                self.profile.physics_kept += physics;
                kept_steps += control_steps;
                kept_physics += physics;
                q = REST_POSTURE;
                targets.extend(sent);
                pushes.push(hypothetical);
                done = true;
                break;
            }
            if !done {
                // The pushes kept so far in this demonstration are lost with it.
                self.profile.abandon(pushes.len(), kept_steps, kept_physics);
                return Ok(None);
            }
        }
        Ok(Some((pushes, targets)))
    }

    /// The `n` demonstrations of a letter: each from rest, with its own amplitude, speed, time
    /// warp and sensor noise, the boxes left in their nominal places.
    pub fn demonstrate_gesture(
        sim: &mut Simulation,
        letter: crate::gesture::Letter,
        n: usize,
        rng: &mut impl Rng,
    ) -> Result<Vec<Demonstration>, EnvError> {
        (0..n)
            .map(|_| {
                sim.reset();
                let layout = BoxLayout::nominal();
                layout.apply(sim)?;
                let variation = crate::gesture::GestureVariation::sample(rng);
                let g = crate::gesture::perform(sim, letter, &variation, rng)?;
                Ok(Demonstration {
                    recording: g.recording.clone(),
                    layout,
                    pushes: Vec::new(),
                    events: Vec::new(),
                    gesture: Some(g),
                })
            })
            .collect()
    }

    /// The five (or `n`) demonstrations of a manipulation invariant, each in a fresh layout.
    /// Nuisance factors ([`Nuisance::of`]) are drawn at random, every push preferring a
    /// candidate that gives a nuisance which has so far taken a single value (in its own
    /// demonstration, and in the last demonstration in all the others) a second one (a random
    /// one among equals), and the final push of the last demonstration must complete the set.
    /// When no verified push in a layout can, a new layout is drawn (up to
    /// [`MAX_LAYOUT_ATTEMPTS`]); there is no fallback, so in every episode every nuisance takes
    /// at least two values.
    ///
    /// Each demonstration starts afresh (its pushes aimed against [`crate::aim::DRIFT`], the
    /// corrections on top learnt over its own pushes, its
    /// layouts drawn from its own seed, the seeds drawn from `rng` up front), so the first
    /// `n − 1` are performed at once, on rayon's threads, each by a helper demonstrator with
    /// its own simulation. The last one, which completes the set, depends on them only through
    /// the nuisances they left unvaried, so it is performed beside them, by another helper, as
    /// if they had left none; if they did leave none (nearly always when each pushes three
    /// boxes; 13 of box-goal's seeds 2000–2015), that is the demonstration performing it after
    /// them gives, bit for bit (the golden digests are unchanged by it), and it is kept;
    /// otherwise its work is thrown away (counted as waste in the profile) and it is performed
    /// again after them, on `sim`, knowing theirs. Box-direction and hand-closest seeds
    /// 2000–2015 (`imitgym demonstrate`, alternating with the sequential last demonstration):
    /// 15 % and 12 % less time. The demonstrations depend on `rng` alone, not on the number of
    /// threads nor on which thread did what. When one of the first `n − 1` finds no way, the
    /// others stop at their next layout and the error is the first (in order) of those that
    /// failed; the profile's counts then depend on how far the others got. A last
    /// demonstration that finds no way stops nothing; its error (its own rejection counts,
    /// not the set's) is the set's if the guess held.
    ///
    /// With `reserved` (the reproduction layout drawn before, [`BoxLayout::reserved`]), every
    /// push keeps its hand's stroke [`crate::layout::RELOCATION_CLEARANCE`] and its arms
    /// [`RELOCATION_ARM_CLEARANCE`] (plus [`RESERVED_PLAN_MARGIN`]) from those boxes, which are
    /// not on the table while it demonstrates: a copied motion will pass them.
    pub fn demonstrate(
        &mut self,
        sim: &mut Simulation,
        invariant: &Invariant,
        n: usize,
        jitter: f64,
        reserved: Option<&BoxLayout>,
        rng: &mut impl Rng,
    ) -> Result<Vec<Demonstration>, EnvError> {
        self.forget();
        let z = self.box_z;
        let reserved = reserved.map(|l| {
            l.positions.map(|p| BoxPose {
                pos: [p[0], p[1], z],
                quat: [1.0, 0.0, 0.0, 0.0],
            })
        });
        let seeds: Vec<u64> = (0..n).map(|_| rng.random()).collect();
        let Some((&last_seed, first_seeds)) = seeds.split_last() else {
            return Ok(Vec::new());
        };
        let failed = AtomicBool::new(false);
        // The last demonstration is performed beside the others too, as if they had already
        // varied every nuisance between them (`Before::Varied`). When they have, which is
        // nearly always when each pushes three boxes, it is the demonstration that performing
        // it after them would give (its choices then no longer depend on theirs), and both
        // cores work through all five instead of one core through the last.
        let firsts_len = first_seeds.len();
        let speculate = self.last_beside && firsts_len > 0;
        let helpers = self.helpers(firsts_len + usize::from(speculate))?;
        let results: Vec<Result<Option<Demonstration>, EnvError>> = helpers
            .par_iter_mut()
            .enumerate()
            .map(|(i, h)| {
                let last = i == firsts_len;
                let (seed, before) = if last {
                    (last_seed, Before::Varied)
                } else {
                    (first_seeds[i], Before::Pushes(&[]))
                };
                h.demonstrator.forget();
                h.demonstrator.reserved = reserved;
                h.demonstrator.aimed_from_start = true;
                let d = h.demonstrator.demonstrate_one(
                    &mut h.sim,
                    invariant,
                    (i, n),
                    before,
                    jitter,
                    seed,
                    Some(&failed),
                );
                h.demonstrator.reserved = None;
                h.demonstrator.aimed_from_start = false;
                h.demonstrator.plan_memo = HashMap::new();
                h.demonstrator.sweep_memo = HashMap::new();
                // The guessed last demonstration's failure is the set's only if the guess
                // holds: it stops nothing.
                if d.is_err() && !last {
                    failed.store(true, Ordering::Relaxed);
                }
                d
            })
            .collect();
        for h in &self.helpers[..firsts_len] {
            self.profile.add(&h.demonstrator.profile);
        }
        let mut results = results.into_iter();
        let mut demos = Vec::with_capacity(n);
        let mut failure = None;
        for d in results.by_ref().take(firsts_len) {
            match d {
                Ok(Some(d)) => demos.push(d),
                // Stopped because another failed, whose error is among these.
                Ok(None) => {}
                Err(e) => {
                    failure.get_or_insert(e);
                }
            }
        }
        if let Some(e) = failure {
            // The guessed last demonstration's work is waste with the set's.
            if speculate {
                let guess = self.helpers[firsts_len].demonstrator.profile.discarded();
                self.profile.add(&guess);
            }
            return Err(e);
        }
        if demos.len() < firsts_len {
            return Err(EnvError::demonstrator(
                "a demonstration stopped without another failing".to_string(),
            ));
        }
        let before: Vec<&[Push]> = demos.iter().map(|d| d.pushes.as_slice()).collect();
        let guessed = results
            .next()
            .filter(|_| Nuisance::unvaried(invariant, before.iter().copied()).is_empty());
        let last = match guessed {
            // Stopped (only another's failure stops it, and there was none): performed again.
            Some(Ok(None)) | None => {
                if speculate {
                    let guess = self.helpers[firsts_len].demonstrator.profile.discarded();
                    self.profile.add(&guess);
                }
                self.reserved = reserved;
                self.aimed_from_start = true;
                let last = self.demonstrate_one(
                    sim,
                    invariant,
                    (n - 1, n),
                    Before::Pushes(&before),
                    jitter,
                    last_seed,
                    None,
                );
                self.reserved = None;
                self.aimed_from_start = false;
                // The plans are of no use to the next reset's demonstrations: free them.
                self.plan_memo = HashMap::new();
                self.sweep_memo = HashMap::new();
                last
            }
            Some(guessed) => {
                self.profile
                    .add(&self.helpers[firsts_len].demonstrator.profile);
                self.profile.last_beside += 1;
                guessed
            }
        };
        demos.push(last?.ok_or_else(|| {
            EnvError::demonstrator("the last demonstration of a set stopped".to_string())
        })?);
        let unvaried = Nuisance::unvaried(invariant, demos.iter().map(|d| d.pushes.as_slice()));
        if !unvaried.is_empty() {
            // The last push of the last demonstration must complete the set, so this cannot
            // happen; it is checked rather than assumed.
            return Err(EnvError::demonstrator(format!(
                "`{invariant}`: the nuisances {unvaried:?} took a single value"
            )));
        }
        Ok(demos)
    }

    /// Demonstration `i` of `n` (`which`), in layouts drawn from `seed`, each push preferring
    /// candidates that vary the nuisances still unvaried over `before` and its own pushes;
    /// the last one (`i + 1 == n`) must leave none unvaried. `Ok(None)` when `stop` was set
    /// before it found a way.
    #[allow(clippy::too_many_arguments)]
    fn demonstrate_one(
        &mut self,
        sim: &mut Simulation,
        invariant: &Invariant,
        (i, n): (usize, usize),
        before: Before<'_>,
        jitter: f64,
        seed: u64,
        stop: Option<&AtomicBool>,
    ) -> Result<Option<Demonstration>, EnvError> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let shoulders = self.shoulders;
        let inv = *invariant;
        let n_pushes = pushes_per_demonstration(&inv);
        let last = i + 1 == n;
        for attempt in 1..=MAX_LAYOUT_ATTEMPTS {
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                return Ok(None);
            }
            self.profile.layouts += 1;
            let layout = BoxLayout::shuffled(&mut rng, layout_jitter(jitter, attempt));
            let mut order_rng = rand_chacha::ChaCha8Rng::from_rng(&mut rng);
            let choose = |k: usize, boxes: &[[f64; 3]; N_BOXES], done: &[Push]| {
                let mut all = candidate_pushes(&inv, k, boxes, &shoulders, done);
                // A box about as far from both shoulders could be perceived the other
                // side of close-far: not pushed.
                all.retain(|&(b, _, _)| close_far_is_clear(boxes[b], &shoulders));
                all.shuffle(&mut order_rng);
                // How many nuisances would still take one value with this candidate.
                let unvaried = |&(b, d, h): &Candidate| {
                    let Before::Pushes(before) = before else {
                        return 0;
                    };
                    let mut these = done.to_vec();
                    these.push(Push {
                        box_index: b,
                        direction: d,
                        hand: h,
                        closer: is_closer(h, boxes[b], &shoulders),
                    });
                    let sets = before.iter().copied().chain([these.as_slice()]);
                    Nuisance::unvaried(&inv, sets)
                        .into_iter()
                        .filter(|n| *n != Nuisance::Order || k + 1 == n_pushes)
                        .count()
                };
                let mut scored: Vec<(usize, Candidate)> =
                    all.into_iter().map(|c| (unvaried(&c), c)).collect();
                if last && k + 1 == n_pushes {
                    scored.retain(|(u, _)| *u == 0);
                }
                // Stable: among candidates that vary as much, the shuffled order stays.
                scored.sort_by_key(|(u, _)| *u);
                scored.into_iter().map(|(_, c)| c).collect()
            };
            if let Some(d) = self.perform(sim, &layout, n_pushes, choose)? {
                return Ok(Some(d));
            }
        }
        Err(EnvError::demonstrator(format!(
            "demonstration {} of `{inv}`: no clear, reachable, verified way in \
             {MAX_LAYOUT_ATTEMPTS} layouts{} ({})",
            i + 1,
            if last {
                " that also varies every nuisance"
            } else {
                ""
            },
            self.profile.rejections()
        )))
    }
}
