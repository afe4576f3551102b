//! `imitgym bench ...`: measurements printed as one JSON object.

pub mod hmm;
pub mod step;
