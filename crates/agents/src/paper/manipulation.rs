//! Levels 1–3 of the imitation process (Sections 4.2.1 and 4.2.2): which box, which way and
//! which hand, from the discovered invariant; planned with the robot's own IK.
//!
//! 1. **The target object** is drawn from the object distribution P(X′_O) = h(i) / Σ h of the
//!    demonstrations (the agent's own seeded RNG): for s11 the demonstrated box, for s21, s31
//!    and s32, whose demonstrations move every box once, any box. If the drawn box cannot be
//!    pushed in the reproduction layout, the next draw (without replacement) among the boxes
//!    of non-zero probability is taken. For s12 the boxes are pushed in the discovered order.
//! 2. **Three target points** X′_O − C, X′_O, X′_O + C with |C| = 10 cm
//!    ([`imitgym_env::demonstrator::HAND_OBJECT_DISTANCE`]), the legs of
//!    [`Demonstrator::push_legs`]: along the demonstrated direction when s21 holds, otherwise
//!    along any direction with room on the table ([`Demonstrator::push_is_clear`]), tried in
//!    [`directions_by_room`] order.
//! 3. **The hand** (level 3): the demonstrated one (s31) or the one whose shoulder is closer to
//!    the target (s32); for levels 1–2, where the hand is free, the closer one first.
//! 4. **Reached in sequence by inverse kinematics** from the rest posture and back (the QP IK of
//!    the robot's own kinematics), kept only when the planned arms keep clear of the other
//!    boxes ([`Demonstrator::plan_clear_push`]); the joint targets are then sent one per
//!    control step and tracked by the torque controller. Each push is planned from what the
//!    robot sees when it is at rest (for s12, after the previous push); the agent does not
//!    rehearse on a copy of the world. A push in the demonstrated direction (s21) is watched
//!    while it happens and its stroke turned if the box heads off ([`super::steering`]).
//!
//! One push, except for s12: one push reproduces the goal, the path or the hand–object
//! relation, and each further push is one more chance to disturb another box.

use imitgym_env::demonstrator::{PUSH_TRAVEL, predicted_after};
use imitgym_env::events::is_closer;
use imitgym_env::{AgentError, Demonstrator, Direction, Invariant, Observation, Observed};
use imitgym_sim::{BoxPose, Hand, N_BOXES, N_JOINTS};
use rand::Rng;

use super::hand_path::HandPush;
use super::strategy::Determination;

/// The table's centre in the plane (m): the middle of `imitgym_env::demonstrator::TABLE_X` and
/// y = 0. A push whose box ends nearer to it keeps the most room from the table's edges.
const TABLE_CENTRE: [f64; 2] = [0.45, 0.0];

/// The eight directions for a push of box `b` of the boxes at `centres`, in order of how far
/// from the other boxes it would leave it (in steps of [`SPACING_STEP`]), then of how near to
/// the table's centre (ties by the direction's number): "any reachable direction" made
/// deterministic, preferring the pushes that keep the boxes apart (room for the pushes after
/// it) and on the table.
pub fn directions_by_room(centres: &[[f64; 3]; N_BOXES], b: usize) -> Vec<Direction> {
    let at = centres[b];
    let end = |d: &Direction| {
        let u = d.unit();
        [at[0] + PUSH_TRAVEL * u[0], at[1] + PUSH_TRAVEL * u[1]]
    };
    let apart = |d: &Direction| {
        let e = end(d);
        let nearest = (0..N_BOXES)
            .filter(|&o| o != b)
            .map(|o| (e[0] - centres[o][0]).hypot(e[1] - centres[o][1]))
            .fold(f64::INFINITY, f64::min);
        -(nearest / SPACING_STEP).floor()
    };
    let centre = |d: &Direction| {
        let e = end(d);
        (e[0] - TABLE_CENTRE[0]).hypot(e[1] - TABLE_CENTRE[1])
    };
    let mut dirs = Direction::ALL.to_vec();
    dirs.sort_by(|x, y| {
        apart(x)
            .total_cmp(&apart(y))
            .then(centre(x).total_cmp(&centre(y)))
    });
    dirs
}

