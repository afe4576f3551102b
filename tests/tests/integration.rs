//! The integration tests of imitgym-tests, one binary (one link and one copy of the generic
//! code of the dependencies instead of one a file): a module a file, each file's tests
//! under its name (`cargo test -p imitgym-tests --test integration <file>::`).

mod bad_inputs;
mod env_imitators;
mod golden_rollouts;
mod interrupted_writes;
mod push_rollout_is_deterministic;
mod urdf_imitators;
