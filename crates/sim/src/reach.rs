//! The `reach` motion primitive: a hand through a list of Cartesian points, by IK, timed with a
//! minimum-jerk profile, tracked by the controller (the paper's "reaching each of the target
//! points in sequence by inverse kinematics", Section 4.2.1).

use imitgym_ik::{
    DampingTask, IkError, IkProblem, IkSolution, IkStatus, JointPositionLimit, PositionTask,
    PostureTask, PseudoInverseIk, PseudoInverseOptions, QpIk, QpIkOptions, SiteHalfSpace,
    VelocityLimit,
};
use nalgebra::Vector3;

use crate::kinematics::MjKinematics;
use crate::layout::{Hand, N_JOINTS};
use crate::scene::REST_POSTURE;
use crate::tracker::JointReference;
use crate::{Command, Scene, SimError, Simulation, StepOutcome};

/// IK knots per straight-line segment. Eight knots every 10 cm keep the hand within about a
/// millimetre of the straight line between them (measured by `tests/reach.rs`).
pub const KNOTS_PER_SEGMENT: usize = 8;
/// IK tolerance for each knot (m).
pub const KNOT_TOLERANCE: f64 = 5e-4;
/// IK iteration budget per knot (each knot starts from the previous one, so few are needed).
pub const KNOT_MAX_ITERATIONS: usize = 400;
/// Joint speed limit inside the IK iterations (rad/s over its 10 ms tick): it bounds each
/// iteration's step, not the robot's motion, which the timing sets.
pub const IK_MAX_JOINT_VELOCITY: f64 = 5.0;

/// A failure to plan a reach.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReachError {
    /// Malformed input or a model problem.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The IK rejected its input.
    #[error("IK: {0}")]
    Ik(#[from] IkError),
    /// A target point cannot be reached (closer than `residual` m is impossible from here).
    #[error("target {index} {target:?} is out of reach: IK ended {status:?} {residual:.4} m away")]
    Unreachable {
        /// Which target.
        index: usize,
        /// Its position.
        target: [f64; 3],
        /// How the IK ended.
        status: IkStatus,
        /// Remaining distance (m).
        residual: f64,
    },
}

/// A joint trajectory: knots at given times, interpolated by cubic Hermite splines (velocity
/// continuous; zero velocity at the first and last knot of every segment).
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    times: Vec<f64>,
    knots: Vec<[f64; N_JOINTS]>,
    tangents: Vec<[f64; N_JOINTS]>,
}