/// Distances between boxes (m) closer than this count as equal when directions are ordered
/// by how far apart they leave the boxes: 5 cm, half a box's clearance
/// ([`imitgym_env::demonstrator::CLEARANCE`]).
pub const SPACING_STEP: f64 = 0.05;

/// The drift the demonstrations showed, per hand and direction (rad, counter-clockwise): the
/// mean angle from the hitting hand's stroke (its planar displacement while the box moved) to
/// the box's displacement, over the hits of that hand in that direction. A box pushed by the
/// right hand toward the body and to the right turns further right (about 25°), and the
/// demonstrator aimed against it; the agent aims its own pushes by the same amount.
pub fn observed_drift(observed: &Observed) -> [[Option<f64>; 8]; 2] {
    let mut sums = [[(0.0, 0usize); 8]; 2];
    for d in observed.demonstrations.iter() {
        let Some(rec) = d.recording() else { continue };
        for e in d.events() {
            let at = |t: f64| {
                let k = rec
                    .joint_time
                    .iter()
                    .position(|&x| x >= t)
                    .unwrap_or(rec.joint_time.len().saturating_sub(1));
                [
                    rec.hand_pos[[k, e.hand.index(), 0]],
                    rec.hand_pos[[k, e.hand.index(), 1]],
                ]
            };
            let (p0, p1) = (at(e.start), at(e.end));
            let stroke = [p1[0] - p0[0], p1[1] - p0[1]];
            let moved = e.displacement;
            if stroke[0].hypot(stroke[1]) < 1e-3 || moved[0].hypot(moved[1]) < 1e-3 {
                continue;
            }
            let drift = (stroke[0] * moved[1] - stroke[1] * moved[0])
                .atan2(stroke[0] * moved[0] + stroke[1] * moved[1]);
            let s = &mut sums[e.hand.index()][e.direction.index()];
            s.0 += drift;
            s.1 += 1;
        }
    }
    sums.map(|row| row.map(|(sum, n)| (n > 0).then(|| sum / n as f64)))
}

/// The boxes in the order they are tried: a draw without replacement from the weights
/// `weights` (boxes of weight 0 are never tried).
fn draw_order(weights: &[usize; N_BOXES], rng: &mut impl Rng) -> Vec<usize> {
    let mut left: Vec<usize> = (0..N_BOXES).filter(|&b| weights[b] > 0).collect();
    let mut order = Vec::new();
    while !left.is_empty() {
        let total: usize = left.iter().map(|&b| weights[b]).sum();
        let mut r = rng.random_range(0..total);
        let mut pick = 0;
        for (k, &b) in left.iter().enumerate() {
            if r < weights[b] {
                pick = k;
                break;
            }
            r -= weights[b];
        }
        order.push(left.remove(pick));
    }
    order
}

/// A chosen push and its targets.
#[derive(Debug, Clone)]
pub struct PlannedPush {
    /// Which box.
    pub box_index: usize,
    /// Which way.
    pub direction: Direction,
    /// Which hand.
    pub hand: Hand,
    /// The targets, one per control step.
    pub targets: PushTargets,
}

/// What a planned push sends, one per control step.
#[derive(Debug, Clone)]
pub enum PushTargets {
    /// Joint targets (the DB humanoid's joint-space plan), sent as `joint_position` actions.
    Joints(Vec<[f64; N_JOINTS]>),
    /// Hand targets (another imitator's hand path, [`super::hand_path`]), sent as
    /// `hand_targets` actions.
    Hands(HandPush),
}

