//! The crate's one error type.
//!
//! Malformed input (wrong dimensions, a NaN, a symbol the model does not know, an empty
//! sequence, a bad training setting) is an [`HmmError`]. Numerical outcomes are not errors:
//! an impossible sequence has log-likelihood `-inf` inside an `Ok`, and a training run that
//! stops at its iteration limit reports `converged: false` in its
//! [`FitReport`](crate::FitReport).

use std::fmt;

/// Which parameter block of a [`DiscreteHmm`](crate::DiscreteHmm) an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Parameter {
    /// The initial state distribution π (one row of `n_states` entries).
    Initial,
    /// The transition matrix A (`n_states` × `n_states`).
    Transition,
    /// The emission matrix B (`n_states` × `n_symbols`).
    Emission,
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Parameter::Initial => "initial distribution",
            Parameter::Transition => "transition matrix",
            Parameter::Emission => "emission matrix",
        })
    }
}

/// Everything that can go wrong in this crate; each variant is malformed input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HmmError {
    /// A model must have at least one hidden state.
    #[error("a model needs at least one state")]
    ZeroStates,

    /// A model must have at least one observation symbol.
    #[error("a model needs at least one observation symbol")]
    ZeroSymbols,

    /// A parameter block (or one of its rows) has the wrong number of entries.
    #[error("{parameter}: expected {expected} entries{}, found {found}", row_suffix(*row))]
    DimensionMismatch {
        /// The block concerned.
        parameter: Parameter,
        /// The row concerned, or `None` for the number of rows (or the length of π).
        row: Option<usize>,
        /// The length that was required.
        expected: usize,
        /// The length that was given.
        found: usize,
    },

    /// A probability is negative, NaN or infinite.
    #[error("{parameter}: entry ({row}, {col}) is {value}, not a finite non-negative number")]
    InvalidProbability {
        /// The block concerned.
        parameter: Parameter,
        /// Row of the entry (0 for π).
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The offending value.
        value: f64,
    },

    /// A row does not sum to one within [`ROW_SUM_TOLERANCE`](crate::ROW_SUM_TOLERANCE).
    #[error("{parameter}: row {row} sums to {sum}, not 1")]
    RowNotStochastic {
        /// The block concerned.
        parameter: Parameter,
        /// The row concerned (0 for π).
        row: usize,
        /// What the row sums to.
        sum: f64,
    },

    /// An observation is not one of the model's symbols `0..n_symbols`.
    #[error(
        "sequence {sequence}, position {position}: symbol {symbol} is out of range 0..{n_symbols}"
    )]
    SymbolOutOfRange {
        /// Index of the sequence in the list given (0 for a single sequence).
        sequence: usize,
        /// Position of the symbol in that sequence.
        position: usize,
        /// The offending symbol.
        symbol: usize,
        /// The number of symbols of the model.
        n_symbols: usize,
    },

    /// A sequence has no symbols.
    #[error("sequence {sequence} is empty")]
    EmptySequence {
        /// Index of the sequence in the list given (0 for a single sequence).
        sequence: usize,
    },

    /// Training was given no sequences at all.
    #[error("no training sequences")]
    NoSequences,

    /// A state is not one of the model's states `0..n_states`.
    #[error("position {position}: state {state} is out of range 0..{n_states}")]
    StateOutOfRange {
        /// Position of the state in the path.
        position: usize,
        /// The offending state.
        state: usize,
        /// The number of states of the model.
        n_states: usize,
    },

    /// A state path and a symbol sequence that belong together differ in length.
    #[error("the state path has {states} entries but the symbol sequence {symbols}")]
    LengthMismatch {
        /// Length of the state path.
        states: usize,
        /// Length of the symbol sequence.
        symbols: usize,
    },

    /// A sequence (or state path) of length zero was requested.
    #[error("a generated sequence needs a length of at least 1")]
    ZeroLength,

    /// A sequence has probability zero under the model, where a positive one is needed
    /// (state posteriors, or Baum-Welch re-estimation from it).
    #[error("sequence {sequence} has probability zero under the model")]
    ZeroLikelihood {
        /// Index of the sequence in the list given (0 for a single sequence).
        sequence: usize,
    },

    /// A starting model puts probability where the training topology forbids it.
    #[error("{parameter}: entry ({row}, {col}) is {value} but the topology requires 0")]
    TopologyViolation {
        /// The block concerned ([`Parameter::Initial`] or [`Parameter::Transition`]).
        parameter: Parameter,
        /// Row of the entry (0 for π).
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The offending value.
        value: f64,
    },

    /// A setting is out of its domain (a negative pseudo-count, a NaN tolerance, ...).
    #[error("setting `{name}` = {value} is invalid: {reason}")]
    InvalidSetting {
        /// Name of the setting (the field name).
        name: &'static str,
        /// The value given (integers are converted).
        value: f64,
        /// What the setting requires.
        reason: &'static str,
    },
}

fn row_suffix(row: Option<usize>) -> String {
    match row {
        Some(r) => format!(" in row {r}"),
        None => String::new(),
    }
}

/// Shorthand for results of this crate.
pub type Result<T, E = HmmError> = std::result::Result<T, E>;
