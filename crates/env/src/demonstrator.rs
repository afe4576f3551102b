//! The scripted demonstrator: performs the task five times, each in a freshly jittered and
//! shuffled layout, varying everything that is not the invariant.

use imitgym_sim::{
    Command, Hand, JointReference, JointTrajectory, N_BOXES, N_JOINTS, REST_POSTURE, ReachError,
    ReachPlanner, Recorder, Recording, Scene, Simulation,
};
use rand::Rng;
use rand::seq::SliceRandom;

use crate::EnvError;
use crate::direction::Direction;
use crate::events::{Event, is_closer, segment};
use crate::invariant::Invariant;
use crate::layout::BoxLayout;

/// The paper's hand–object distance |C| (m): "three points, located 10 cm to the right of the
/// box, at the center of the box and 10 cm to the left of the box" (Section 3.1).
pub const HAND_OBJECT_DISTANCE: f64 = 0.10;
/// Height above the box centre of the approach and retreat points (m), so that the hand comes
/// down behind the box instead of sweeping across the table.
pub const APPROACH_HEIGHT: f64 = 0.10;
/// Duration of each leg of a push (s): 10 cm legs at a peak speed of about 30 cm/s.
pub const LEG_TIME_S: f64 = 0.6;
/// Duration of the first leg, from rest to above the run-up point (s): up to 40 cm.
pub const APPROACH_TIME_S: f64 = 0.9;
/// Duration of the return to above the hand's rest position (s).
pub const RETURN_TIME_S: f64 = 0.8;
/// Held still at the end of a demonstration (s), so that the boxes come to rest.
pub const SETTLE_S: f64 = 0.3;
/// How far a push carries the box's centre (m): the hand ends 10 cm past the box's start,
/// pushing the box ahead of its plate (half the box plus half the plate); measured 13.6–14.1 cm
/// in `crates/sim/tests/reach.rs` and the demo.
pub const PUSH_TRAVEL: f64 = 0.145;
/// Minimum distance (m) between another box's centre and the path of the pushed box or of the
/// hand's run-up: one box width plus margin, so that a push never touches a second box.
pub const CLEARANCE: f64 = 0.10;
/// A box that moved less than this (m) during someone else's push was left alone (well below
/// the segmentation's hit threshold).
pub const UNTOUCHED_TOLERANCE: f64 = 0.005;
/// Layouts the demonstrator tries for one demonstration before giving up (a fixed direction or
/// order is not always clear and reachable in every arrangement).
pub const MAX_LAYOUT_ATTEMPTS: usize = 12;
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

/// Performs pushes with the reach primitive (QP IK on arm and trunk).
pub struct Demonstrator {
    planners: [ReachPlanner; 2],
    shoulders: [[f64; 3]; 2],
    rest_hands: [[f64; 3]; 2],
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
    from: &[f64; N_JOINTS],
    to: &[f64; N_JOINTS],
) -> Result<imitgym_sim::StepOutcome, EnvError> {
    let dt = sim.control_dt();
    let qd: [f64; N_JOINTS] = std::array::from_fn(|i| (to[i] - from[i]) / dt);
    Ok(sim.step(Command::Track(JointReference {
        q: from,
        qd: Some(&qd),
        qdd: None,
    }))?)
}

/// A candidate push: which box, which way, which hand.
pub type Candidate = (usize, Direction, Hand);

/// Chooses candidate pushes for push number `k`, given where the boxes are, in order of
/// preference.
pub type Chooser<'a> = dyn FnMut(usize, &[[f64; 3]; N_BOXES]) -> Vec<Candidate> + 'a;

/// What [`Demonstrator::execute_pushes`] did: the pushes, and the joint targets it sent.
pub type Executed = (Vec<Push>, Vec<[f64; N_JOINTS]>);

/// Every push (box, direction, hand) that shows `invariant` as push number `k` of a
/// demonstration, for boxes at `boxes`, in a fixed order (box, then direction, then hand).
pub fn candidate_pushes(
    invariant: &Invariant,
    k: usize,
    boxes: &[[f64; 3]; N_BOXES],
    shoulders: &[[f64; 3]; 2],
) -> Vec<Candidate> {
    let mut all = Vec::new();
    for (b, &at) in boxes.iter().enumerate() {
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

/// Distance from point `p` to the segment `a`–`b` (planar).
fn point_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - s * dx).hypot(p[1] - a[1] - s * dy)
}

