//! What the conversion changed, reported to the user (never silently).

use std::fmt;
use std::path::PathBuf;

/// A change the conversion made to fit the URDF into the imitgym scene.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// A mesh MuJoCo cannot load (COLLADA `.dae`, ...) was replaced.
    MeshReplaced {
        /// The link.
        link: String,
        /// The file.
        file: PathBuf,
        /// `visual` or `collision`.
        role: &'static str,
        /// What stands in for it: `the link's collision geometry`, `the inertia-equivalent
        /// box`, or `nothing` when the link has neither.
        by: &'static str,
    },
    /// A floating or planar joint was fixed at its origin (the imitator is mounted).
    JointFixed {
        /// The joint.
        joint: String,
        /// `floating` or `planar`.
        kind: &'static str,
    },
    /// A moving body with no mass got [`crate::DEFAULT_MASS`].
    DefaultInertial {
        /// The link.
        link: String,
    },
    /// An actuated joint without a positive `effort` got [`crate::DEFAULT_EFFORT`].
    DefaultEffort {
        /// The joint.
        joint: String,
    },
    /// A body's inertia was not physical (a moment not positive, or the triangle inequality
    /// broken) and was repaired ([`crate::InertiaRepair`]).
    InertiaRepaired {
        /// The body (named by its first link).
        link: String,
        /// Its principal moments as given (kg m²).
        moments: [f64; 3],
    },
    /// An element was left out of the conversion.
    Ignored {
        /// The element and where it is.
        element: String,
        /// Why.
        reason: &'static str,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::MeshReplaced {
                link,
                file,
                role,
                by,
            } => write!(
                f,
                "link \"{link}\": {role} mesh {} cannot be loaded by MuJoCo; replaced by {by}",
                file.display()
            ),
            Warning::JointFixed { joint, kind } => write!(
                f,
                "joint \"{joint}\": {kind} joint fixed at its origin (the imitator is mounted)"
            ),
            Warning::DefaultInertial { link } => write!(
                f,
                "link \"{link}\": moves but has no mass; given {} kg",
                crate::DEFAULT_MASS
            ),
            Warning::InertiaRepaired { link, moments } => write!(
                f,
                "link \"{link}\": its body's principal moments {moments:?} kg m² are not \
                 physical; each second moment raised to at least mass · ({} m)²",
                crate::MIN_SPREAD
            ),
            Warning::Ignored { element, reason } => write!(f, "{element}: ignored: {reason}"),
            Warning::DefaultEffort { joint } => write!(
                f,
                "joint \"{joint}\": no positive <limit effort>; its motor gets ±{}",
                crate::DEFAULT_EFFORT
            ),
        }
    }
}
