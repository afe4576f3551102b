//! `imitgym bench ...`: measurements printed as one JSON object.

pub mod agents;
pub mod all;
pub mod env;
pub mod hmm;
pub mod ik;
pub mod robot;
pub mod step;

/// The Python interpreter the benchmarks compare against (mink, hmmlearn): `$IMITGYM_PYTHON`,
/// or `python3` from the `PATH`.
pub fn python() -> String {
    std::env::var("IMITGYM_PYTHON").unwrap_or_else(|_| "python3".into())
}
