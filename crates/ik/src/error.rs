//! The crate's one error type: malformed input, reported at construction or at the call that
//! received it. Numerical outcomes (infeasible QP, iteration limit) are statuses, not errors.

use thiserror::Error;

/// Malformed input to the IK crate: wrong dimensions, non-finite numbers, inconsistent limits,
/// out-of-range parameters or an unknown site.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum IkError {
    /// A vector or matrix has the wrong length.
    #[error("{what}: expected length {expected}, found {found}")]
    DimensionMismatch {
        /// What was measured (e.g. `"q"`, `"targets"`, `"posture rest"`).
        what: &'static str,
        /// The length the problem shape requires.
        expected: usize,
        /// The length that was passed.
        found: usize,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// What holds the value (e.g. `"q"`, `"target"`, `"site frame"`).
        what: &'static str,
        /// Flat index of the offending entry.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A joint's lower limit is above its upper limit, or a limit is NaN.
    #[error("joint {joint}: lower limit {lower} is not <= upper limit {upper}")]
    InvalidLimits {
        /// Joint index.
        joint: usize,
        /// Lower limit (rad).
        lower: f64,
        /// Upper limit (rad).
        upper: f64,
    },
    /// A scalar parameter is outside its allowed range.
    #[error("{name} = {value} is out of range: {expected}")]
    InvalidParameter {
        /// Parameter name (e.g. `"JointPositionLimit::gain"`).
        name: &'static str,
        /// The offending value.
        value: f64,
        /// The allowed range, in words.
        expected: &'static str,
    },
    /// A site index the kinematics does not have.
    #[error("unknown site {site} (the kinematics has {n_sites} sites)")]
    UnknownSite {
        /// The requested site index.
        site: usize,
        /// How many sites exist.
        n_sites: usize,
    },
    /// A site refers to a joint the chain does not have.
    #[error("unknown joint {joint} (the chain has {n_joints} joints)")]
    UnknownJoint {
        /// The requested joint index.
        joint: usize,
        /// How many joints exist.
        n_joints: usize,
    },
    /// A chain's joint refers to a parent that does not come before it.
    #[error("joint {joint}: parent {parent} must be an earlier joint")]
    InvalidParent {
        /// The joint.
        joint: usize,
        /// Its declared parent.
        parent: usize,
    },
    /// The problem has no position task, so there is nothing to reach.
    #[error("the IK problem has no position task")]
    NoPositionTask,
    /// Clarabel rejected the problem data at set-up (a bug in this crate if it ever happens:
    /// the data is validated before it is passed on).
    #[error("Clarabel set-up failed: {message}")]
    Solver {
        /// Clarabel's message.
        message: String,
    },
}

/// Checks that every entry of `values` is finite.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), IkError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(IkError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Checks that a slice has the expected length.
pub(crate) fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), IkError> {
    if expected == found {
        Ok(())
    } else {
        Err(IkError::DimensionMismatch {
            what,
            expected,
            found,
        })
    }
}

/// Checks that a scalar lies in a range given as a predicate.
pub(crate) fn check_param(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), IkError> {
    if ok && !value.is_nan() {
        Ok(())
    } else {
        Err(IkError::InvalidParameter {
            name,
            value,
            expected,
        })
    }
}
