//! The integration tests of imitgym-env, one binary (one link and one copy of the generic
//! code of the dependencies instead of one a file): a module a file, each file's tests
//! under its name (`cargo test -p imitgym-env --test integration <file>::`).
//! `step_allocations` is a binary of its own: its global allocator counts allocations.

mod cache;
mod demonstrator_profile;
mod drift;
mod env_api;
mod gesture;
mod ik_methods;
mod parallel_demonstrations;
mod reserved;
