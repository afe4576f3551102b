//! The integration tests of imitgym-ik, one binary (one link and one copy of the generic
//! code of the dependencies instead of one a file): a module a file, each file's tests
//! under its name (`cargo test -p imitgym-ik --test integration <file>::`).

mod common;
mod errors;
mod jacobian_fd;
mod orientation;
mod qp_properties;
mod reach;