impl JointTrajectory {
    /// A trajectory through `knots` at strictly increasing `times` (starting at 0), with
    /// Catmull-Rom velocities inside and zero velocity at the knots flagged in `stops` (and at
    /// both ends).
    pub fn from_knots(
        times: Vec<f64>,
        knots: Vec<[f64; N_JOINTS]>,
        stops: &[bool],
    ) -> Result<Self, SimError> {
        if times.is_empty() || times.len() != knots.len() || stops.len() != knots.len() {
            return Err(SimError::Length {
                what: "trajectory knots/times/stops",
                expected: times.len().max(1),
                got: knots.len(),
            });
        }
        crate::error::check_finite("trajectory times", &times)?;
        if times[0] != 0.0 || times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(SimError::OutOfRange {
                what: "trajectory times",
                value: format!("{:?}..", &times[..times.len().min(3)]),
                allowed: "strictly increasing from 0".into(),
            });
        }
        for k in &knots {
            crate::error::check_finite("trajectory knot", k)?;
        }
        let n = knots.len();
        let tangents = (0..n)
            .map(|k| {
                if stops[k] || k == 0 || k + 1 == n {
                    [0.0; N_JOINTS]
                } else {
                    let dt = times[k + 1] - times[k - 1];
                    std::array::from_fn(|i| (knots[k + 1][i] - knots[k - 1][i]) / dt)
                }
            })
            .collect();
        Ok(JointTrajectory {
            times,
            knots,
            tangents,
        })
    }

    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The knots (joint configurations) and their times.
    pub fn knots(&self) -> (&[f64], &[[f64; N_JOINTS]]) {
        (&self.times, &self.knots)
    }

    /// Appends to `out` the bits of every number that defines the trajectory (its times, knots
    /// and tangents): equal bits, the same postures at every time. A memo's key.
    pub fn append_bits(&self, out: &mut Vec<u64>) {
        out.push(self.times.len() as u64);
        out.extend(self.times.iter().map(|t| t.to_bits()));
        for q in self.knots.iter().chain(&self.tangents) {
            out.extend(q.iter().map(|v| v.to_bits()));
        }
    }

    /// Position, velocity and acceleration at time `t` (clamped to the trajectory; a NaN
    /// time is its start).
    pub fn sample(&self, t: f64) -> ([f64; N_JOINTS], [f64; N_JOINTS], [f64; N_JOINTS]) {
        let n = self.times.len();
        if n == 1 || t <= self.times[0] || t.is_nan() {
            return (self.knots[0], [0.0; N_JOINTS], [0.0; N_JOINTS]);
        }
        if t >= self.times[n - 1] {
            return (self.knots[n - 1], [0.0; N_JOINTS], [0.0; N_JOINTS]);
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let h = self.times[k + 1] - self.times[k];
        let s = (t - self.times[k]) / h;
        let (s2, s3) = (s * s, s * s * s);
        let (h00, h10, h01, h11) = (
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        );
        let (d00, d10, d01, d11) = (
            6.0 * s2 - 6.0 * s,
            3.0 * s2 - 4.0 * s + 1.0,
            -6.0 * s2 + 6.0 * s,
            3.0 * s2 - 2.0 * s,
        );
        let (a00, a10, a01, a11) = (
            12.0 * s - 6.0,
            6.0 * s - 4.0,
            -12.0 * s + 6.0,
            6.0 * s - 2.0,
        );
        let (p0, p1, m0, m1) = (
            &self.knots[k],
            &self.knots[k + 1],
            &self.tangents[k],
            &self.tangents[k + 1],
        );
        let mut q = [0.0; N_JOINTS];
        let mut qd = [0.0; N_JOINTS];
        let mut qdd = [0.0; N_JOINTS];
        for i in 0..N_JOINTS {
            q[i] = h00 * p0[i] + h10 * h * m0[i] + h01 * p1[i] + h11 * h * m1[i];
            qd[i] = (d00 * p0[i] + d10 * h * m0[i] + d01 * p1[i] + d11 * h * m1[i]) / h;
            qdd[i] = (a00 * p0[i] + a10 * h * m0[i] + a01 * p1[i] + a11 * h * m1[i]) / (h * h);
        }
        (q, qd, qdd)
    }

    /// Tracks the trajectory from the simulation's current time, then holds the last knot for
    /// `settle` seconds. Stops early if the physics diverges.
    ///
    /// # Errors
    /// [`SimError::NonFinite`] for a `settle` that is not finite (an infinite one stepped for
    /// ever); as [`Simulation::step`].
    pub fn follow(&self, sim: &mut Simulation, settle: f64) -> Result<StepOutcome, SimError> {
        crate::error::check_finite("settle", &[settle])?;
        let dt = sim.control_dt();
        let steps = ((self.duration() + settle.max(0.0)) / dt).ceil() as usize;
        for k in 0..steps {
            let (q, qd, qdd) = self.sample(k as f64 * dt);
            let out = sim.step(Command::Track(JointReference {
                q: &q,
                qd: Some(&qd),
                qdd: Some(&qdd),
            }))?;
            if out.diverged.is_some() {
                return Ok(out);
            }
        }
        Ok(StepOutcome::default())
    }
}

/// The minimum-jerk profile s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (Flash & Hogan), τ ∈ [0, 1].
pub fn minimum_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// Which differential IK a [`ReachPlanner`] solves its knots with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum IkMethod {
    /// The QP (Clarabel) with hard joint, velocity and table limits: the default.
    #[default]
    Qp,
    /// The paper's damped pseudo-inverse with null-space pull to the rest posture (its
    /// footnote 1, [`imitgym_ik::PseudoInverseIk`]): no limits at all, so a plan may leave the
    /// joint ranges ([`ReachPlanner::max_limit_violation`] says by how much).
    PseudoInverse,
}