/// How the imitator's body makes a chosen push into targets: the DB humanoid's joint-space
/// planner ([`Demonstrator::plan_clear_push`]), or another imitator's hand path
/// ([`super::hand_path::HandPusher`]).
pub trait PushPlanner {
    /// `hand`'s push of box `b` in `d`, the boxes at `boxes` and the robot as `now` shows it;
    /// `Ok(None)` when this body cannot make it.
    fn plan(
        &mut self,
        boxes: &[BoxPose; N_BOXES],
        b: usize,
        d: Direction,
        hand: Hand,
        now: &Observation,
        dt: f64,
    ) -> Result<Option<PushTargets>, AgentError>;
}

impl PushPlanner for Demonstrator {
    fn plan(
        &mut self,
        boxes: &[BoxPose; N_BOXES],
        b: usize,
        d: Direction,
        hand: Hand,
        _now: &Observation,
        dt: f64,
    ) -> Result<Option<PushTargets>, AgentError> {
        Ok(self
            .plan_clear_push(boxes, b, d, hand)?
            .map(|plan| PushTargets::Joints(plan.targets(dt))))
    }
}

/// For s21, the share of the demonstrations' mean displacement along the direction that the
/// reproduction's pushes must add up to before the agent stops: 0.7 (about 10 cm for the
/// demonstrator's 14 cm pushes, the paper's |C|). A push that fell shorter (a box that slid
/// off the plate) is followed by one more ([`EXTRA_PUSHES`]) in the same direction: the
/// level-2 metric J₁&₂ compares the object's path with the demonstrated one. So that the
/// extra push has a box to push, the first push is of a box after whose push some box can
/// still be pushed that way, where one can be (`leaves_a_push`).
pub const PATH_SHARE: f64 = 0.7;

/// Pushes the agent may add for s21 when the path fell short ([`PATH_SHARE`]): one; a push
/// with its return takes about 3.7 s of the task's 7 s.
pub const EXTRA_PUSHES: usize = 1;

/// The pushes still to make in a reproduction, planned one at a time from what the robot
/// sees when it is back at rest (so that a box that went further than planned is pushed from
/// where it is).
#[derive(Debug, Clone)]
pub struct PushQueue {
    invariant: Option<Invariant>,
    /// The boxes still to push (s12), or still to try as the target (the others).
    pending: Vec<usize>,
    /// The boxes in the order they were drawn.
    order: Vec<usize>,
    /// Push every pending box (s12) rather than the first that can be pushed.
    all_of_them: bool,
    /// The box of the last push and where it stood before it.
    last: Option<(usize, [f64; 2])>,
    /// For s21: the displacement along the direction so far, and what it should reach.
    along: f64,
    target_along: f64,
    extra_left: usize,
    done: bool,
}

impl PushQueue {
    /// The reproduction of `determination`'s invariant (found in `observed`): for s12 the
    /// discovered order, for the others the boxes in the order of a draw from P(X'_O) with
    /// `rng` (see the [module docs](self)). Empty when nothing was discovered.
    pub fn new(determination: &Determination, observed: &Observed, rng: &mut impl Rng) -> Self {
        let invariant = determination.invariant;
        let (pending, all_of_them) = match invariant {
            None | Some(Invariant::Letter(_)) => (Vec::new(), false),
            Some(Invariant::Sequence(order)) => (order.to_vec(), true),
            Some(_) => (draw_order(&determination.counts.hits, rng), false),
        };
        let target_along = match invariant {
            Some(Invariant::Direction(d)) => {
                let u = d.unit();
                let along: Vec<f64> = observed
                    .demonstrations
                    .iter()
                    .flat_map(|x| x.events())
                    .filter(|e| e.direction == d)
                    .map(|e| e.displacement[0] * u[0] + e.displacement[1] * u[1])
                    .collect();
                PATH_SHARE * along.iter().sum::<f64>() / along.len().max(1) as f64
            }
            _ => 0.0,
        };
        PushQueue {
            invariant,
            order: pending.clone(),
            pending,
            all_of_them,
            last: None,
            along: 0.0,
            target_along,
            extra_left: EXTRA_PUSHES,
            done: false,
        }
    }

