//! Steering a directed push (s21) while it happens: the robot watches the box it pushes and,
//! when the box heads off the demonstrated direction, turns the rest of its stroke.
//!
//! The paper's robot reached its three target points open loop. Its drift correction
//! ([`observed_drift`](super::manipulation::observed_drift)) comes from the demonstrations, at
//! the demonstrator's slots; the reproduction's boxes stand elsewhere (the relocated layout),
//! where a box can turn the other way: over 50 seeds of box-direction one push of a box in the
//! far right corner, aimed 20° against the drift the demonstrations showed, went off 28° the
//! other way from its first centimetre and ended in the neighbouring compass sector (seed
//! 4132333714622360648). Level 2's invariant is the direction, so the agent checks it once
//! during the stroke, from what it observes of the box: after [`STEER_AFTER`] of travel, a
//! heading more than [`STEER_TOLERANCE`] off the direction turns the stroke's remainder
//! against the error (and the hand's aim for any further push in that direction). The
//! remainder starts from the posture last commanded, at rest in velocity: the hand pauses for
//! a moment and pushes on in the new direction. Another imitator's push is steered the same
//! way, its stroke's remainder sent as hand targets ([`super::hand_path::turned_stroke`]).

use imitgym_env::Direction;
use imitgym_env::demonstrator::{
    APPROACH_HEIGHT, APPROACH_TIME_S, HAND_OBJECT_DISTANCE, LEG_TIME_S, MAX_AIM, PushPlan,
    RETURN_TIME_S,
};
use imitgym_sim::{Hand, N_JOINTS, ReachError, ReachPlanner};

/// Box travel (m) after which the heading of a directed push is judged: 2 cm, a seventh of a
/// push (the box starts to move when the hand reaches it, half-way through the stroke, and
/// goes about 14.5 cm, `imitgym_env::demonstrator::PUSH_TRAVEL`). Earlier, the contact is still
/// settling; later, less of the push is left to correct.
pub const STEER_AFTER: f64 = 0.02;

/// How far (rad) the heading may be off the direction before the stroke is turned: 12°.
/// The demonstrations' own accepted pushes are within 17.5° (the 22.5° sector less
/// `imitgym_env::demonstrator::DIRECTION_MARGIN`) and mostly within 10°; a push that started
/// 12° off is turned, one within it is left alone, so the pushes that already go well are
/// not disturbed (`tests/benchmark.rs` over 50 seeds).
pub const STEER_TOLERANCE: f64 = 12.0 * std::f64::consts::PI / 180.0;

/// Shortest remainder of a stroke (m) that is worth turning: 3 cm.
pub const MIN_STEERED_STROKE: f64 = 0.03;

/// A directed push in progress: what the agent needs to judge it and turn its stroke.
#[derive(Debug, Clone)]
pub struct Steering {
    /// The pushed box.
    pub box_index: usize,
    /// Where it stood before the push (plane).
    pub start: [f64; 2],
    /// The demonstrated direction.
    pub direction: Direction,
    /// The pushing hand.
    pub hand: Hand,
    /// The aim the stroke was planned with (rad, counter-clockwise from `direction`).
    pub aim: f64,
    /// The stroke's planned end (the paper's X_O + C, aimed).
    pub stroke_end: [f64; 3],
    /// The indices of the stroke's targets in the push's targets (half-open): the values of
    /// the target stream's count of targets sent while the stroke's targets are being sent.
    pub stroke_steps: (usize, usize),
    /// Whether the heading has been judged (once per push).
    pub judged: bool,
}

impl Steering {
    /// The steering of a push of the box at `box_pos` in `direction` by `hand`, planned with
    /// `aim`, its targets one per control step of `dt`.
    pub fn new(
        box_index: usize,
        box_pos: [f64; 3],
        direction: Direction,
        hand: Hand,
        aim: f64,
        dt: f64,
    ) -> Self {
        let u = aimed(direction, aim);
        let c = HAND_OBJECT_DISTANCE;
        // Target s is the plan at (s + 1) dt, so the targets of (t0, t1] are s in
        // [t0 / dt, t1 / dt); the stroke is the third leg (after the approach above the
        // run-up point and the descent to it), two legs long.
        let step = |t: f64| (t / dt).round() as usize;
        let t0 = APPROACH_TIME_S + LEG_TIME_S;
        Self::of_hand_push(
            box_index,
            box_pos,
            (direction, hand, aim),
            [box_pos[0] + c * u[0], box_pos[1] + c * u[1], box_pos[2]],
            (step(t0), step(t0 + 2.0 * LEG_TIME_S)),
        )
    }

    /// The steering of a push of the box at `box_pos` in `direction` by `hand`, planned with
    /// `aim`, whose stroke ends at `stroke_end` and is sent as the targets `stroke_steps`
    /// (half-open indices): another imitator's ([`super::hand_path::HandPush`]), or the DB
    /// humanoid's ([`Steering::new`]).
    pub fn of_hand_push(
        box_index: usize,
        box_pos: [f64; 3],
        (direction, hand, aim): (Direction, Hand, f64),
        stroke_end: [f64; 3],
        stroke_steps: (usize, usize),
    ) -> Self {
        Steering {
            box_index,
            start: [box_pos[0], box_pos[1]],
            direction,
            hand,
            aim,
            stroke_end,
            stroke_steps,
            judged: false,
        }
    }

