//! The integration tests of imitgym-hmm, one binary (one link and one copy of the generic
//! code of the dependencies instead of one a file): a module a file, each file's tests
//! under its name (`cargo test -p imitgym-hmm --test integration <file>::`).

mod baum_welch;
mod hmmlearn;
mod properties;
