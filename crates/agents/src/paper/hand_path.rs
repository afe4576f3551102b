//! Levels 1–3 with an imitator other than the DB humanoid: the push is chosen as for the
//! humanoid ([`super::manipulation`]: which box, which way, which hand), and reproduced as the
//! hand's path through the paper's three points — the demonstrator's legs
//! ([`Demonstrator::push_legs`]: down behind the box, one straight stroke through X′_O − C,
//! X′_O, X′_O + C, up) — sent as `hand_targets` actions, which the env turns into joint targets
//! with its QP IK on the imitator's own kinematics ([`HandTargetIk`]). A push is kept only if
//! that same IK, run here along the path from the robot's posture, brings the hand within
//! [`PUSH_REACH_TOLERANCE`] of the run-up point and of the stroke's end (the reachability check
//! of the imitator's body).
//!
//! As the DB humanoid's joint-space plans are (`Demonstrator::plan_clear_push`), a push is
//! kept only if the arms' geoms, at the postures of that IK run, keep clear of the other boxes
//! ([`imitgym_sim::Clearance`], [`PLANNED_CLEARANCE`]); a directed push is steered while it
//! happens ([`super::steering`]). What the DB humanoid's version has and this one does not:
//! the aim against the drift the demonstrations showed (the drift of the demonstrator's hand,
//! not of another robot's); the hand path keeps [`APPROACH_HEIGHT`] above the box centres
//! until it comes down behind the box it pushes.

use imitgym_env::demonstrator::{APPROACH_HEIGHT, CLEARANCE_STRIDE, MAX_AIM, PLANNED_CLEARANCE};
use imitgym_env::{AgentError, Demonstrator, Direction, HandTargetBox, HandTargetIk, Observation};
use imitgym_sim::{
    BoxPose, Clearance, Hand, HandValues, JointValues, N_BOXES, Scene, minimum_jerk,
};

use super::manipulation::{PushPlanner, PushTargets};
use super::steering::{MIN_STEERED_STROKE, aimed};

/// Fastest mean speed of a leg of the hand path (m/s): a leg lasts the demonstrator's time for
/// it or its length at this speed, whichever is longer. The IK moves joints at up to
/// [`imitgym_env::HAND_TARGET_MAX_JOINT_VELOCITY`] (2 rad/s), so a hand 0.5–0.9 m from its
/// shoulder follows up to about 1 m/s; a minimum-jerk leg peaks at 1.9 times its mean speed.
/// Measured by `tests/tests/env_imitators.rs` (the pushes of the one-armed arm).
pub const HAND_PATH_SPEED: f64 = 0.3;

/// Fastest mean speed of the legs a push's hand travels above the boxes, up to above the
/// run-up point (m/s): the descent behind the box, the stroke and the rise stay at
/// [`HAND_PATH_SPEED`]. An arm resting far from the table (Gen3's and the iiwa's stand
/// straight up, the hand 1 m above the boxes) spent half the task's 7 s coming down at
/// 0.3 m/s, and a push that fell short had no time for the extra one
/// ([`super::manipulation::PATH_SHARE`]). Only a hand that starts above the transit height
/// travels so (one that rises first lags its targets: `hand_route`), and a push whose run-up
/// the IK does not reach at this speed is planned at [`HAND_PATH_SPEED`]. Measured with the
/// robots of `tests/robot_corpus` (`imitgym table1 --trials 20`; `README.md` has the table):
/// level 2 at 0.3 m/s, the Panda 5.0 %, Gen3 5.2 %; at 0.5 m/s, 2.5 %, 0.2 % (Talos, whose
/// hands rise first, unchanged).
pub const TRANSIT_SPEED: f64 = 0.5;

/// How close (m) on average the IK run along a letter's path must keep the hand to it for the
/// letter to be drawn at that size (else it is drawn smaller, [`LETTER_SHRINK`]): a fifth of
/// |C| (10 cm), which was also the pushes' tolerance before [`PUSH_REACH_TOLERANCE`].
pub const HAND_PATH_TOLERANCE: f64 = 0.02;

/// How close (m) the IK run along a push's path must bring the hand to the run-up point and
/// to the stroke's end for the push to be kept: a quarter of |C| (10 cm), the stroke still
/// passing through a 7 cm box. Measured on the Panda of `tests/robot_corpus` (level 2, 50
/// seeds, `imitgym table1 --tasks box-direction,box-goal --trials 50`): at 2 cm
/// ([`HAND_PATH_TOLERANCE`], the letters' tolerance) two pushes near its base were refused
/// for a run-up point missed by 1 mm, 4.0 %; at 2.5 cm, 2.0 % (3 cm: the same).
pub const PUSH_REACH_TOLERANCE: f64 = 0.025;