    /// Whether no push is left.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// Plans the next push for the boxes as `now` shows them, the robot at rest; `Ok(None)`
    /// when none is left that can be made. A box of a sequence that cannot be pushed is
    /// skipped; a target that cannot be pushed gives way to the next one drawn; for s21, a
    /// path that fell short of [`PATH_SHARE`] of the demonstrated one gets one more push, of
    /// the same box first.
    pub fn next(
        &mut self,
        planner: &mut dyn PushPlanner,
        observed: &Observed,
        now: &Observation,
    ) -> Result<Option<PlannedPush>, AgentError> {
        let Some(invariant) = self.invariant.filter(|_| !self.done) else {
            return Ok(None);
        };
        let boxes: [BoxPose; N_BOXES] = std::array::from_fn(|b| {
            let p = now.box_pose[b];
            BoxPose {
                pos: [p[0], p[1], p[2]],
                quat: [p[3], p[4], p[5], p[6]],
            }
        });
        if let (Invariant::Direction(d), Some((b, p0))) = (invariant, self.last.take()) {
            let u = d.unit();
            self.along += (boxes[b].pos[0] - p0[0]) * u[0] + (boxes[b].pos[1] - p0[1]) * u[1];
            if self.along < self.target_along && self.extra_left > 0 {
                self.extra_left -= 1;
                self.pending = std::iter::once(b)
                    .chain(self.order.iter().copied().filter(|&o| o != b))
                    .collect();
            }
        }
        let centres: [[f64; 3]; N_BOXES] = std::array::from_fn(|o| boxes[o].pos);
        if let Invariant::Direction(d) = invariant
            && self.extra_left > 0
        {
            // While a push may still fall short, the boxes whose push leaves one more push in
            // the direction possible come first (stable: in the drawn order among them), so
            // that the extra push has a box to push.
            let (roomy, cramped): (Vec<usize>, Vec<usize>) = self
                .pending
                .iter()
                .partition(|&&b| leaves_a_push(&centres, b, d));
            self.pending = roomy.into_iter().chain(cramped).collect();
        }
        while !self.pending.is_empty() {
            let b = self.pending.remove(0);
            let later: &[usize] = if self.all_of_them { &self.pending } else { &[] };
            if let Some(p) = plan_push(
                planner, invariant, &boxes, &centres, b, later, observed, now,
            )? {
                if !self.all_of_them {
                    self.pending.clear();
                }
                self.last = Some((b, [centres[b][0], centres[b][1]]));
                return Ok(Some(p));
            }
        }
        self.done = true;
        Ok(None)
    }
}

/// Whether, after box `b` is pushed along `d` ([`predicted_after`]), some box (`b`
/// included) can still be pushed along `d` ([`Demonstrator::push_is_clear`]).
fn leaves_a_push(centres: &[[f64; 3]; N_BOXES], b: usize, d: Direction) -> bool {
    let after = predicted_after(centres, b, d);
    (0..N_BOXES).any(|o| Demonstrator::push_is_clear(&after, o, d))
}

