//! `imitgym bench ...`: measurements printed as one JSON object.

pub mod step;
