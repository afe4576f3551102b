//! Levels 1–3 with an imitator other than the DB humanoid: the push is chosen as for the
//! humanoid ([`super::manipulation`]: which box, which way, which hand), and reproduced as the
//! hand's path through the paper's three points — the demonstrator's legs
//! ([`Demonstrator::push_legs`]: down behind the box, one straight stroke through X′_O − C,
//! X′_O, X′_O + C, up) — sent as `hand_targets` actions, which the env turns into joint targets
//! with its QP IK on the imitator's own kinematics ([`HandTargetIk`]). A push is kept only if
//! that same IK, run here along the path from the robot's posture, brings the hand within
//! [`HAND_PATH_TOLERANCE`] of the run-up point and of the stroke's end (the reachability check
//! of the imitator's body).
//!
//! What the DB humanoid's version has and this one does not: the joint-space plan of the arms
//! kept clear of the other boxes (`Demonstrator::plan_clear_push`), the aim against the drift
//! the demonstrations showed, and the steering of a directed push; the hand path keeps
//! [`APPROACH_HEIGHT`] above the box centres until it comes down behind the box it pushes.

use imitgym_env::demonstrator::APPROACH_HEIGHT;
use imitgym_env::{
    AgentError, Demonstrator, Direction, HAND_TARGET_HIGH, HAND_TARGET_LOW, HandTargetIk,
    Observation,
};
use imitgym_sim::{BoxPose, Hand, HandValues, N_BOXES, Scene, minimum_jerk};

use super::manipulation::{PushPlanner, PushTargets};

/// Fastest mean speed of a leg of the hand path (m/s): a leg lasts the demonstrator's time for
/// it or its length at this speed, whichever is longer. The IK moves joints at up to
/// [`imitgym_env::HAND_TARGET_MAX_JOINT_VELOCITY`] (2 rad/s), so a hand 0.5–0.9 m from its
/// shoulder follows up to about 1 m/s; a minimum-jerk leg peaks at 1.9 times its mean speed.
/// Measured by `tests/tests/env_imitators.rs` (the pushes of the one-armed arm).
pub const HAND_PATH_SPEED: f64 = 0.3;

/// How close (m) the IK run along a push's path must bring the hand to the run-up point and
/// to the stroke's end for the push to be kept: a fifth of |C| (10 cm), the stroke still
/// passing through the box.
pub const HAND_PATH_TOLERANCE: f64 = 0.02;

/// Time the hand waits at the run-up point before the stroke (s), so that the IK has caught up
/// with the last leg when the stroke starts.
pub const RUN_UP_HOLD_S: f64 = 0.2;

/// Plans and checks pushes as hand paths with an imitator's own IK.
#[derive(Debug)]
pub struct HandPusher {
    ik: HandTargetIk,
    hands: usize,
    /// The hand targets the next push starts from (the last sent).
    from: HandValues,
}

impl HandPusher {
    /// The pusher of `scene`'s robot, whose hands' IK moves `chains` (as the env's does).
    pub fn new(scene: &Scene, chains: &[Vec<String>]) -> Result<Self, AgentError> {
        let hands = scene.layout().hands().len();
        Ok(HandPusher {
            ik: HandTargetIk::new(scene, Some(chains))?,
            hands,
            from: HandValues::with_len(hands),
        })
    }

    /// Starts the next push from these hand targets (the last sent).
    pub fn start_from(&mut self, targets: HandValues) {
        self.from = targets;
    }

