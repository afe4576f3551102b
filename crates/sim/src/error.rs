//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in `imitgym-sim`, with the offending value named.
///
/// Numerical outcomes of a step (a diverged simulation) are not errors: they are reported in
/// [`crate::StepOutcome`]. Errors are for input that is malformed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The MJCF file does not exist or cannot be read.
    #[error("cannot read MJCF file {path}: {reason}")]
    ModelFile {
        /// The path that was given.
        path: PathBuf,
        /// What the operating system said.
        reason: String,
    },
    /// MuJoCo refused to compile the model.
    #[error("MuJoCo could not compile the model{}: {message}", path.as_ref().map(|p| format!(" {}", p.display())).unwrap_or_default())]
    ModelCompile {
        /// The file, when the model came from one.
        path: Option<PathBuf>,
        /// MuJoCo's own message (with its line number, when it has one).
        message: String,
    },
    /// The model lacks an element that imitgym needs.
    #[error("the model has no {kind} named `{name}`")]
    MissingName {
        /// `joint`, `actuator`, `site`, `body`, `camera` or `geom`.
        kind: &'static str,
        /// The name that was looked for.
        name: String,
    },
    /// A camera name the model does not have.
    #[error("the model has no camera named `{name}` (its cameras: {})", cameras.join(", "))]
    UnknownCamera {
        /// The name asked for.
        name: String,
        /// The cameras the model has.
        cameras: Vec<String>,
    },
    /// An element exists but is not of the kind imitgym needs.
    #[error("{kind} `{name}` is malformed: {reason}")]
    BadElement {
        /// What kind of element.
        kind: &'static str,
        /// Its name.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A vector argument has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// The length that was expected.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
    /// A numeric argument is NaN or infinite.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// The first offending index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// An argument is outside its allowed range.
    #[error("{what} = {value} is out of range: {allowed}")]
    OutOfRange {
        /// Which argument.
        what: &'static str,
        /// The value given, formatted.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
    /// Two MuJoCo models that must be the same (or structurally compatible) are not, such as
    /// a simulation handed to a renderer made for another scene.
    #[error("the simulation's model does not match {what}: {reason}")]
    ModelMismatch {
        /// What the simulation's model was compared with.
        what: &'static str,
        /// mujoco-rs' description of the difference.
        reason: String,
    },
    /// The OpenGL back end could not be set up or used.
    #[error("rendering failed ({backend}): {reason}")]
    Render {
        /// `osmesa` or `egl`.
        backend: &'static str,
        /// What failed.
        reason: String,
    },
    /// Writing an output file failed. Nothing half-written is left at `path`.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The destination.
        path: PathBuf,
        /// What failed.
        reason: String,
    },
}

/// Checks that `values` has `expected` entries, all finite.
pub(crate) fn check_vector(
    what: &'static str,
    values: &[f64],
    expected: usize,
) -> Result<(), SimError> {
    if values.len() != expected {
        return Err(SimError::Length {
            what,
            expected,
            got: values.len(),
        });
    }
    check_finite(what, values)
}

/// Checks that every entry of `values` is finite.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), SimError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(SimError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}