impl IkMethod {
    /// `qp` or `pseudo-inverse`.
    pub fn name(self) -> &'static str {
        match self {
            IkMethod::Qp => "qp",
            IkMethod::PseudoInverse => "pseudo-inverse",
        }
    }
}

enum Solver {
    Qp(Box<QpIk>),
    PseudoInverse(Box<PseudoInverseIk>),
}

/// Plans reaches for one hand with the QP IK (Clarabel, or the paper's pseudo-inverse:
/// [`IkMethod`]) on that arm and, optionally, the trunk.
pub struct ReachPlanner {
    kin: MjKinematics,
    ik: Solver,
    hand: Hand,
    max_limit_violation: f64,
}

impl std::fmt::Debug for ReachPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReachPlanner")
            .field("hand", &self.hand)
            .field("joints", &self.kin.joint_names())
            .field("ik", &self.method())
            .finish()
    }
}

impl ReachPlanner {
    /// A planner for `hand`: 7 arm joints, or 10 with the trunk. The IK keeps the hand at
    /// least [`imitgym_ik::limits::TABLE_MARGIN`] above the table top, pulls toward
    /// [`REST_POSTURE`] in the null space, and respects the joint limits.
    pub fn new(scene: &Scene, hand: Hand, with_trunk: bool) -> Result<Self, ReachError> {
        Self::with_method(scene, hand, with_trunk, IkMethod::Qp)
    }

    /// A planner for `hand` whose knots are solved by `method`: the problem of
    /// [`ReachPlanner::new`] for the QP; its position and posture tasks alone for the
    /// pseudo-inverse, which has no limits.
    pub fn with_method(
        scene: &Scene,
        hand: Hand,
        with_trunk: bool,
        method: IkMethod,
    ) -> Result<Self, ReachError> {
        let mut kin = if with_trunk {
            MjKinematics::arm_and_trunk(scene, hand)?
        } else {
            MjKinematics::arm(scene, hand)?
        };
        let rest = kin.chain_q(&REST_POSTURE);
        let dof = rest.len();
        let problem = IkProblem {
            positions: vec![PositionTask::new(0)],
            orientations: Vec::new(),
            posture: Some(PostureTask::new(rest)),
            damping: Some(DampingTask::default()),
            joint_limits: Some(JointPositionLimit::default()),
            velocity_limits: Some(VelocityLimit::uniform(dof, IK_MAX_JOINT_VELOCITY)),
            half_spaces: vec![SiteHalfSpace::above(0, scene.layout().table_height)],
        };
        let ik = match method {
            IkMethod::Qp => Solver::Qp(Box::new(QpIk::new(
                &mut kin,
                problem,
                QpIkOptions::default(),
            )?)),
            IkMethod::PseudoInverse => Solver::PseudoInverse(Box::new(PseudoInverseIk::new(
                &mut kin,
                &problem,
                PseudoInverseOptions::default(),
            )?)),
        };
        Ok(ReachPlanner {
            kin,
            ik,
            hand,
            max_limit_violation: 0.0,
        })
    }

    /// The IK method of this planner.
    pub fn method(&self) -> IkMethod {
        match self.ik {
            Solver::Qp(_) => IkMethod::Qp,
            Solver::PseudoInverse(_) => IkMethod::PseudoInverse,
        }
    }

    /// The largest joint-limit violation (rad) of any configuration the IK visited while
    /// planning since the last [`ReachPlanner::reset`]: 0 for the QP, which keeps the limits.
    pub fn max_limit_violation(&self) -> f64 {
        self.max_limit_violation
    }

    /// The hand this planner moves.
    pub fn hand(&self) -> Hand {
        self.hand
    }

    /// The IK solver, for other uses of the same problem.
    pub fn kinematics_mut(&mut self) -> &mut MjKinematics {
        &mut self.kin
    }

