//! The SO(3) logarithm and the inverse of its left Jacobian, accurate for small angles.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// Rotation vector `φ` (axis · angle, rad) with `exp([φ]×) = r`.
///
/// The angle comes from `atan2(|vee(R − Rᵀ)|/2, (tr R − 1)/2)`, which keeps full relative
/// precision for small rotations (an `acos` of the trace loses about half the digits there:
/// at 2e-6 rad it is off by 3e-5 relative). Within 1e-6 rad of π, where the antisymmetric
/// part vanishes, nalgebra's eigen-axis method is used instead.
pub(crate) fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    let w = 0.5
        * Vector3::new(
            r[(2, 1)] - r[(1, 2)],
            r[(0, 2)] - r[(2, 0)],
            r[(1, 0)] - r[(0, 1)],
        );
    let sin = w.norm();
    let cos = 0.5 * (r.trace() - 1.0);
    let angle = sin.atan2(cos);
    if angle > std::f64::consts::PI - 1e-6 {
        Rotation3::from_matrix_unchecked(*r).scaled_axis()
    } else if sin < 1e-300 {
        w
    } else {
        w * (angle / sin)
    }
}

/// Angle (rad) above which the Jacobian's coefficient uses its half-angle form: within 1e-3
/// rad of π, `(1 + cos θ)/sin θ` loses digits to cancellation (both vanish at π). Below it the
/// first form is kept, so the solver's steps are bit-identical to the ones recorded in the
/// golden digests. `left_jacobian_inverse_inverts_left_jacobian` measures both forms and π
/// itself; `jacobian_fd::task_jacobians_equal_finite_differences` measures the first only (it
/// leaves out angles within 1e-3 rad of π, where finite differences cannot).
const HALF_ANGLE_FORM_ABOVE: f64 = std::f64::consts::PI - 1e-3;

/// Inverse of the left Jacobian of SO(3) at the rotation vector `phi`: the map from the
/// world-frame angular velocity to `d/dt log(R R_targetᵀ)`.
pub(crate) fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta = phi.norm();
    let k = phi.cross_matrix();
    // Coefficient of [φ]×²: 1/θ² − (1 + cos θ)/(2 θ sin θ), which tends to 1/12 at 0 and to
    // 1/π² at π (the angles `log` returns). Near π that form is 0/0, so there it is computed
    // as 1/θ² − cot(θ/2)/(2 θ), the same function by the half-angle identity.
    let coeff = if theta < 1e-4 {
        1.0 / 12.0 + theta * theta / 720.0
    } else if theta < HALF_ANGLE_FORM_ABOVE {
        1.0 / (theta * theta) - (1.0 + theta.cos()) / (2.0 * theta * theta.sin())
    } else {
        let half = 0.5 * theta;
        1.0 / (theta * theta) - half.cos() / (2.0 * theta * half.sin())
    };
    Matrix3::identity() - 0.5 * k + coeff * k * k
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn log_inverts_exp_from_tiny_to_near_pi() {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        for angle in [
            0.0,
            2e-9,
            2e-6,
            1e-3,
            0.7,
            2.0,
            3.1,
            std::f64::consts::PI - 1e-7,
        ] {
            let phi = axis * angle;
            let r = Rotation3::from_scaled_axis(phi);
            let back = log(r.matrix());
            // Near π the axis is only as good as the (vanishing) antisymmetric part allows.
            let tol = if angle > 3.0 { 1e-6 } else { 1e-9 };
            assert_relative_eq!(back, phi, epsilon = 1e-15, max_relative = tol);
        }
    }

    /// `J_l⁻¹(φ) · J_l(φ) = I`, with the closed-form left Jacobian, from 0 to π: both sides of
    /// `HALF_ANGLE_FORM_ABOVE` and π itself (θ was once capped at π − 1e-3, which left an
    /// error of 1e-4 in the orientation task's Jacobian there).
    #[test]
    fn left_jacobian_inverse_inverts_left_jacobian() {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        let pi = std::f64::consts::PI;
        for phi in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1e-6, -2e-6, 0.5e-6),
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(1.5, 1.0, -0.5),
            axis * (HALF_ANGLE_FORM_ABOVE - 1e-9),
            axis * (HALF_ANGLE_FORM_ABOVE + 1e-9),
            axis * (pi - 2e-4),
            axis * (pi - 1e-7),
            axis * pi,
        ] {
            let theta: f64 = phi.norm();
            let k = phi.cross_matrix();
            let jl = if theta < 1e-8 {
                Matrix3::identity() + 0.5 * k
            } else {
                Matrix3::identity()
                    + (1.0 - theta.cos()) / (theta * theta) * k
                    + (theta - theta.sin()) / (theta * theta * theta) * k * k
            };
            assert_relative_eq!(
                left_jacobian_inverse(&phi) * jl,
                Matrix3::identity(),
                epsilon = 1e-9
            );
        }
    }
}