    /// The hand targets, one per control step of `dt`, of `hand`'s push of the box at `p` in
    /// direction `d`, starting from the hand targets `from` (one per hand; the other hands keep
    /// theirs) with the robot at joint targets `q`; `Ok(None)` when the IK cannot follow it.
    pub fn plan(
        &mut self,
        q: &[f64],
        from: &HandValues,
        p: [f64; 3],
        d: Direction,
        hand: Hand,
        dt: f64,
    ) -> Result<Option<Vec<HandValues>>, AgentError> {
        let h = hand.index();
        if h >= self.hands || from.len() != self.hands {
            return Ok(None);
        }
        let legs = Demonstrator::push_legs(p, d);
        let above = p[2] + APPROACH_HEIGHT;
        let mut points: Vec<([f64; 3], f64, f64)> = Vec::new();
        // A hand below the approach height (an arm hanging beside the table) rises first,
        // where it is, rather than cut through the table's edge.
        let start = from[h];
        if start[2] < above {
            points.push(([start[0], start[1], above], legs[0].1, 0.0));
        }
        points.push((legs[0].0, legs[0].1, 0.0));
        points.push((legs[1].0, legs[1].1, RUN_UP_HOLD_S));
        points.push((legs[2].0, legs[2].1, 0.0));
        points.push((legs[3].0, legs[3].1, 0.0));
        let run_up = points.len() - 3;
        let mut path = Vec::new();
        let mut checks = Vec::new();
        let mut at = start;
        for (k, &(to, nominal, hold)) in points.iter().enumerate() {
            push_leg(&mut path, from, h, (at, to), (nominal, hold), dt);
            if k == run_up || k == run_up + 1 {
                checks.push((path.len() - 1, to));
            }
            at = to;
        }
        // The env's IK along the path, from the robot's posture now.
        let reached = self.run_ik(q, &path, h, dt)?;
        let kept = checks
            .iter()
            .all(|&(step, point)| distance(reached[step], point) <= HAND_PATH_TOLERANCE);
        Ok(kept.then_some(path))
    }

    /// The hand targets of `hand` drawing `path` (one point per control step of `dt`) after a
    /// minimum-jerk approach of at least `approach_s` from the hand targets `from`, with the
    /// robot at joint targets `q`; the other hands keep theirs. With the targets, how far
    /// (m) the IK run along them keeps the hand from the path on average. `Ok(None)` for a
    /// hand the robot does not have or an empty path.
    pub fn follow(
        &mut self,
        q: &[f64],
        from: &HandValues,
        hand: Hand,
        path: &[[f64; 3]],
        approach_s: f64,
        dt: f64,
    ) -> Result<Option<(Vec<HandValues>, f64)>, AgentError> {
        let h = hand.index();
        let (Some(&first), true) = (path.first(), h < self.hands && from.len() == self.hands)
        else {
            return Ok(None);
        };
        // The approach starts where the env puts the hand: a target is clipped into the
        // hand-target box, so for a hand resting above it (an arm standing straight up) the
        // line from the rest would be drawn, clipped, as a pause at the box's face before the
        // letter (the one-armed test arm's own letter: 2.1 % from the rest, 1.1 % from the
        // clipped rest; `tests/tests/env_imitators.rs`,
        // `another_imitators_letter_is_told_from_the_other_letters`).
        let start: [f64; 3] =
            std::array::from_fn(|k| from[h][k].clamp(HAND_TARGET_LOW[k], HAND_TARGET_HIGH[k]));
        let mut out = Vec::new();
        push_leg(
            &mut out,
            from,
            h,
            (start, first),
            (approach_s, RUN_UP_HOLD_S),
            dt,
        );
        let drawn = out.len();
        out.extend(path.iter().map(|&p| with_hand(from, h, p)));
        let reached = self.run_ik(q, &out, h, dt)?;
        let mean = path
            .iter()
            .zip(&reached[drawn..])
            .map(|(&p, &r)| distance(p, r))
            .sum::<f64>()
            / path.len() as f64;
        Ok(Some((out, mean)))
    }

    /// Hand `h`'s position after each tick of the IK along `path` from joint targets `q`.
    fn run_ik(
        &mut self,
        q: &[f64],
        path: &[HandValues],
        h: usize,
        dt: f64,
    ) -> Result<Vec<[f64; 3]>, AgentError> {
        let mut q_now = imitgym_sim::JointValues::from_slice(q);
        let mut out = Vec::with_capacity(path.len());
        for targets in path {
            q_now = self.ik.tick(&q_now, targets, dt)?;
            out.push(self.ik.hand_positions(&q_now)?[h]);
        }
        Ok(out)
    }
}

/// Appends to `path` hand `h`'s leg `(at, to)` in control steps of `dt`: a straight line with a
/// minimum-jerk profile lasting the leg's `nominal` time or its length at [`HAND_PATH_SPEED`],
/// whichever is longer, then `to` held for `hold` s; the other hands keep their targets of
/// `from`.
fn push_leg(
    path: &mut Vec<HandValues>,
    from: &HandValues,
    h: usize,
    (at, to): ([f64; 3], [f64; 3]),
    (nominal, hold): (f64, f64),
    dt: f64,
) {
    let duration = nominal.max(distance(at, to) / HAND_PATH_SPEED);
    let steps = (duration / dt).ceil().max(1.0) as usize;
    for s in 1..=steps {
        let w = minimum_jerk(s as f64 / steps as f64);
        let p = std::array::from_fn(|i| at[i] + w * (to[i] - at[i]));
        path.push(with_hand(from, h, p));
    }
    let held = with_hand(from, h, to);
    path.extend(std::iter::repeat_n(held, (hold / dt).round() as usize));
}