/// The first clear, reachable push of box `b` that keeps `invariant` and after which each box
/// of `later` still has a clear direction, or `None`. The hands are the imitator's (one for a
/// one-armed robot), closer judged from its shoulders.
#[allow(clippy::too_many_arguments)] // the push's whole situation, passed down from `next`
fn plan_push(
    planner: &mut dyn PushPlanner,
    invariant: Invariant,
    boxes: &[BoxPose; N_BOXES],
    centres: &[[f64; 3]; N_BOXES],
    b: usize,
    later: &[usize],
    observed: &Observed,
    now: &Observation,
) -> Result<Option<PlannedPush>, AgentError> {
    let at = centres[b];
    let directions = match invariant {
        Invariant::Direction(d) => vec![d],
        _ => directions_by_room(centres, b),
    };
    let shoulders = &observed.imitator.shoulders;
    let closer = Hand::BOTH
        .into_iter()
        .find(|&h| is_closer(h, at, shoulders))
        .unwrap_or(Hand::Right);
    let hands: Vec<Hand> = match invariant {
        Invariant::Hand(h) => vec![h],
        Invariant::ClosestHand => vec![closer],
        _ => vec![closer, closer.other()],
    }
    .into_iter()
    .filter(|h| h.index() < shoulders.len())
    .collect();
    let leaves_room = |d: Direction| {
        let after = predicted_after(centres, b, d);
        later.iter().all(|&o| {
            Direction::ALL
                .iter()
                .any(|&e| Demonstrator::push_is_clear(&after, o, e))
        })
    };
    // Directions that leave the later boxes room first; the others only if none does.
    let (roomy, cramped): (Vec<Direction>, Vec<Direction>) =
        directions.into_iter().partition(|&d| leaves_room(d));
    for d in roomy.into_iter().chain(cramped) {
        if !Demonstrator::push_is_clear(centres, b, d) {
            continue;
        }
        for &h in &hands {
            if let Some(targets) = planner.plan(boxes, b, d, h, now, observed.dt)? {
                return Ok(Some(PlannedPush {
                    box_index: b,
                    direction: d,
                    hand: h,
                    targets,
                }));
            }
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn a_push_that_blocks_every_further_push_in_its_direction_is_tried_last() {
        // box-direction seed 9370218965779684112 (d8, +x−y): pushing the pink box (1) toward
        // the blue one (2) leaves no box a clear d8 push, so the extra push a short path needs
        // (PATH_SHARE) had nothing to push (31 % off); pushing the blue box first leaves the
        // pink one its way.
        let centres = [
            [0.4188, -0.3386, 0.985],
            [0.4728, 0.3298, 0.985],
            [0.5803, 0.1264, 0.985],
        ];
        let d8 = Direction::ALL[7];
        assert_eq!(d8.number(), 8);
        assert!(!leaves_a_push(&centres, 1, d8));
        assert!(leaves_a_push(&centres, 2, d8));
        // The corner box (0) has no clear d8 push itself, nor does anything block the others.
        assert!(!Demonstrator::push_is_clear(&centres, 0, d8));
        assert!(leaves_a_push(&centres, 0, d8));
    }

    #[test]
    fn directions_by_room_keep_the_boxes_apart_then_central() {
        // Others far on both sides: along the x axis, away from both, nearest the centre.
        let d = directions_by_room(&[[0.45, 0.0, 0.0], [0.45, 0.4, 0.0], [0.45, -0.4, 0.0]], 0);
        let numbers: Vec<u8> = d.iter().map(|d| d.number()).collect();
        assert_eq!(&numbers[..2], &[1, 5], "{numbers:?}");
        assert_eq!(d.len(), 8);
        // A box beside another is pushed away from it.
        let d = directions_by_room(&[[0.45, 0.1, 0.0], [0.45, -0.05, 0.0], [0.2, 0.4, 0.0]], 0);
        assert_eq!(d[0].number(), 2, "{d:?}");
    }

    #[test]
    fn draw_order_skips_boxes_never_hit_and_follows_the_weights() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        assert_eq!(draw_order(&[0, 5, 0], &mut rng), vec![1]);
        let mut first = [0usize; N_BOXES];
        for _ in 0..3000 {
            let o = draw_order(&[1, 1, 2], &mut rng);
            assert_eq!(o.len(), 3);
            first[o[0]] += 1;
        }
        // Box 2 is drawn first about half of the time, boxes 0 and 1 a quarter each.
        assert!((1350..1650).contains(&first[2]), "{first:?}");
        assert!((600..900).contains(&first[0]), "{first:?}");
    }
}
