//! `imitgym bench ...`: measurements printed as one JSON object.

pub mod agents;
pub mod env;
pub mod hmm;
pub mod ik;
pub mod step;
