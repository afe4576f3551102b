//! The integration tests of imitgym-sim, one binary (one link and one copy of the generic
//! code of the dependencies instead of one a file): a module a file, each file's tests
//! under its name (`cargo test -p imitgym-sim --test integration <file>::`).
//! `mujoco_log` is a binary of its own: it installs a `log` backend, one a process.

mod clearance;
mod ik_db_arm;
mod model;
mod reach;
mod recorder;
mod render;
mod sleep;
mod threads;
mod tracking;