impl Demonstrator {
    /// A demonstrator for `scene`.
    pub fn new(scene: &Scene) -> Result<Self, EnvError> {
        let planners = [
            ReachPlanner::new(scene, Hand::Right, true)?,
            ReachPlanner::new(scene, Hand::Left, true)?,
        ];
        let sim = Simulation::new(scene);
        Ok(Demonstrator {
            planners,
            shoulders: [
                sim.shoulder_position(Hand::Right),
                sim.shoulder_position(Hand::Left),
            ],
            rest_hands: [
                sim.hand_position(Hand::Right),
                sim.hand_position(Hand::Left),
            ],
        })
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

    /// Whether, after a push of box `b` in `d` from `before`, only `b` moved, by at least
    /// [`MIN_HIT_DISPLACEMENT`](crate::events::MIN_HIT_DISPLACEMENT) and in direction `d`.
    fn push_went_as_planned(
        sim: &Simulation,
        before: &[[f64; 3]; N_BOXES],
        b: usize,
        d: Direction,
    ) -> Result<bool, EnvError> {
        for (o, p0) in before.iter().enumerate() {
            let p1 = sim.box_pose(o)?.pos;
            let (dx, dy) = (p1[0] - p0[0], p1[1] - p0[1]);
            let moved = dx.hypot(dy);
            if o == b {
                if moved < 2.0 * crate::events::MIN_HIT_DISPLACEMENT
                    || Direction::of(dx, dy) != Some(d)
                {
                    return Ok(false);
                }
            } else if moved > UNTOUCHED_TOLERANCE {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// The hand's legs for pushing a box at `p` in `d`, each `(point, duration)`: down behind the
    /// run-up point, then one straight stroke through the paper's three points X_O − C, X_O,
    /// X_O + C (the hand passes X_O at full speed, half-way), then up.
    pub fn push_legs(p: [f64; 3], d: Direction) -> [([f64; 3], f64); 4] {
        let u = d.unit();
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
        let mut legs = Self::push_legs(box_pos, d).to_vec();
        let r = self.rest_hands[hand.index()];
        let top = legs[3].0[2].max(r[2]);
        legs.push(([r[0], r[1], top], RETURN_TIME_S));
        legs.push((r, LEG_TIME_S));
        match self.planners[hand.index()].plan_legs(q_start, &legs) {
            Ok(t) => Ok(Some(t)),
            Err(ReachError::Unreachable { .. }) => Ok(None),
            Err(e) => Err(e.into()),
        }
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
        mut choose: impl FnMut(usize, &[[f64; 3]; N_BOXES]) -> Vec<(usize, Direction, Hand)>,
    ) -> Result<Option<Demonstration>, EnvError> {
        sim.reset();
        layout.apply(sim)?;
        sim.start_recording(Recorder::new());
        let Some((pushes, _)) =
            self.execute_pushes(sim, n_pushes, &mut choose, Tracking::Feedforward)?
        else {
            sim.finish_recording();
            return Ok(None);
        };
        let recording = sim.finish_recording().expect("recording was started");
        let events = segment(&recording, &self.shoulders);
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
        for k in 0..n_pushes {
            let boxes: [[f64; 3]; N_BOXES] =
                std::array::from_fn(|b| sim.box_pose(b).map(|p| p.pos).unwrap_or([0.0; 3]));
            let mut done = false;
            for (b, d, hand) in choose(k, &boxes) {
                if !Self::push_is_clear(&boxes, b, d) {
                    continue;
                }
                let Some(traj) = self.plan_push(&q, boxes[b], d, hand)? else {
                    continue;
                };
                let saved = sim.checkpoint();
                let (_, knots) = traj.knots();
                let q_end = *knots.last().expect("a trajectory has knots");
                // The last few millimetres back to the exact rest posture, in joint space.
                let back = JointTrajectory::from_knots(
                    vec![0.0, LEG_TIME_S],
                    vec![q_end, REST_POSTURE],
                    &[true, true],
                )?;
                let mut touched = [[false; N_BOXES]; 2];
                let mut sent = Vec::new();
                // Every push starts and ends at rest, so the previous target is the rest posture.
                let mut prev = REST_POSTURE;
                for (t, settle) in [(&traj, 0.0), (&back, SETTLE_S)] {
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
                        if let Some(div) = outcome.diverged {
                            return Err(EnvError::Demonstrator {
                                what: format!("push {k}"),
                                reason: format!("physics diverged: {div:?}"),
                            });
                        }
                        let now = sim.hand_box_contacts();
                        for h in 0..2 {
                            for o in 0..N_BOXES {
                                touched[h][o] |= now[h][o];
                            }
                        }
                    }
                }
                // Like a person who fumbles, try again another way if the push went wrong: the
                // other hand or another box was touched (a forearm can brush one), or the box
                // went astray. The physical contacts, not the segmentation, decide.
                let only_planned_contact = (0..2)
                    .all(|h| (0..N_BOXES).all(|o| touched[h][o] == (h == hand.index() && o == b)));
                if !only_planned_contact || !Self::push_went_as_planned(sim, &boxes, b, d)? {
                    sim.restore(&saved)?;
                    continue;
                }
                q = REST_POSTURE;
                targets.extend(sent);
                pushes.push(Push {
                    box_index: b,
                    direction: d,
                    hand,
                    closer: is_closer(hand, boxes[b], &self.shoulders),
                });
                done = true;
                break;
            }
            if !done {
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
    /// Nuisance factors are drawn at random; on the last demonstration, a factor that has so far
    /// taken one value only is forced to change, so every nuisance varies within the set.
    pub fn demonstrate(
        &mut self,
        sim: &mut Simulation,
        invariant: &Invariant,
        n: usize,
        jitter: f64,
        rng: &mut impl Rng,
    ) -> Result<Vec<Demonstration>, EnvError> {
        let mut demos: Vec<Demonstration> = Vec::with_capacity(n);
        let shoulders = self.shoulders;
        for i in 0..n {
            let mut attempt = 0;
            loop {
                attempt += 1;
                let layout = BoxLayout::shuffled(rng, jitter);
                let last = i + 1 == n;
                let seen: Vec<Push> = demos
                    .iter()
                    .flat_map(|d| d.pushes.iter().copied())
                    .collect();
                let single = |f: &dyn Fn(&Push) -> usize| -> Option<usize> {
                    let first = seen.first().map(f)?;
                    seen.iter().all(|p| f(p) == first).then_some(first)
                };
                // Values a forced change must avoid (None: free).
                let (avoid_box, avoid_dir, avoid_hand, avoid_close) = if last {
                    (
                        single(&|p| p.box_index),
                        single(&|p| p.direction.index()),
                        single(&|p| p.hand.index()),
                        single(&|p| usize::from(p.closer)),
                    )
                } else {
                    (None, None, None, None)
                };
                let n_pushes = if matches!(invariant, Invariant::Sequence(_)) {
                    N_BOXES
                } else {
                    1
                };
                let mut order_rng = rand_chacha::ChaCha8Rng::from_rng(rng);
                let inv = *invariant;
                let choose = |k: usize, boxes: &[[f64; 3]; N_BOXES]| {
                    let mut all = candidate_pushes(&inv, k, boxes, &shoulders);
                    all.shuffle(&mut order_rng);
                    let closer = |b: usize, h: Hand| is_closer(h, boxes[b], &shoulders);
                    let fresh = |&(b, d, h): &(usize, Direction, Hand)| {
                        avoid_box.is_none_or(|v| {
                            v != b || matches!(inv, Invariant::Box(_) | Invariant::Sequence(_))
                        }) && avoid_dir.is_none_or(|v| {
                            v != d.index() || matches!(inv, Invariant::Direction(_))
                        }) && avoid_hand
                            .is_none_or(|v| v != h.index() || matches!(inv, Invariant::Hand(_)))
                            && avoid_close.is_none_or(|v| {
                                v != usize::from(closer(b, h))
                                    || matches!(inv, Invariant::ClosestHand)
                            })
                    };
                    let (mut preferred, rest): (Vec<_>, Vec<_>) = all.into_iter().partition(fresh);
                    preferred.extend(rest);
                    preferred
                };
                match self.perform(sim, &layout, n_pushes, choose)? {
                    Some(d) => {
                        demos.push(d);
                        break;
                    }
                    None if attempt < MAX_LAYOUT_ATTEMPTS => continue,
                    None => {
                        return Err(EnvError::Demonstrator {
                            what: format!("demonstration {} of {inv:?}", i + 1),
                            reason: format!(
                                "no clear, reachable way in {MAX_LAYOUT_ATTEMPTS} layouts"
                            ),
                        });
                    }
                }
            }
        }
        Ok(demos)
    }
}

use rand::SeedableRng;
