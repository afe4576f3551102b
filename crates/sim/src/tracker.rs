//! The computed-torque tracking controller (DB's "force control based on desired trajectories").

use mujoco_rs::prelude::*;

use crate::layout::Layout;

/// Proportional gain of the servo, per unit inertia (1/s²). The mass matrix scales it, so every
/// joint gets the same error dynamics ë + K_D ė + K_P e = 0 with ω_n = 30 rad/s: errors settle in
/// about 0.15 s, well inside a 10 ms-control / 100 Hz-command scheme, and ω_n·dt = 0.06 keeps the
/// 2 ms physics step far from instability. Measured by `crates/sim/tests/tracking.rs`.
pub const KP: f64 = 900.0;

/// Derivative gain (1/s): 2 ζ ω_n with ζ = 1, critically damped (no overshoot into a box).
pub const KD: f64 = 60.0;

/// The commanded acceleration, as a position error under [`KP`] (rad or m), at which a joint's
/// dry friction (MuJoCo's `frictionloss`, from a URDF's `<dynamics friction>`) is compensated
/// by 76 % (tanh 1): a tenth of the 1e-2 rad a robot's rest posture must be held to
/// (`imitgym robot check`). Without it, a light wrist with 1 N m of friction stalls where the
/// inertia-scaled servo torque falls below it, 3.5e-2 rad away on published arms. Measured by
/// `crates/sim/tests/tracking.rs` (`dry_friction_is_compensated`). The DB humanoid has none.
pub const FRICTION_BAND: f64 = 1e-3;

/// A desired joint trajectory sample: position, velocity, acceleration of the 30 joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointReference<'a> {
    /// Desired angles (rad).
    pub q: &'a [f64],
    /// Desired velocities (rad/s); `None` means zero.
    pub qd: Option<&'a [f64]>,
    /// Desired accelerations (rad/s²); `None` means zero.
    pub qdd: Option<&'a [f64]>,
}

/// One joint the tracker drives: its `qpos` and `qvel` addresses and its torque limit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Servo {
    pub(crate) qpos: usize,
    pub(crate) dof: usize,
    pub(crate) torque_limit: f64,
}

/// τ = M(q)(q̈_d + K_P e + K_D ė) + c(q, q̇) − f_passive(q, q̇), clipped to the torque limits.
///
/// `M`, `c` (gravity, Coriolis) and the passive joint forces (damping) come from MuJoCo's own
/// model at the current state, so with no contact the error dynamics are exactly linear.
#[derive(Debug, Clone)]
pub struct TrajectoryTracker {
    kp: f64,
    kd: f64,
    accel: Vec<f64>,
    mass_times_accel: Vec<f64>,
}

impl TrajectoryTracker {
    /// A tracker for a model with `nv` degrees of freedom, with the default gains.
    pub fn new(nv: usize) -> Self {
        Self::with_gains(nv, KP, KD)
    }

    /// A tracker with other gains (1/s², 1/s).
    pub fn with_gains(nv: usize, kp: f64, kd: f64) -> Self {
        TrajectoryTracker {
            kp,
            kd,
            accel: vec![0.0; nv],
            mass_times_accel: vec![0.0; nv],
        }
    }

    /// The gains (K_P, K_D).
    pub fn gains(&self) -> (f64, f64) {
        (self.kp, self.kd)
    }

    /// Computes the joint torques for `reference` at the state in `data`, which must have been
    /// through `mj_step1` (or `mj_forward`) so that `qM`, `qfrc_bias` and `qfrc_passive` are
    /// current. The reference is trusted to have one finite entry per joint (checked by the caller).
    pub(crate) fn torques(
        &mut self,
        data: &MjData<std::sync::Arc<MjModel>>,
        layout: &Layout,
        reference: &JointReference<'_>,
        tau: &mut [f64],
    ) {
        let servos = layout.joints.iter().map(|j| Servo {
            qpos: j.qpos,
            dof: j.dof,
            torque_limit: j.torque_limit,
        });
        self.torques_of(data, servos, reference, tau);
    }

    /// [`TrajectoryTracker::torques`] for any set of servoed joints (`reference` and `tau` in
    /// the order of `servos`): the imitators from URDF have their own.
    pub(crate) fn torques_of(
        &mut self,
        data: &MjData<std::sync::Arc<MjModel>>,
        servos: impl Iterator<Item = Servo> + Clone,
        reference: &JointReference<'_>,
        tau: &mut [f64],
    ) {
        let qpos = data.qpos();
        let qvel = data.qvel();
        self.accel.iter_mut().for_each(|a| *a = 0.0);
        for (i, j) in servos.clone().enumerate() {
            let qd = reference.qd.map_or(0.0, |v| v[i]);
            let qdd = reference.qdd.map_or(0.0, |v| v[i]);
            let e = reference.q[i] - qpos[j.qpos];
            let ed = qd - qvel[j.dof];
            self.accel[j.dof] = qdd + self.kp * e + self.kd * ed;
        }
        // SAFETY: both buffers have nv entries; `data` belongs to `data.model()`, and qM is
        // current (the caller ran mj_step1). mj_mulM only reads d->qM and the model's sparsity.
        unsafe {
            mujoco_rs::mujoco_c::mj_mulM(
                data.model().ffi(),
                data.ffi(),
                self.mass_times_accel.as_mut_ptr(),
                self.accel.as_ptr(),
            );
        }
        let bias = data.qfrc_bias();
        let passive = data.qfrc_passive();
        let friction = data.model().dof_frictionloss();
        for (i, j) in servos.enumerate() {
            let mut t = self.mass_times_accel[j.dof] + bias[j.dof] - passive[j.dof];
            let f = friction[j.dof];
            if f > 0.0 {
                // Dry friction opposes the motion commanded: push through it, smoothly.
                t += f * (self.accel[j.dof] / (self.kp * FRICTION_BAND)).tanh();
            }
            tau[i] = t.clamp(-j.torque_limit, j.torque_limit);
        }
    }
}