    /// The new aim when, at control step `step` of the push, the box is at `box_pos`: `Some`
    /// once per push, during the stroke, after [`STEER_AFTER`] of travel, when the heading is
    /// more than [`STEER_TOLERANCE`] off (the aim turned by the error, within ±[`MAX_AIM`]);
    /// `None` otherwise.
    pub fn judge(&mut self, step: usize, box_pos: [f64; 3]) -> Option<f64> {
        if self.judged || step < self.stroke_steps.0 || step >= self.stroke_steps.1 {
            return None;
        }
        let (dx, dy) = (box_pos[0] - self.start[0], box_pos[1] - self.start[1]);
        if dx.hypot(dy) < STEER_AFTER {
            return None;
        }
        self.judged = true;
        let off = self.direction.deviation(dx, dy);
        (off.abs() > STEER_TOLERANCE).then(|| (self.aim - off).clamp(-MAX_AIM, MAX_AIM))
    }

    /// The rest of the push with the stroke turned to `aim`: from the posture `q` (the last
    /// target sent) and the hand at `hand_pos`, the stroke's remainder along the new aim, up,
    /// back above the hand's rest position `rest_hand` and to the rest posture; the targets one
    /// per control step of `dt`. `Ok(None)` when too little of the stroke is left or a point
    /// is out of reach.
    ///
    /// # Errors
    /// A planner failure other than an unreachable point.
    pub fn turned(
        &self,
        planner: &mut ReachPlanner,
        q: &[f64; N_JOINTS],
        hand_pos: [f64; 3],
        rest_hand: [f64; 3],
        aim: f64,
        dt: f64,
    ) -> Result<Option<Vec<[f64; N_JOINTS]>>, ReachError> {
        let old = aimed(self.direction, self.aim);
        let left = (self.stroke_end[0] - hand_pos[0]) * old[0]
            + (self.stroke_end[1] - hand_pos[1]) * old[1];
        if left < MIN_STEERED_STROKE {
            return Ok(None);
        }
        let u = aimed(self.direction, aim);
        let z = self.stroke_end[2];
        let end = [hand_pos[0] + left * u[0], hand_pos[1] + left * u[1], z];
        // The planned stroke's mean speed: 2 C in two legs.
        let speed = HAND_OBJECT_DISTANCE / LEG_TIME_S;
        let top = (z + APPROACH_HEIGHT).max(rest_hand[2]);
        let legs = [
            (end, left / speed),
            ([end[0], end[1], z + APPROACH_HEIGHT], LEG_TIME_S),
            ([rest_hand[0], rest_hand[1], top], RETURN_TIME_S),
            (rest_hand, LEG_TIME_S),
        ];
        let push = match planner.plan_legs(q, &legs) {
            Ok(t) => t,
            Err(ReachError::Unreachable { .. }) => return Ok(None),
            Err(e) => return Err(e),
        };
        Ok(Some(PushPlan::returning(push)?.targets(dt)))
    }
}

/// The planar unit vector of `direction` turned by `aim` (rad, counter-clockwise).
pub(crate) fn aimed(direction: Direction, aim: f64) -> [f64; 2] {
    let u = direction.unit();
    let (sin, cos) = aim.sin_cos();
    [u[0] * cos - u[1] * sin, u[0] * sin + u[1] * cos]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_push_is_judged_once_during_its_stroke_and_only_when_off() {
        let d = Direction::ALL[3];
        let u = d.unit();
        let mut s = Steering::new(0, [0.4, 0.0, 0.8], d, Hand::Right, 0.2, 0.01);
        assert_eq!(s.stroke_steps, (100, 180));
        let at = |dist: f64, off: f64| {
            let (sin, cos) = off.sin_cos();
            let v = [u[0] * cos - u[1] * sin, u[0] * sin + u[1] * cos];
            [0.4 + dist * v[0], dist * v[1], 0.8]
        };
        let off = 28f64.to_radians();
        // Before the stroke, or before enough travel: not judged.
        assert_eq!(s.judge(50, at(0.05, off)), None);
        assert_eq!(s.judge(120, at(0.01, off)), None);
        assert!(!s.judged);
        // 28° off: the aim turned by the error, within MAX_AIM.
        let aim = s.judge(120, at(0.03, off)).unwrap();
        assert!((aim - (0.2 - off)).abs() < 1e-9, "{aim}");
        // Once only.
        assert_eq!(s.judge(121, at(0.04, off)), None);
        // Within the tolerance: left alone.
        let mut t = Steering::new(0, [0.4, 0.0, 0.8], d, Hand::Right, 0.0, 0.01);
        assert_eq!(t.judge(120, at(0.03, 8f64.to_radians())), None);
        assert!(t.judged);
        // Far off: the aim is clamped.
        let mut w = Steering::new(0, [0.4, 0.0, 0.8], d, Hand::Right, -0.3, 0.01);
        assert_eq!(w.judge(120, at(0.03, 1.0)), Some(-MAX_AIM));
        // Another imitator's push: judged within the stroke's steps it was given.
        let mut h = Steering::of_hand_push(
            0,
            [0.4, 0.0, 0.8],
            (d, Hand::Right, 0.3),
            [0.5, 0.0, 0.8],
            (300, 380),
        );
        assert_eq!(h.judge(299, at(0.03, off)), None);
        assert_eq!(h.judge(380, at(0.03, off)), None);
        assert!(!h.judged);
        let aim = h.judge(300, at(0.03, off)).unwrap();
        assert!((aim - (0.3 - off)).abs() < 1e-9, "{aim}");
        assert_eq!(h.stroke_end, [0.5, 0.0, 0.8]);
    }
}
