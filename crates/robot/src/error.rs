//! What can be wrong with a URDF, its meshes or the imitator's hands.

use std::path::PathBuf;

/// A URDF that cannot become an imitator. Every variant names the element at fault.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The file could not be read.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// Not XML, or not a URDF `<robot>` (urdf-rs' message, which names the element).
    #[error("{file}: not a valid URDF: {message}")]
    Parse {
        /// The file (or `<string>`).
        file: String,
        /// The parser's message.
        message: String,
    },
    /// Unexpanded xacro (an element of the xacro namespace or a `${…}`/`$(…)` substitution):
    /// it must be expanded first (`xacro robot.urdf.xacro > robot.urdf`). An expanded file's
    /// `xmlns:xacro` declaration and comments are not xacro.
    #[error(
        "{file}:{line}: unexpanded xacro: {construct}; expand it first (`xacro {file} > robot.urdf`)"
    )]
    Xacro {
        /// The file.
        file: String,
        /// The line of the first unexpanded construct (1-based).
        line: u32,
        /// What it is.
        construct: String,
    },
    /// Two links or two joints share a name.
    #[error("two {kind}s are named \"{name}\"")]
    DuplicateName {
        /// `link` or `joint`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A joint's parent or child link does not exist.
    #[error("joint \"{joint}\": its {role} link \"{link}\" does not exist")]
    MissingLink {
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The link it names.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link \"{link}\" is the child of two joints, \"{first}\" and \"{second}\"")]
    TwoParents {
        /// The link.
        link: String,
        /// One joint.
        first: String,
        /// The other.
        second: String,
    },
    /// Every link is some joint's child: the joints form a cycle.
    #[error("the joints form a cycle through link \"{link}\" (a URDF is a tree)")]
    Cycle {
        /// A link on the cycle.
        link: String,
    },
    /// More than one link has no parent joint.
    #[error("{} links have no parent joint (a URDF has one root): {}", roots.len(), roots.join(", "))]
    TwoRoots {
        /// The parentless links.
        roots: Vec<String>,
    },
    /// The robot has no link.
    #[error("the robot has no <link>")]
    NoLinks,
    /// More links than imitgym converts ([`crate::MAX_LINKS`]).
    #[error("the robot has {links} <link>s, more than the {max} imitgym converts")]
    TooManyLinks {
        /// How many it has.
        links: usize,
        /// The most allowed.
        max: usize,
    },
    /// A revolute or prismatic joint without a usable `<limit lower upper>`.
    #[error("joint \"{joint}\" ({kind}): {reason}")]
    BadLimit {
        /// The joint.
        joint: String,
        /// Its type.
        kind: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A movable joint whose axis is zero or not finite.
    #[error("joint \"{joint}\": its <axis xyz> is {axis:?}, not a direction")]
    BadAxis {
        /// The joint.
        joint: String,
        /// The axis given.
        axis: [f64; 3],
    },
    /// A number that must be finite (or positive) is not.
    #[error("{element} \"{name}\": {field} = {value} ({expected})")]
    BadNumber {
        /// `link`, `joint`, ...
        element: &'static str,
        /// Its name.
        name: String,
        /// The attribute.
        field: &'static str,
        /// The value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A joint type imitgym cannot drive.
    #[error("joint \"{joint}\": type {kind} is not supported ({reason})")]
    Unsupported {
        /// The joint.
        joint: String,
        /// Its type.
        kind: &'static str,
        /// Why.
        reason: &'static str,
    },
    /// A mimic joint follows a joint that does not exist or is not movable.
    #[error("joint \"{joint}\": <mimic joint=\"{leader}\"> {reason}")]
    BadMimic {
        /// The mimic joint.
        joint: String,
        /// The joint it mimics.
        leader: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// A `package://` URI whose package is in no package directory.
    #[error(
        "link \"{link}\": mesh \"{uri}\": package \"{package}\" is in none of the package \
         directories [{}] (give --package-path or set ROS_PACKAGE_PATH)",
        searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    PackageNotFound {
        /// The link.
        link: String,
        /// The URI.
        uri: String,
        /// The package name.
        package: String,
        /// The directories searched.
        searched: Vec<PathBuf>,
    },
    /// A `package://` URI whose path leaves its package's directory (`..`, a symbolic link).
    #[error("link \"{link}\": mesh \"{uri}\" leaves its package directory {}", package.display())]
    MeshOutsidePackage {
        /// The link.
        link: String,
        /// The URI.
        uri: String,
        /// The package's directory.
        package: PathBuf,
    },
    /// A mesh file of a format imitgym reads (STL, OBJ, COLLADA) that does not read as one.
    #[error("link \"{link}\": mesh \"{uri}\" ({}) is not a readable mesh: {reason}", path.display())]
    BadMesh {
        /// The link.
        link: String,
        /// The URI.
        uri: String,
        /// The file.
        path: PathBuf,
        /// The mesh reader's message.
        reason: String,
    },
    /// A mesh of more triangles than imitgym reads ([`crate::MAX_MESH_TRIANGLES`]).
    #[error(
        "link \"{link}\": mesh \"{uri}\" has {triangles} triangles, more than the {max} imitgym reads (simplify it)"
    )]
    MeshTooLarge {
        /// The link.
        link: String,
        /// The URI.
        uri: String,
        /// Its triangles.
        triangles: usize,
        /// The most allowed.
        max: usize,
    },
    /// A body whose inertia is not physical, with [`crate::InertiaRepair::Refuse`].
    #[error(
        "link \"{link}\": its body's principal moments {moments:?} kg m² are not physical (a moment not positive, or one larger than the other two together)"
    )]
    BadInertia {
        /// The body (named by its first link).
        link: String,
        /// Its principal moments (kg m²).
        moments: [f64; 3],
    },
    /// A mesh file that does not exist.
    #[error("link \"{link}\": mesh \"{uri}\" resolves to {path}, which does not exist")]
    MeshNotFound {
        /// The link.
        link: String,
        /// The URI.
        uri: String,
        /// Where it was looked for.
        path: PathBuf,
    },
    /// A hand link that is not in the robot.
    #[error("hand {hand}: link \"{link}\" does not exist (links: {})", links.join(", "))]
    UnknownHandLink {
        /// 0 or 1.
        hand: usize,
        /// The link named.
        link: String,
        /// The robot's links.
        links: Vec<String>,
    },
    /// A hand's joint list names a joint that is not a movable joint between the base and the
    /// hand link.
    #[error("hand {hand} (link \"{link}\"): joint \"{joint}\" {reason}")]
    BadHandJoint {
        /// 0 or 1.
        hand: usize,
        /// The hand link.
        link: String,
        /// The joint.
        joint: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// One or two hands, each moved by at least one joint.
    #[error("hands: {reason}")]
    BadHands {
        /// What is wrong.
        reason: String,
    },
    /// A robot element whose name the imitgym scene already uses.
    #[error("{kind} \"{name}\": the imitgym scene already has an element of that name; rename it")]
    NameClash {
        /// `link` or `joint`.
        kind: &'static str,
        /// The name.
        name: String,
    },
}