    /// Plans a trajectory from `q_start` (30 angles) through `targets` in order: each leg is a
    /// straight line of the hand, followed with a minimum-jerk profile over `segment_time`
    /// seconds, at rest at every target. Joints outside the chain keep their `q_start` values.
    pub fn plan(
        &mut self,
        q_start: &[f64; N_JOINTS],
        targets: &[[f64; 3]],
        segment_time: f64,
    ) -> Result<JointTrajectory, ReachError> {
        let legs: Vec<([f64; 3], f64)> = targets.iter().map(|t| (*t, segment_time)).collect();
        self.plan_legs(q_start, &legs)
    }

    /// Makes the planner's next plans independent of the ones before
    /// ([`imitgym_ik::QpIk::reset_solver`]) and clears [`ReachPlanner::max_limit_violation`].
    pub fn reset(&mut self) {
        self.reset_solver();
        self.max_limit_violation = 0.0;
    }

    /// Makes the next plan independent of the ones before ([`imitgym_ik::QpIk::reset_solver`]),
    /// keeping [`ReachPlanner::max_limit_violation`]: a plan made right after this is a pure
    /// function of its start and legs, so it can be remembered and reused.
    pub fn reset_solver(&mut self) {
        if let Solver::Qp(ik) = &mut self.ik {
            ik.reset_solver();
        }
    }

    fn solve_knot(&mut self, target: Vector3<f64>, q: &[f64]) -> Result<IkSolution, IkError> {
        let sol = match &mut self.ik {
            Solver::Qp(ik) => ik.solve_to(
                &mut self.kin,
                &[target],
                q,
                KNOT_TOLERANCE,
                KNOT_MAX_ITERATIONS,
            ),
            Solver::PseudoInverse(ik) => ik.solve_to(
                &mut self.kin,
                &[target],
                q,
                KNOT_TOLERANCE,
                KNOT_MAX_ITERATIONS,
            ),
        }?;
        self.max_limit_violation = self.max_limit_violation.max(sol.max_limit_violation);
        Ok(sol)
    }

    /// Like [`ReachPlanner::plan`], with a duration (s) for each leg: `(target, duration)`.
    pub fn plan_legs(
        &mut self,
        q_start: &[f64; N_JOINTS],
        legs: &[([f64; 3], f64)],
    ) -> Result<JointTrajectory, ReachError> {
        crate::error::check_finite("q_start", q_start)?;
        for (t, segment_time) in legs {
            crate::error::check_finite("target", t)?;
            if !(segment_time.is_finite() && *segment_time > 0.0) {
                return Err(SimError::OutOfRange {
                    what: "segment_time",
                    value: segment_time.to_string(),
                    allowed: "finite and > 0 s".into(),
                }
                .into());
            }
        }
        self.kin.set_base_configuration(q_start)?;
        let mut q = self.kin.chain_q(q_start);
        let mut from = imitgym_ik::Kinematics::frame(&mut self.kin, &q, 0)?.position;
        let mut times = vec![0.0];
        let mut knots = vec![*q_start];
        let mut ends = vec![true];
        for (index, (target, segment_time)) in legs.iter().enumerate() {
            let segment_time = *segment_time;
            let to = Vector3::from(*target);
            let t0 = *times.last().expect("starts with one knot");
            for k in 1..=KNOTS_PER_SEGMENT {
                let tau = k as f64 / KNOTS_PER_SEGMENT as f64;
                let p = from + (to - from) * minimum_jerk(tau);
                let sol = self.solve_knot(p, &q)?;
                if sol.status != IkStatus::Converged
                    && (k == KNOTS_PER_SEGMENT || sol.residual > 0.01)
                {
                    return Err(ReachError::Unreachable {
                        index,
                        target: *target,
                        status: sol.status,
                        residual: sol.residual,
                    });
                }
                q = sol.q;
                let mut q30 = *q_start;
                self.kin.write_chain_q(&q, &mut q30);
                times.push(t0 + tau * segment_time);
                knots.push(q30);
                ends.push(k == KNOTS_PER_SEGMENT);
            }
            from = to;
        }
        // Catmull-Rom tangents inside each segment, zero where the hand stops.
        Ok(JointTrajectory::from_knots(times, knots, &ends)?)
    }
}
