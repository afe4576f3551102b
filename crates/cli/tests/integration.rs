//! The integration tests of imitgym-cli, one binary (one link and one copy of the generic
//! code of the dependencies instead of one a file): a module a file, each file's tests
//! under its name (`cargo test -p imitgym-cli --test integration <file>::`).

mod bad_inputs;
mod cli;
mod robot_corpus;
