//! The integration tests of imitgym-agents, one binary (one link and one copy of the generic
//! code of the dependencies instead of one a file): a module a file, each file's tests
//! under its name (`cargo test -p imitgym-agents --test integration <file>::`).

mod benchmark;
mod fairness;
mod fig8;
mod gesture_data;
mod gesture_loophole;
mod harness;
mod paper_gestures;