/// Time the hand waits at the run-up point before the stroke (s), so that the IK has caught up
/// with the last leg when the stroke starts.
pub const RUN_UP_HOLD_S: f64 = 0.2;

/// How far (m) [`HandPusher::plan`] measures the arms from the other boxes: 5 cm, as the DB
/// humanoid's plans are measured; only whether the least distance reaches
/// [`PLANNED_CLEARANCE`] counts.
const CLEARANCE_CAP: f64 = 0.05;

/// A push of another imitator: its hand targets, one per control step, and where its stroke
/// is among them (for [`super::steering`]).
#[derive(Debug, Clone)]
pub struct HandPush {
    /// The hand targets.
    pub targets: Vec<HandValues>,
    /// The indices of the stroke's targets (half-open): from the run-up point, after its hold,
    /// to the stroke's end.
    pub stroke_steps: (usize, usize),
    /// The stroke's end (the paper's X_O + C, aimed).
    pub stroke_end: [f64; 3],
}

/// Plans and checks pushes as hand paths with an imitator's own IK.
#[derive(Debug)]
pub struct HandPusher {
    ik: HandTargetIk,
    clearance: Clearance,
    hands: usize,
    /// The hand targets the next push starts from (the last sent).
    from: HandValues,
    /// The aims pushes are planned with, per hand and direction (rad, counter-clockwise):
    /// what steering found the boxes do ([`HandPusher::set_aim`]).
    aims: [[f64; 8]; 2],
    /// The table top's box ([`imitgym_sim::Simulation::table_top_box`]).
    table: [[f64; 3]; 2],
}

impl HandPusher {
    /// The pusher of `scene`'s robot, whose hands' IK moves `chains` (as the env's does).
    pub fn new(scene: &Scene, chains: &[Vec<String>]) -> Result<Self, AgentError> {
        let hands = scene.layout().hands().len();
        Ok(HandPusher {
            ik: HandTargetIk::new(scene, Some(chains))?,
            clearance: Clearance::new(scene),
            hands,
            from: HandValues::with_len(hands),
            aims: [[0.0; 8]; 2],
            table: imitgym_sim::Simulation::new(scene).table_top_box(),
        })
    }

    /// The hand targets that hold the hands at `rest` while they wait
    /// ([`HandTargetBox::waiting`]).
    pub fn waiting(&self, rest: &HandValues) -> HandValues {
        let mut out = *rest;
        for p in out.iter_mut() {
            *p = HandTargetBox::waiting(*p, &self.table);
        }
        out
    }

    /// Plans the pushes of `hand` in `d` with `aim` from now on (rad, counter-clockwise from
    /// `d`, within ±[`MAX_AIM`]); a non-finite aim is ignored.
    pub fn set_aim(&mut self, hand: Hand, d: Direction, aim: f64) {
        if aim.is_finite() && hand.index() < 2 {
            self.aims[hand.index()][d.index()] = aim.clamp(-MAX_AIM, MAX_AIM);
        }
    }

    /// The aim of `hand`'s pushes in `d` (rad).
    fn aim(&self, hand: Hand, d: Direction) -> f64 {
        self.aims.get(hand.index()).map_or(0.0, |a| a[d.index()])
    }

    /// Forgets the aims (a new episode).
    pub fn forget_aims(&mut self) {
        self.aims = [[0.0; 8]; 2];
    }

    /// Starts the next push from these hand targets (the last sent).
    pub fn start_from(&mut self, targets: HandValues) {
        self.from = targets;
    }

