//! The imitator's hands: a tip link (with an offset) and the joints the IK moves to place it.

use crate::{RobotError, RobotModel};

/// The site names of the hands in the generated MJCF, in order: the first hand plays DB's
/// right hand, the second its left (the paper's a(1), a(2)), so that scoring, which reads
/// the sites `r_hand` and `l_hand`, is unchanged.
pub const HAND_SITES: [&str; 2] = ["r_hand", "l_hand"];

/// The shoulder sites (where each hand's chain starts), as the observed view reports them.
pub const SHOULDER_SITES: [&str; 2] = ["r_shoulder", "l_shoulder"];

/// What the user says about one hand.
#[derive(Debug, Clone, PartialEq)]
pub struct HandSpec {
    /// The tip link.
    pub link: String,
    /// The hand point in the tip link's frame (m).
    pub offset: [f64; 3],
    /// The joints the IK moves for this hand; `None`: every actuated joint from the base to
    /// the tip link.
    pub joints: Option<Vec<String>>,
}

impl HandSpec {
    /// A hand at the origin of `link`, moved by its whole chain.
    pub fn at(link: impl Into<String>) -> Self {
        HandSpec {
            link: link.into(),
            offset: [0.0; 3],
            joints: None,
        }
    }
}

/// A resolved hand.
#[derive(Debug, Clone, PartialEq)]
pub struct HandChain {
    /// The site in the generated MJCF ([`HAND_SITES`]).
    pub site: &'static str,
    /// The shoulder site ([`SHOULDER_SITES`]), at the origin of [`HandChain::shoulder_joint`].
    pub shoulder: &'static str,
    /// Where the arm starts: the chain's first joint that the other hand's chain does not
    /// share (with one hand, the chain's first joint). DB's `R_SFE`, after the shared trunk.
    pub shoulder_joint: String,
    /// The tip link.
    pub link: String,
    /// The offset in the tip link's frame.
    pub offset: [f64; 3],
    /// The joints moved, base first.
    pub joints: Vec<String>,
}

/// Checks `specs` against `robot` and finds each hand's chain.
pub fn resolve_hands(robot: &RobotModel, specs: &[HandSpec]) -> Result<Vec<HandChain>, RobotError> {
    if specs.is_empty() || specs.len() > 2 {
        return Err(RobotError::BadHands {
            reason: format!("{} hands given; an imitator has one or two", specs.len()),
        });
    }
    let mut out = Vec::with_capacity(specs.len());
    for (h, spec) in specs.iter().enumerate() {
        if robot.link(&spec.link).is_none() {
            return Err(RobotError::UnknownHandLink {
                hand: h,
                link: spec.link.clone(),
                links: robot.links.iter().map(|l| l.name.clone()).collect(),
            });
        }
        if let Some(x) = spec.offset.iter().find(|x| !x.is_finite()) {
            return Err(RobotError::BadNumber {
                element: "hand",
                name: spec.link.clone(),
                field: "offset",
                value: *x,
                expected: "finite",
            });
        }
        let path: Vec<&str> = robot
            .path_to(&spec.link)
            .into_iter()
            .filter(|j| j.kind.is_movable() && j.mimic.is_none())
            .map(|j| j.name.as_str())
            .collect();
        let joints: Vec<String> = match &spec.joints {
            None => path.iter().map(|s| s.to_string()).collect(),
            Some(given) => {
                for name in given {
                    let reason = match robot.joints.iter().find(|j| &j.name == name) {
                        None => Some("does not exist"),
                        Some(j) if !j.kind.is_movable() => Some("is fixed"),
                        Some(j) if j.mimic.is_some() => Some("is a mimic joint (it has no motor)"),
                        Some(_) if !path.contains(&name.as_str()) => {
                            Some("is not between the base and the hand link")
                        }
                        Some(_) => None,
                    };
                    if let Some(reason) = reason {
                        return Err(RobotError::BadHandJoint {
                            hand: h,
                            link: spec.link.clone(),
                            joint: name.clone(),
                            reason,
                        });
                    }
                }
                // Base first, whatever order they were given in.
                path.iter()
                    .filter(|p| given.iter().any(|g| g == *p))
                    .map(|s| s.to_string())
                    .collect()
            }
        };
        if joints.is_empty() {
            return Err(RobotError::BadHands {
                reason: format!(
                    "hand {h} (link \"{}\"): no actuated joint moves it",
                    spec.link
                ),
            });
        }
        out.push(HandChain {
            site: HAND_SITES[h],
            shoulder: SHOULDER_SITES[h],
            shoulder_joint: joints[0].clone(),
            link: spec.link.clone(),
            offset: spec.offset,
            joints,
        });
    }
    if out.len() == 2 {
        for h in 0..2 {
            let other = out[1 - h].joints.clone();
            if let Some(first) = out[h].joints.iter().find(|j| !other.contains(j)) {
                out[h].shoulder_joint = first.clone();
            }
        }
    }
    if out.len() == 2 && out[0].link == out[1].link && out[0].offset == out[1].offset {
        return Err(RobotError::BadHands {
            reason: format!("both hands are the same point of link \"{}\"", out[0].link),
        });
    }
    Ok(out)
}