/// The hand targets `from` with hand `h`'s replaced by `p`.
fn with_hand(from: &HandValues, h: usize, p: [f64; 3]) -> HandValues {
    let mut t = *from;
    t[h] = p;
    t
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
}

/// Bounds of the scale a letter is drawn at by another imitator (the ratio of its hand's reach
/// to the demonstrator's, [`imitgym_sim::Simulation::hand_reach`]): from half to one and a half
/// times the demonstrator's size, so that a long arm does not sweep the room and a short one
/// still draws a letter it can be scored on.
pub const LETTER_SCALE: [f64; 2] = [0.5, 1.5];

/// How much smaller the letter is drawn, each time, when the imitator cannot follow it at the
/// size before (up to [`LETTER_SHRINKS`] times).
pub const LETTER_SHRINK: f64 = 0.8;
/// How many times the letter may be drawn smaller.
pub const LETTER_SHRINKS: usize = 3;

/// The demonstrator's (the DB humanoid's) right hand drawing the letter of `trajectory` (its
/// joints, as the paper's agent reproduces a recognised letter for the humanoid), sampled every
/// `dt` from `from` to `to` (s), by the humanoid's own forward kinematics.
pub fn demonstrator_hand_path(
    trajectory: &imitgym_sim::JointTrajectory,
    from: f64,
    to: f64,
    dt: f64,
) -> Result<Vec<[f64; 3]>, AgentError> {
    let db = Scene::builtin()?;
    let mut humanoid = imitgym_sim::Simulation::new(&db);
    let steps = ((to - from) / dt).ceil().max(0.0) as usize;
    (0..=steps)
        .map(|k| {
            let (q, _, _) = trajectory.sample(from + k as f64 * dt);
            humanoid.set_joint_positions(&q)?;
            Ok(humanoid.hand_position(Hand::Right)?)
        })
        .collect()
}

/// The letter `path` of the demonstrator's hand for an imitator: scaled about its centre by
/// `scale`, where the demonstrator drew it (the imitators stand where it stands).
pub fn scaled_letter(path: &[[f64; 3]], scale: f64) -> Vec<[f64; 3]> {
    let n = path.len().max(1) as f64;
    let centre: [f64; 3] = std::array::from_fn(|i| path.iter().map(|p| p[i]).sum::<f64>() / n);
    path.iter()
        .map(|p| std::array::from_fn(|i| centre[i] + scale * (p[i] - centre[i])))
        .collect()
}

impl PushPlanner for HandPusher {
    fn plan(
        &mut self,
        boxes: &[BoxPose; N_BOXES],
        b: usize,
        d: Direction,
        hand: Hand,
        now: &Observation,
        dt: f64,
    ) -> Result<Option<PushTargets>, AgentError> {
        let from = self.from;
        Ok(self
            .plan(&now.joint_pos, &from, boxes[b].pos, d, hand, dt)?
            .map(PushTargets::Hands))
    }
}

/// Hand targets sent one per control step; the last is held once they are all sent.
#[derive(Debug, Clone, Default)]
pub struct HandStream {
    targets: Vec<HandValues>,
    k: usize,
    held: HandValues,
}

impl HandStream {
    /// The stream of `targets`, holding `held` if it is empty.
    pub fn new(targets: Vec<HandValues>, held: HandValues) -> Self {
        HandStream {
            targets,
            k: 0,
            held,
        }
    }

    /// Whether every target has been sent.
    pub fn finished(&self) -> bool {
        self.k >= self.targets.len()
    }

    /// The target last sent (`held` before any).
    pub fn last_sent(&self) -> HandValues {
        self.k
            .checked_sub(1)
            .and_then(|k| self.targets.get(k))
            .copied()
            .unwrap_or(self.held)
    }

    /// The next target.
    pub fn next_target(&mut self) -> HandValues {
        let t = self
            .targets
            .get(self.k)
            .or(self.targets.last())
            .copied()
            .unwrap_or(self.held);
        self.k += 1;
        t
    }
}