    /// `hand`'s push of box `b` of the boxes at `boxes` in direction `d` (aimed by
    /// [`HandPusher::set_aim`]), one hand target per control step of `dt`, starting from the hand
    /// targets `from` (one per hand; the other hands keep theirs) with the robot at joint
    /// targets `q`; `Ok(None)` when the IK cannot follow it, or when the arms would touch a
    /// box on the way (the other boxes all the way, the pushed one until the hand comes down
    /// behind it) from every height of [`TRANSIT_LIFTS`], travelling at [`TRANSIT_SPEED`]
    /// and, where the IK does not follow that, at [`HAND_PATH_SPEED`].
    #[allow(clippy::too_many_arguments)] // the push's whole situation, as `PushPlanner::plan`
    pub fn plan(
        &mut self,
        q: &[f64],
        from: &HandValues,
        boxes: &[BoxPose; N_BOXES],
        b: usize,
        d: Direction,
        hand: Hand,
        dt: f64,
    ) -> Result<Option<HandPush>, AgentError> {
        let h = hand.index();
        if h >= self.hands || from.len() != self.hands || b >= N_BOXES {
            return Ok(None);
        }
        let legs = Demonstrator::aimed_legs(boxes[b].pos, aimed(d, self.aim(hand, d)));
        // Whether the IK reached each lift's route at the transit speed, for the routes that
        // did not travel faster than the hand path's (a hand that rises first): the same
        // route at that speed is not run again.
        let mut slow_kept = [None; TRANSIT_LIFTS.len()];
        for speed in [TRANSIT_SPEED, HAND_PATH_SPEED] {
            for (i, lift) in TRANSIT_LIFTS.into_iter().enumerate() {
                if speed == HAND_PATH_SPEED
                    && let Some(kept) = slow_kept[i]
                {
                    // Run at the transit speed already, and not kept or not clear.
                    if kept {
                        continue;
                    }
                    break;
                }
                let route = hand_route(from, h, &legs, (lift, speed), dt);
                // The env's IK along the path, from the robot's posture now.
                let (reached, postures) = self.run_ik(q, &route.push.targets, h, dt)?;
                let kept = route
                    .checks
                    .iter()
                    .all(|&(step, point)| distance(reached[step], point) <= PUSH_REACH_TOLERANCE);
                if !route.fast {
                    slow_kept[i] = Some(kept);
                }
                if !kept {
                    // Not followed at this speed: higher up it is not either.
                    break;
                }
                if self.route_is_clear(&postures, boxes, b, route.descent)? {
                    return Ok(Some(route.push));
                }
            }
        }
        Ok(None)
    }

    /// Whether the arms' geoms at `postures` (every [`CLEARANCE_STRIDE`] control steps of a
    /// push of box `b` that comes down behind it from step `descent`) keep
    /// [`PLANNED_CLEARANCE`] from the other boxes (at `boxes`) all the way, and from box `b`
    /// until the descent: a box knocked on the way is pushed anywhere. The descent and the
    /// run-up are not checked against box `b`: a hand whose fingers reach ahead of its point
    /// comes close to the box there by design.
    fn route_is_clear(
        &mut self,
        postures: &[JointValues],
        boxes: &[BoxPose; N_BOXES],
        b: usize,
        descent: usize,
    ) -> Result<bool, AgentError> {
        let split = postures.len().min(descent / CLEARANCE_STRIDE + 1);
        let (before, during) = postures.split_at(split);
        let placed = self.clearance.place(boxes)?;
        for (part, with_b) in [(before, true), (during, false)] {
            let sweep = self.clearance.arm_sweep(part.iter().map(|q| &q[..]))?;
            for o in (0..N_BOXES).filter(|&o| o != b || with_b) {
                if self
                    .clearance
                    .least_to_box(&sweep, o, &placed, CLEARANCE_CAP)?
                    < PLANNED_CLEARANCE
                {
                    return Ok(false);
                }
            }
        }
        Ok(true)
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
        // The approach starts from the hand's target clipped into the DB humanoid's
        // hand-target box, where the demonstrator's letters are: for a hand resting outside it
        // (an arm standing straight up) the line from the rest would pass the arm through
        // awkward postures (the one-armed test arm's own letter: 2.1 % from the rest, 1.1 %
        // from the clipped rest; `tests/tests/env_imitators.rs`,
        // `another_imitators_letter_is_told_from_the_other_letters`).
        let start = HandTargetBox::default().clip(from[h]);
        let mut out = Vec::new();
        push_leg(
            &mut out,
            from,
            h,
            (start, first),
            (approach_s, RUN_UP_HOLD_S),
            HAND_PATH_SPEED,
            dt,
        );
        let drawn = out.len();
        out.extend(path.iter().map(|&p| with_hand(from, h, p)));
        let (reached, _) = self.run_ik(q, &out, h, dt)?;
        let mean = path
            .iter()
            .zip(&reached[drawn..])
            .map(|(&p, &r)| distance(p, r))
            .sum::<f64>()
            / path.len() as f64;
        Ok(Some((out, mean)))
    }

