//! Checks for implementations of [`Kinematics`] and [`Task`], public so that `imitgym-sim`
//! can run them on its MuJoCo kinematics.

use crate::error::{IkError, check_param};
use crate::kinematics::{Kinematics, validate_q};
use crate::so3::log;
use crate::state::{Frames, State};
use crate::tasks::{Task, TaskTerms};

/// Largest absolute difference between the site Jacobians `kin` reports at `q` and central
/// finite differences with step `eps` (rad): `(p(q + ε e_j) − p(q − ε e_j)) / 2ε` for
/// `jac_pos`, `log(R(q + ε e_j) R(q − ε e_j)ᵀ) / 2ε` for `jac_rot` (world-frame angular).
/// The truncation error is O(ε²); `eps = 1e-6` gives agreement to about 1e-9 for a correct
/// Jacobian of a metre-sized robot.
///
/// # Errors
/// [`IkError`] for a malformed `q` or `eps`, or an error from `kin.frame`.
pub fn check_jacobian_fd<K: Kinematics + ?Sized>(
    kin: &mut K,
    q: &[f64],
    site: usize,
    eps: f64,
) -> Result<f64, IkError> {
    validate_q(kin.dof(), q)?;
    check_param("eps", eps, eps.is_finite() && eps > 0.0, "finite and > 0")?;
    let frame = kin.frame(q, site)?;
    frame.validate(q.len())?;
    let mut worst: f64 = 0.0;
    let mut qp = q.to_vec();
    let mut qm = q.to_vec();
    for j in 0..q.len() {
        qp[j] = q[j] + eps;
        qm[j] = q[j] - eps;
        let fp = kin.frame(&qp, site)?;
        let fm = kin.frame(&qm, site)?;
        qp[j] = q[j];
        qm[j] = q[j];
        let dp = (fp.position - fm.position) / (2.0 * eps);
        let dr = log(&(fp.rotation * fm.rotation.transpose())) / (2.0 * eps);
        worst = worst.max((dp - frame.jac_pos.column(j)).amax());
        worst = worst.max((dr - frame.jac_rot.column(j)).amax());
    }
    Ok(worst)
}

/// Largest absolute difference between a task's Jacobian at `q` and central finite
/// differences of its error with step `eps`.
///
/// # Errors
/// As for [`check_jacobian_fd`], plus the task's own validation.
pub fn check_task_jacobian_fd<K: Kinematics + ?Sized>(
    kin: &mut K,
    task: &dyn Task,
    q: &[f64],
    eps: f64,
) -> Result<f64, IkError> {
    let dof = kin.dof();
    validate_q(dof, q)?;
    check_param("eps", eps, eps.is_finite() && eps > 0.0, "finite and > 0")?;
    task.validate(dof)?;
    let lower = kin.lower_limits().to_vec();
    let upper = kin.upper_limits().to_vec();
    let mut frames = Frames::for_sites(task.site());
    let mut evaluate = |kin: &mut K, q: &[f64]| -> Result<TaskTerms, IkError> {
        frames.update(kin, q)?;
        let state = State {
            q,
            lower: &lower,
            upper: &upper,
            dt: 1.0,
            frames: &frames,
        };
        let mut terms = TaskTerms::new(task.dim(dof), dof);
        task.evaluate(&state, &mut terms);
        Ok(terms)
    };
    let at = evaluate(kin, q)?;
    let mut worst: f64 = 0.0;
    let mut qs = q.to_vec();
    for j in 0..dof {
        qs[j] = q[j] + eps;
        let plus = evaluate(kin, &qs)?;
        qs[j] = q[j] - eps;
        let minus = evaluate(kin, &qs)?;
        qs[j] = q[j];
        let fd = (plus.error - minus.error) / (2.0 * eps);
        worst = worst.max((fd - at.jacobian.column(j)).amax());
    }
    Ok(worst)
}
