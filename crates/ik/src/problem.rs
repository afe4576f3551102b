//! `IkProblem`: the tasks and limits of one IK problem, configured by value.

use nalgebra::{Rotation3, Vector3};

use crate::error::{IkError, check_finite, check_len};
use crate::kinematics::{Kinematics, validate_limits, validate_q};
use crate::limits::{JointPositionLimit, Limit, Shape, SiteHalfSpace, VelocityLimit};
use crate::state::{Frames, position_residual};
use crate::tasks::{DampingTask, OrientationTask, PositionTask, PostureTask, Task};

/// The tasks and limits of an IK problem. The solver built from it keeps this shape: the same
/// tasks and limits every tick, only targets and the configuration change.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IkProblem {
    /// One task per site to reach; [`QpIk::step`](crate::QpIk::step) takes their targets in
    /// this order.
    pub positions: Vec<PositionTask>,
    /// Optional orientation tasks (the plate's orientation).
    pub orientations: Vec<OrientationTask>,
    /// Pull toward the rest posture.
    pub posture: Option<PostureTask>,
    /// Constant penalty on the step.
    pub damping: Option<DampingTask>,
    /// Joint position limits (from the [`Kinematics`] limits).
    pub joint_limits: Option<JointPositionLimit>,
    /// Joint velocity limits over the step.
    pub velocity_limits: Option<VelocityLimit>,
    /// Half-spaces for sites (the table top).
    pub half_spaces: Vec<SiteHalfSpace>,
}

impl IkProblem {
    /// The tasks, in a fixed order.
    pub fn tasks(&self) -> impl Iterator<Item = &dyn Task> {
        let positions = self.positions.iter().map(|t| t as &dyn Task);
        let orientations = self.orientations.iter().map(|t| t as &dyn Task);
        let posture = self.posture.iter().map(|t| t as &dyn Task);
        let damping = self.damping.iter().map(|t| t as &dyn Task);
        positions.chain(orientations).chain(posture).chain(damping)
    }

    /// The limits, in a fixed order (the order of the QP's constraint rows).
    pub fn limits(&self) -> impl Iterator<Item = &dyn Limit> {
        let position = self.joint_limits.iter().map(|l| l as &dyn Limit);
        let velocity = self.velocity_limits.iter().map(|l| l as &dyn Limit);
        let half = self.half_spaces.iter().map(|l| l as &dyn Limit);
        position.chain(velocity).chain(half)
    }

    /// Every site a task or limit reads.
    pub(crate) fn sites(&self) -> impl Iterator<Item = usize> + '_ {
        self.tasks()
            .filter_map(|t| t.site())
            .chain(self.limits().filter_map(|l| l.site()))
    }

    /// Validates the problem against `kin`: joint limits, every task and limit, and every site
    /// (by computing its frame at a probe configuration).
    pub(crate) fn validate<K: Kinematics + ?Sized>(&self, kin: &mut K) -> Result<(), IkError> {
        validate_limits(kin)?;
        if self.positions.is_empty() {
            return Err(IkError::NoPositionTask);
        }
        let dof = kin.dof();
        for task in self.tasks() {
            task.validate(dof)?;
        }
        let shape = Shape {
            dof,
            lower: kin.lower_limits(),
            upper: kin.upper_limits(),
        };
        for limit in self.limits() {
            limit.validate(&shape)?;
        }
        let probe = probe_configuration(kin.lower_limits(), kin.upper_limits());
        let mut frames = Frames::for_sites(self.sites());
        frames.update(kin, &probe)
    }

    /// Writes this tick's position targets into the position tasks.
    pub(crate) fn set_targets(&mut self, targets: &[Vector3<f64>]) -> Result<(), IkError> {
        check_len("targets", self.positions.len(), targets.len())?;
        for (i, t) in targets.iter().enumerate() {
            if let Some(k) = t.iter().position(|v| !v.is_finite()) {
                return Err(IkError::NonFinite {
                    what: "target",
                    index: 3 * i + k,
                    value: t[k],
                });
            }
        }
        for (task, t) in self.positions.iter_mut().zip(targets) {
            task.target = *t;
        }
        Ok(())
    }

    /// Sets the target of orientation task `index`.
    pub(crate) fn set_orientation_target(
        &mut self,
        index: usize,
        target: Rotation3<f64>,
    ) -> Result<(), IkError> {
        check_finite("orientation target", target.matrix().as_slice())?;
        let n = self.orientations.len();
        let task = self
            .orientations
            .get_mut(index)
            .ok_or(IkError::DimensionMismatch {
                what: "orientation task index (must be below the number of tasks)",
                expected: n,
                found: index,
            })?;
        task.target = target;
        Ok(())
    }

    /// Validates `q`, `targets` and `dt`, stores the targets and computes the frames at `q`.
    /// Returns the position residual (m) at `q`.
    pub(crate) fn prepare<K: Kinematics + ?Sized>(
        &mut self,
        kin: &mut K,
        dof: usize,
        q: &[f64],
        targets: &[Vector3<f64>],
        dt: f64,
        frames: &mut Frames,
    ) -> Result<f64, IkError> {
        check_len("kinematics dof", dof, kin.dof())?;
        validate_q(dof, q)?;
        crate::error::check_param("dt", dt, dt.is_finite() && dt > 0.0, "finite and > 0")?;
        self.set_targets(targets)?;
        frames.update(kin, q)?;
        Ok(position_residual(
            frames,
            self.positions.iter().map(|t| (t.site, &t.target)),
        ))
    }
}

/// A configuration inside the limits: the middle of each finite range, the finite bound of a
/// half-open one, 0 for an unlimited joint.
pub(crate) fn probe_configuration(lower: &[f64], upper: &[f64]) -> Vec<f64> {
    lower
        .iter()
        .zip(upper)
        .map(|(&lo, &hi)| match (lo.is_finite(), hi.is_finite()) {
            (true, true) => 0.5 * (lo + hi),
            (true, false) => lo,
            (false, true) => hi,
            (false, false) => 0.0,
        })
        .collect()
}