    /// Hand `h`'s position after each tick of the IK along `path` from joint targets `q`, and
    /// the joint targets every [`CLEARANCE_STRIDE`] ticks (the last included).
    fn run_ik(
        &mut self,
        q: &[f64],
        path: &[HandValues],
        h: usize,
        dt: f64,
    ) -> Result<(Vec<[f64; 3]>, Vec<JointValues>), AgentError> {
        let mut q_now = JointValues::from_slice(q);
        let mut out = Vec::with_capacity(path.len());
        let mut postures = Vec::with_capacity(path.len() / CLEARANCE_STRIDE + 2);
        for (k, targets) in path.iter().enumerate() {
            q_now = self.ik.tick(&q_now, targets, dt)?;
            out.push(self.ik.hand_positions(&q_now)?[h]);
            if k % CLEARANCE_STRIDE == 0 || k + 1 == path.len() {
                postures.push(q_now);
            }
        }
        Ok((out, postures))
    }
}

/// The rest of `hand`'s push in `d` turned from `old_aim` to `aim` (rad, counter-clockwise
/// from `d`; [`super::steering`]), the hand targets last sent being `from`: the stroke's
/// remainder (what is left of it along the old aim, up to `stroke_end`) along the new aim
/// from where `hand`'s target is, then the hand up by [`APPROACH_HEIGHT`], at
/// [`HAND_PATH_SPEED`], the other hands keeping their targets; one per control step of
/// `dt`. `None` when less than [`MIN_STEERED_STROKE`] is left (or `hand` is not in `from`).
pub fn turned_stroke(
    from: &HandValues,
    hand: Hand,
    stroke_end: [f64; 3],
    d: Direction,
    (old_aim, aim): (f64, f64),
    dt: f64,
) -> Option<Vec<HandValues>> {
    let h = hand.index();
    let at = *from.get(h)?;
    let old = aimed(d, old_aim);
    let left = (stroke_end[0] - at[0]) * old[0] + (stroke_end[1] - at[1]) * old[1];
    if left < MIN_STEERED_STROKE {
        return None;
    }
    let u = aimed(d, aim);
    let end = [at[0] + left * u[0], at[1] + left * u[1], at[2]];
    let mut out = Vec::new();
    push_leg(
        &mut out,
        from,
        h,
        (at, end),
        (0.0, 0.0),
        HAND_PATH_SPEED,
        dt,
    );
    let up = [end[0], end[1], end[2] + APPROACH_HEIGHT];
    push_leg(
        &mut out,
        from,
        h,
        (end, up),
        (0.0, 0.0),
        HAND_PATH_SPEED,
        dt,
    );
    Some(out)
}

/// How much higher (m) than the approach points a hand may travel to them, tried in turn
/// until the arms keep clear of the boxes (as [`HandPusher::plan`] checks): at the approach
/// height a forearm sweeping over the table can pass through a box standing between the hand
/// and its push; from higher up it passes over. Measured with the robots of
/// `tests/robot_corpus` (`imitgym table1 --trials 20`, level 2 reproduction error): with the
/// approach height only, the Panda 25 % and Talos 8.3 %; with these four, 5.0 % and 0 %.
pub const TRANSIT_LIFTS: [f64; 4] = [0.0, 0.1, 0.2, 0.3];

