//! The `Kinematics` trait: what the IK solvers need to know about a robot.
//!
//! `imitgym-sim` implements it for a chain of chosen joints of a MuJoCo model; this crate's
//! [`SerialChain`](crate::SerialChain) implements it analytically for tests and benchmarks.

use nalgebra::{Matrix3, Matrix3xX, Vector3};

use crate::error::{IkError, check_finite, check_len};

/// Position, orientation and Jacobians of one site at one configuration, all in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteFrame {
    /// Site position (m).
    pub position: Vector3<f64>,
    /// Site orientation: columns are the site's axes in world coordinates.
    pub rotation: Matrix3<f64>,
    /// Translational Jacobian, 3 × dof: `ṗ = jac_pos · q̇` (m/rad).
    pub jac_pos: Matrix3xX<f64>,
    /// Rotational Jacobian, 3 × dof: world-frame angular velocity `ω = jac_rot · q̇`.
    pub jac_rot: Matrix3xX<f64>,
}

impl SiteFrame {
    /// A frame of zeros (identity rotation) with Jacobians of `dof` columns: storage for
    /// [`Kinematics::frames_into`].
    pub fn zeros(dof: usize) -> Self {
        Self {
            position: Vector3::zeros(),
            rotation: Matrix3::identity(),
            jac_pos: Matrix3xX::zeros(dof),
            jac_rot: Matrix3xX::zeros(dof),
        }
    }

    /// Checks that both Jacobians have `dof` columns and that every entry is finite.
    pub(crate) fn validate(&self, dof: usize) -> Result<(), IkError> {
        check_len("site frame jac_pos columns", dof, self.jac_pos.ncols())?;
        check_len("site frame jac_rot columns", dof, self.jac_rot.ncols())?;
        check_finite("site frame position", self.position.as_slice())?;
        check_finite("site frame rotation", self.rotation.as_slice())?;
        check_finite("site frame jac_pos", self.jac_pos.as_slice())?;
        check_finite("site frame jac_rot", self.jac_rot.as_slice())
    }
}

/// A robot (or a chosen chain of its joints) seen by the IK solvers: joint limits and, for a
/// configuration `q`, the frame and Jacobians of a site.
///
/// `frame` takes `&mut self` because the MuJoCo implementation writes `q` into a scratch
/// `MjData` before running forward kinematics.
pub trait Kinematics {
    /// Number of joints in the chain (the length of `q`).
    fn dof(&self) -> usize;

    /// Lower joint limits (rad), `dof` entries; `-inf` for an unlimited joint.
    fn lower_limits(&self) -> &[f64];

    /// Upper joint limits (rad), `dof` entries; `+inf` for an unlimited joint.
    fn upper_limits(&self) -> &[f64];

    /// Frame and world-frame Jacobians of `site` at configuration `q`.
    ///
    /// # Errors
    /// [`IkError::DimensionMismatch`] if `q.len() != dof()`, [`IkError::NonFinite`] for a NaN
    /// in `q`, [`IkError::UnknownSite`] for a site the model does not have.
    fn frame(&mut self, q: &[f64], site: usize) -> Result<SiteFrame, IkError>;

    /// The frames of several sites at one configuration, written into `out` (one per site, in
    /// order; `out.len() == sites.len()`). The IK asks for every site of a tick this way. The
    /// default calls [`Kinematics::frame`] per site; an implementation whose forward
    /// kinematics covers the whole robot at once (MuJoCo's) overrides it to run them once for
    /// all the sites and to write into `out`'s storage instead of allocating.
    ///
    /// # Errors
    /// As [`Kinematics::frame`], and [`IkError::DimensionMismatch`] when `out` and `sites`
    /// differ in length.
    fn frames_into(
        &mut self,
        q: &[f64],
        sites: &[usize],
        out: &mut [SiteFrame],
    ) -> Result<(), IkError> {
        check_len("frames", sites.len(), out.len())?;
        for (frame, &site) in out.iter_mut().zip(sites) {
            *frame = self.frame(q, site)?;
        }
        Ok(())
    }

    /// Index of the site called `name`, if the implementation knows names.
    fn site_index(&self, name: &str) -> Option<usize> {
        let _ = name;
        None
    }
}

/// Checks a kinematics' joint limits: `dof` entries each, no NaN, `lower <= upper`.
pub(crate) fn validate_limits<K: Kinematics + ?Sized>(kin: &K) -> Result<(), IkError> {
    let (lower, upper) = (kin.lower_limits(), kin.upper_limits());
    check_len("lower limits", kin.dof(), lower.len())?;
    check_len("upper limits", kin.dof(), upper.len())?;
    for (joint, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
        if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(IkError::InvalidLimits {
                joint,
                lower: lo,
                upper: hi,
            });
        }
    }
    Ok(())
}

/// Checks a configuration: `dof` entries, all finite.
pub(crate) fn validate_q(dof: usize, q: &[f64]) -> Result<(), IkError> {
    check_len("q", dof, q.len())?;
    check_finite("q", q)
}