/// The hand path of a push along `legs` ([`Demonstrator::aimed_legs`]) for hand `h` from the
/// hand targets `from` (the other hands keep theirs), traveling `lift` above the approach
/// points: up where the hand is (if it is lower), over to above the run-up point (at up to
/// `transit_speed` on average if the hand started above that height, else at up to
/// [`HAND_PATH_SPEED`]), down to the approach point, then the legs.
fn hand_route(
    from: &HandValues,
    h: usize,
    legs: &[([f64; 3], f64); 4],
    (lift, transit_speed): (f64, f64),
    dt: f64,
) -> Route {
    let start = from[h];
    let (approach, approach_s) = legs[0];
    let transit = approach[2] + lift;
    let mut points: Vec<([f64; 3], f64, f64)> = Vec::new();
    if start[2] < transit {
        let [x, y, _] = HandTargetBox::default().clip(start);
        points.push(([x, y, transit], approach_s, 0.0));
    }
    if lift > 0.0 {
        points.push(([approach[0], approach[1], transit], approach_s, 0.0));
    }
    points.push((
        approach,
        if lift > 0.0 { legs[1].1 } else { approach_s },
        0.0,
    ));
    let above_run_up = points.len() - 1;
    points.push((legs[1].0, legs[1].1, RUN_UP_HOLD_S));
    let run_up = points.len() - 1;
    points.push((legs[2].0, legs[2].1, 0.0));
    points.push((legs[3].0, legs[3].1, 0.0));
    // Fast only for a hand that starts above the transit height and travels above it all
    // the way: one that rises first (the test torso's, from in front of the table's edge)
    // lags its targets, and pulled over the table at once its forearm caught under the top
    // (the torso's level 1: 0 % at 0.3 m/s, 76 % at 0.5).
    let fast = start[2] >= transit - 1e-9 && transit_speed != HAND_PATH_SPEED;
    let mut targets = Vec::new();
    let mut marks = [0; 2];
    let mut descent = 0;
    let mut at = start;
    for (k, &(to, nominal, hold)) in points.iter().enumerate() {
        let speed = if k <= above_run_up && fast {
            transit_speed
        } else {
            HAND_PATH_SPEED
        };
        push_leg(&mut targets, from, h, (at, to), (nominal, hold), speed, dt);
        if k == above_run_up {
            descent = targets.len();
        }
        if k == run_up || k == run_up + 1 {
            marks[k - run_up] = targets.len();
        }
        at = to;
    }
    let checks = [(marks[0] - 1, legs[1].0), (marks[1] - 1, legs[2].0)];
    let push = HandPush {
        targets,
        stroke_steps: (marks[0], marks[1]),
        stroke_end: legs[2].0,
    };
    Route {
        push,
        checks,
        descent,
        fast,
    }
}

/// A push's hand path ([`hand_route`]) and what is checked along it.
#[derive(Debug)]
struct Route {
    push: HandPush,
    /// The steps at which the IK must have reached the run-up point and the stroke's end,
    /// and those points.
    checks: [(usize, [f64; 3]); 2],
    /// The step at which the hand is above the run-up point, about to come down behind the
    /// box.
    descent: usize,
    /// Whether it travels at its transit speed rather than [`HAND_PATH_SPEED`].
    fast: bool,
}

/// Appends to `path` hand `h`'s leg `(at, to)` in control steps of `dt`: a straight line with a
/// minimum-jerk profile lasting the leg's `nominal` time or its length at `speed` (m/s; the
/// hand path's [`HAND_PATH_SPEED`] but for the transit, [`TRANSIT_SPEED`]), whichever is
/// longer, then `to` held for `hold` s; the other hands keep their targets of `from`.
fn push_leg(
    path: &mut Vec<HandValues>,
    from: &HandValues,
    h: usize,
    (at, to): ([f64; 3], [f64; 3]),
    (nominal, hold): (f64, f64),
    speed: f64,
    dt: f64,
) {
    let duration = nominal.max(distance(at, to) / speed);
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

/// The centre (mean point) of `path`.
pub fn centre(path: &[[f64; 3]]) -> [f64; 3] {
    let n = path.len().max(1) as f64;
    std::array::from_fn(|i| path.iter().map(|p| p[i]).sum::<f64>() / n)
}

/// The letter `path` of the demonstrator's hand for an imitator: scaled about its centre by
/// `scale`, where the demonstrator drew it (the imitators stand where it stands).
pub fn scaled_letter(path: &[[f64; 3]], scale: f64) -> Vec<[f64; 3]> {
    let centre = centre(path);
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
            .plan(&now.joint_pos, &from, boxes, b, d, hand, dt)?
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

    /// How many targets have been sent.
    pub fn sent(&self) -> usize {
        self.k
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

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.01;

    fn hands(right: [f64; 3], left: [f64; 3]) -> HandValues {
        [right, left].into()
    }

    #[test]
    fn a_route_rises_inside_the_db_box_travels_lifted_and_marks_its_stroke() {
        // A right hand hanging beside the table, outside the DB box in y and below it.
        let from = hands([0.0, -0.52, 0.7], [0.0, 0.52, 0.7]);
        let d = Direction::ALL[0];
        let legs = Demonstrator::aimed_legs([0.4, -0.2, 0.985], d.unit());
        let route = hand_route(&from, 0, &legs, (0.1, HAND_PATH_SPEED), DT);
        let (push, checks) = (&route.push, route.checks);
        let t = &push.targets;
        // The other hand keeps its target all along.
        assert!(t.iter().all(|v| v[1] == from[1]));
        // Up where the hand is, its x and y clipped into the DB box, to the lifted height.
        let transit = legs[0].0[2] + 0.1;
        let top = t
            .iter()
            .position(|v| (v[0][2] - transit).abs() < 1e-12)
            .unwrap();
        assert_eq!([t[top][0][0], t[top][0][1]], [0.0, -0.5]);
        // Nothing above the lifted height; over to above the run-up point at that height.
        assert!(t.iter().all(|v| v[0][2] <= transit + 1e-12));
        assert!(
            t.iter()
                .any(|v| distance(v[0], [legs[0].0[0], legs[0].0[1], transit]) < 1e-12)
        );
        // The stroke: from the run-up point (after its hold) to the stroke's end.
        let (s0, s1) = push.stroke_steps;
        assert!(s0 < s1 && s1 < t.len());
        let hold = (RUN_UP_HOLD_S / DT).round() as usize;
        assert!(t[s0 - hold..s0].iter().all(|v| v[0] == legs[1].0));
        assert_eq!(t[s1 - 1][0], legs[2].0);
        assert_eq!(push.stroke_end, legs[2].0);
        assert_eq!(checks, [(s0 - 1, legs[1].0), (s1 - 1, legs[2].0)]);
        // The descent starts above the run-up point.
        let above = [legs[0].0[0], legs[0].0[1], legs[0].0[2]];
        assert_eq!(t[route.descent - 1][0], above);
        assert!(route.descent < s0 - hold);
        // The last target is above the stroke's end.
        assert_eq!(t.last().unwrap()[0], legs[3].0);
    }

    #[test]
    fn a_route_without_lift_from_above_goes_straight_to_the_approach_point() {
        let from = hands([0.3, -0.2, 1.3], [0.3, 0.2, 1.3]);
        let legs = Demonstrator::aimed_legs([0.4, -0.2, 0.985], Direction::ALL[2].unit());
        let push = hand_route(&from, 0, &legs, (0.0, HAND_PATH_SPEED), DT).push;
        let approach = push.targets.iter().position(|v| v[0] == legs[0].0).unwrap();
        // Straight: every target before it on the line from the start.
        for v in &push.targets[..approach] {
            let p = v[0];
            let (a, b) = (from[0], legs[0].0);
            let along: [f64; 3] = std::array::from_fn(|k| b[k] - a[k]);
            let off: [f64; 3] = std::array::from_fn(|k| p[k] - a[k]);
            let cross = [
                along[1] * off[2] - along[2] * off[1],
                along[2] * off[0] - along[0] * off[2],
                along[0] * off[1] - along[1] * off[0],
            ];
            assert!(cross.iter().all(|c| c.abs() < 1e-9), "{p:?}");
        }
    }

    #[test]
    fn a_turned_stroke_pushes_the_rest_of_its_length_along_the_new_aim_then_rises() {
        let d = Direction::ALL[0];
        let from = hands([0.40, 0.0, 0.985], [0.3, 0.3, 1.2]);
        let end = [0.50, 0.0, 0.985];
        let aim = -0.3;
        let t = turned_stroke(&from, Hand::Right, end, d, (0.0, aim), DT).unwrap();
        let u = aimed(d, aim);
        let stroke_end = [0.40 + 0.1 * u[0], 0.1 * u[1], 0.985];
        assert!(t.iter().any(|v| distance(v[0], stroke_end) < 1e-12));
        let last = t.last().unwrap()[0];
        assert!(
            distance(
                last,
                [stroke_end[0], stroke_end[1], 0.985 + APPROACH_HEIGHT]
            ) < 1e-12
        );
        assert!(t.iter().all(|v| v[1] == from[1]));
        // At the speed of the hand path: 10 cm, then 10 cm up.
        assert_eq!(t.len(), 2 * (0.1 / HAND_PATH_SPEED / DT).ceil() as usize);
        // Too little left: not turned.
        let near_end = hands([0.48, 0.0, 0.985], [0.3, 0.3, 1.2]);
        assert!(turned_stroke(&near_end, Hand::Right, end, d, (0.0, aim), DT).is_none());
        // A hand the targets do not have.
        let one: HandValues = [[0.4, 0.0, 0.985]].into();
        assert!(turned_stroke(&one, Hand::Left, end, d, (0.0, aim), DT).is_none());
    }
}
