//! The model: λ = (π, A, B) of a discrete HMM (Rabiner 1989, Section III), validated once at
//! construction and immutable afterwards.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::error::{HmmError, Parameter, Result};

/// How far from 1 a row of π, A or B may sum and still be accepted.
///
/// Reason: rows normalised in `f64` are off by a few ulp (≈ 1e-15), and rows printed with 12 or
/// more significant digits (JSON fixtures, other libraries) are off by less than 1e-11; a row
/// typed by hand with a wrong digit is off by far more. Rows are not renormalised, so that a
/// model read from elsewhere computes with exactly the numbers given. Measured by the unit test
/// `model::tests::row_sum_tolerance_accepts_rounding_and_rejects_typos`.
pub const ROW_SUM_TOLERANCE: f64 = 1e-9;

/// A discrete hidden Markov model with `n_states` hidden states and `n_symbols` observation
/// symbols `0..n_symbols`.
///
/// * `initial[i]` = π_i = P(q₁ = i),
/// * `transition[i][j]` = a_ij = P(q_{t+1} = j | q_t = i),
/// * `emission[i][k]` = b_i(k) = P(o_t = k | q_t = i).
///
/// Every row is a probability distribution (finite, non-negative, summing to 1 within
/// [`ROW_SUM_TOLERANCE`]); a model that is not is never built. The matrices are kept
/// row-major; [`DiscreteHmm::transition`] and [`DiscreteHmm::emission`] give them flat,
/// `*_row` one row at a time. Serialises as [`HmmParams`] (nested rows) and is validated again
/// when deserialised.
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "HmmParams", into = "HmmParams")]
pub struct DiscreteHmm {
    n_states: usize,
    n_symbols: usize,
    initial: Vec<f64>,
    /// Row-major `n_states × n_states`.
    transition: Vec<f64>,
    /// Row-major `n_states × n_symbols`.
    emission: Vec<f64>,
    /// B transposed, row-major `n_symbols × n_states`: the column b_·(k) is contiguous, which
    /// the forward and backward recursions read once per time step.
    pub(crate) emission_by_symbol: Vec<f64>,
    /// Aᵀ, row-major: row j holds a_·j, so the backward recursion is a sum of scaled rows.
    pub(crate) transition_t: Vec<f64>,
    /// The logarithms Viterbi needs, computed on first use: Baum-Welch builds a model per
    /// iteration and never needs them.
    logs: OnceLock<LogParams>,
}

/// ln π, ln A and ln B in the layouts the Viterbi recursion reads.
#[derive(Debug, Clone)]
pub(crate) struct LogParams {
    /// ln π.
    pub(crate) initial: Vec<f64>,
    /// ln Aᵀ, row-major: row j holds ln a_·j (the Viterbi maximum runs over i).
    pub(crate) transition_t: Vec<f64>,
    /// ln Bᵀ, row-major `n_symbols × n_states`.
    pub(crate) emission_by_symbol: Vec<f64>,
}

/// Equal parameters (the derived layouts and caches follow from them).
impl PartialEq for DiscreteHmm {
    fn eq(&self, other: &Self) -> bool {
        self.n_states == other.n_states
            && self.n_symbols == other.n_symbols
            && self.initial == other.initial
            && self.transition == other.transition
            && self.emission == other.emission
    }
}

impl std::fmt::Debug for DiscreteHmm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DiscreteHmm")
            .field("n_states", &self.n_states)
            .field("n_symbols", &self.n_symbols)
            .field("initial", &self.initial)
            .field("transition", &self.transition)
            .field("emission", &self.emission)
            .finish()
    }
}

/// The parameters of a [`DiscreteHmm`] as plain nested rows: the serialised form, and a way to
/// build or take apart a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HmmParams {
    /// π, length `n_states`.
    pub initial: Vec<f64>,
    /// A, `n_states` rows of `n_states`.
    pub transition: Vec<Vec<f64>>,
    /// B, `n_states` rows of `n_symbols`.
    pub emission: Vec<Vec<f64>>,
}

impl DiscreteHmm {
    /// Builds a model from π (`n_states`), A (`n_states` rows of `n_states`) and B (`n_states`
    /// rows of `n_symbols`); `n_states` is the length of π and `n_symbols` that of B's rows.
    ///
    /// # Errors
    /// [`HmmError::ZeroStates`], [`HmmError::ZeroSymbols`], [`HmmError::DimensionMismatch`],
    /// [`HmmError::InvalidProbability`], [`HmmError::RowNotStochastic`].
    pub fn new(
        initial: Vec<f64>,
        transition: Vec<Vec<f64>>,
        emission: Vec<Vec<f64>>,
    ) -> Result<Self> {
        let n_states = initial.len();
        if n_states == 0 {
            return Err(HmmError::ZeroStates);
        }
        let n_symbols = emission.first().map_or(0, Vec::len);
        let transition = flatten(Parameter::Transition, transition, n_states, n_states)?;
        if emission.len() != n_states {
            return Err(HmmError::DimensionMismatch {
                parameter: Parameter::Emission,
                row: None,
                expected: n_states,
                found: emission.len(),
            });
        }
        if n_symbols == 0 {
            return Err(HmmError::ZeroSymbols);
        }
        let emission = flatten(Parameter::Emission, emission, n_states, n_symbols)?;
        Self::from_flat(n_states, n_symbols, initial, transition, emission)
    }

    /// Builds a model from row-major flat matrices: `transition` has `n_states²` entries,
    /// `emission` `n_states · n_symbols`.
    ///
    /// # Errors
    /// As [`DiscreteHmm::new`].
    pub fn from_flat(
        n_states: usize,
        n_symbols: usize,
        initial: Vec<f64>,
        transition: Vec<f64>,
        emission: Vec<f64>,
    ) -> Result<Self> {
        if n_states == 0 {
            return Err(HmmError::ZeroStates);
        }
        if n_symbols == 0 {
            return Err(HmmError::ZeroSymbols);
        }
        check_len(Parameter::Initial, &initial, n_states)?;
        check_len(Parameter::Transition, &transition, n_states * n_states)?;
        check_len(Parameter::Emission, &emission, n_states * n_symbols)?;
        check_rows(Parameter::Initial, &initial, n_states)?;
        check_rows(Parameter::Transition, &transition, n_states)?;
        check_rows(Parameter::Emission, &emission, n_symbols)?;
        Ok(Self::assemble(
            n_states, n_symbols, initial, transition, emission,
        ))
    }

    /// Builds the model without validation; the caller guarantees stochastic rows.
    pub(crate) fn assemble(
        n_states: usize,
        n_symbols: usize,
        initial: Vec<f64>,
        transition: Vec<f64>,
        emission: Vec<f64>,
    ) -> Self {
        let mut hmm = Self {
            n_states,
            n_symbols,
            logs: OnceLock::new(),
            initial,
            transition,
            emission,
            emission_by_symbol: vec![0.0; n_symbols * n_states],
            transition_t: vec![0.0; n_states * n_states],
        };
        hmm.derive();
        hmm
    }

    /// Rebuilds what derives from π, A and B: Bᵀ, Aᵀ, and the logs (on next use).
    fn derive(&mut self) {
        let (n, m) = (self.n_states, self.n_symbols);
        for i in 0..n {
            for k in 0..m {
                self.emission_by_symbol[k * n + i] = self.emission[i * m + k];
            }
            for j in 0..n {
                self.transition_t[j * n + i] = self.transition[i * n + j];
            }
        }
        self.logs = OnceLock::new();
    }

    /// Overwrites π, A and B in place through `write` (given them flat, as
    /// [`DiscreteHmm::assemble`] takes them) and rebuilds what derives from them, keeping the
    /// storage: Baum-Welch's M-step, without validation (the caller guarantees stochastic
    /// rows).
    pub(crate) fn rewrite(&mut self, write: impl FnOnce(&mut [f64], &mut [f64], &mut [f64])) {
        write(&mut self.initial, &mut self.transition, &mut self.emission);
        self.derive();
    }

    /// ln π, ln Aᵀ, ln Bᵀ (computed once, on first use).
    pub(crate) fn logs(&self) -> &LogParams {
        self.logs.get_or_init(|| {
            let ln = |v: &[f64]| v.iter().map(|p| p.ln()).collect::<Vec<_>>();
            LogParams {
                initial: ln(&self.initial),
                transition_t: ln(&self.transition_t),
                emission_by_symbol: ln(&self.emission_by_symbol),
            }
        })
    }

    /// The number of hidden states N.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// The number of observation symbols M.
    pub fn n_symbols(&self) -> usize {
        self.n_symbols
    }

    /// π, length `n_states`.
    pub fn initial(&self) -> &[f64] {
        &self.initial
    }

    /// A, row-major, `n_states²` entries: a_ij is at `i * n_states + j`.
    pub fn transition(&self) -> &[f64] {
        &self.transition
    }

    /// B, row-major, `n_states · n_symbols` entries: b_i(k) is at `i * n_symbols + k`.
    pub fn emission(&self) -> &[f64] {
        &self.emission
    }

    /// Row `i` of A, or `None` if `i` is not a state.
    pub fn transition_row(&self, i: usize) -> Option<&[f64]> {
        (i < self.n_states).then(|| &self.transition[i * self.n_states..(i + 1) * self.n_states])
    }

    /// Row `i` of B, or `None` if `i` is not a state.
    pub fn emission_row(&self, i: usize) -> Option<&[f64]> {
        (i < self.n_states).then(|| &self.emission[i * self.n_symbols..(i + 1) * self.n_symbols])
    }

    /// The parameters as nested rows.
    pub fn to_params(&self) -> HmmParams {
        HmmParams {
            initial: self.initial.clone(),
            transition: self
                .transition
                .chunks(self.n_states)
                .map(<[f64]>::to_vec)
                .collect(),
            emission: self
                .emission
                .chunks(self.n_symbols)
                .map(<[f64]>::to_vec)
                .collect(),
        }
    }

    /// Checks that `seq` is non-empty and uses only the model's symbols; `index` names the
    /// sequence in errors.
    pub(crate) fn check_sequence(&self, seq: &[usize], index: usize) -> Result<()> {
        if seq.is_empty() {
            return Err(HmmError::EmptySequence { sequence: index });
        }
        match seq.iter().position(|&s| s >= self.n_symbols) {
            Some(position) => Err(HmmError::SymbolOutOfRange {
                sequence: index,
                position,
                symbol: seq[position],
                n_symbols: self.n_symbols,
            }),
            None => Ok(()),
        }
    }
}

impl TryFrom<HmmParams> for DiscreteHmm {
    type Error = HmmError;

    fn try_from(p: HmmParams) -> Result<Self> {
        Self::new(p.initial, p.transition, p.emission)
    }
}

impl From<DiscreteHmm> for HmmParams {
    fn from(m: DiscreteHmm) -> Self {
        m.to_params()
    }
}

fn flatten(
    parameter: Parameter,
    rows: Vec<Vec<f64>>,
    n_rows: usize,
    n_cols: usize,
) -> Result<Vec<f64>> {
    if rows.len() != n_rows {
        return Err(HmmError::DimensionMismatch {
            parameter,
            row: None,
            expected: n_rows,
            found: rows.len(),
        });
    }
    let mut flat = Vec::with_capacity(n_rows * n_cols);
    for (r, row) in rows.into_iter().enumerate() {
        if row.len() != n_cols {
            return Err(HmmError::DimensionMismatch {
                parameter,
                row: Some(r),
                expected: n_cols,
                found: row.len(),
            });
        }
        flat.extend(row);
    }
    Ok(flat)
}

fn check_len(parameter: Parameter, v: &[f64], expected: usize) -> Result<()> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(HmmError::DimensionMismatch {
            parameter,
            row: None,
            expected,
            found: v.len(),
        })
    }
}

fn check_rows(parameter: Parameter, v: &[f64], n_cols: usize) -> Result<()> {
    for (row, chunk) in v.chunks(n_cols).enumerate() {
        for (col, &value) in chunk.iter().enumerate() {
            if !value.is_finite() || value < 0.0 {
                return Err(HmmError::InvalidProbability {
                    parameter,
                    row,
                    col,
                    value,
                });
            }
        }
        let sum: f64 = chunk.iter().sum();
        if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
            return Err(HmmError::RowNotStochastic {
                parameter,
                row,
                sum,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_state() -> (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
        (
            vec![0.6, 0.4],
            vec![vec![0.7, 0.3], vec![0.4, 0.6]],
            vec![vec![0.5, 0.4, 0.1], vec![0.1, 0.3, 0.6]],
        )
    }

    #[test]
    fn builds_a_valid_model_and_gives_its_rows_back() {
        let (p, a, b) = two_state();
        let m = DiscreteHmm::new(p.clone(), a.clone(), b.clone()).unwrap();
        assert_eq!((m.n_states(), m.n_symbols()), (2, 3));
        assert_eq!(m.transition_row(1).unwrap(), &a[1][..]);
        assert_eq!(m.emission_row(0).unwrap(), &b[0][..]);
        assert!(m.transition_row(2).is_none());
        assert_eq!(
            m.to_params(),
            HmmParams {
                initial: p,
                transition: a,
                emission: b
            }
        );
    }

    #[test]
    fn zero_states_and_zero_symbols_are_errors() {
        assert_eq!(
            DiscreteHmm::new(vec![], vec![], vec![]),
            Err(HmmError::ZeroStates)
        );
        assert_eq!(
            DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![vec![]]),
            Err(HmmError::ZeroSymbols)
        );
        assert_eq!(
            DiscreteHmm::from_flat(1, 0, vec![1.0], vec![1.0], vec![]),
            Err(HmmError::ZeroSymbols)
        );
    }

    #[test]
    fn wrong_number_of_transition_rows_is_an_error() {
        let (p, mut a, b) = two_state();
        a.pop();
        assert!(matches!(
            DiscreteHmm::new(p, a, b),
            Err(HmmError::DimensionMismatch {
                parameter: Parameter::Transition,
                row: None,
                expected: 2,
                found: 1
            })
        ));
    }

    #[test]
    fn short_transition_row_is_an_error() {
        let (p, mut a, b) = two_state();
        a[1] = vec![1.0];
        assert!(matches!(
            DiscreteHmm::new(p, a, b),
            Err(HmmError::DimensionMismatch {
                parameter: Parameter::Transition,
                row: Some(1),
                ..
            })
        ));
    }

    #[test]
    fn ragged_emission_is_an_error() {
        let (p, a, mut b) = two_state();
        b[1] = vec![0.5, 0.5];
        assert!(matches!(
            DiscreteHmm::new(p, a, b),
            Err(HmmError::DimensionMismatch {
                parameter: Parameter::Emission,
                row: Some(1),
                expected: 3,
                found: 2
            })
        ));
    }

    #[test]
    fn wrong_number_of_emission_rows_is_an_error() {
        let (p, a, mut b) = two_state();
        b.push(vec![1.0, 0.0, 0.0]);
        assert!(matches!(
            DiscreteHmm::new(p, a, b),
            Err(HmmError::DimensionMismatch {
                parameter: Parameter::Emission,
                row: None,
                ..
            })
        ));
    }

    #[test]
    fn flat_lengths_are_checked() {
        assert!(matches!(
            DiscreteHmm::from_flat(2, 1, vec![0.5, 0.5], vec![1.0, 0.0, 1.0], vec![1.0, 1.0]),
            Err(HmmError::DimensionMismatch {
                parameter: Parameter::Transition,
                expected: 4,
                found: 3,
                ..
            })
        ));
    }

    #[test]
    fn nan_negative_and_infinite_entries_are_errors() {
        for bad in [f64::NAN, -0.1, f64::INFINITY] {
            let (p, a, mut b) = two_state();
            b[1][2] = bad;
            match DiscreteHmm::new(p, a, b) {
                Err(HmmError::InvalidProbability {
                    parameter: Parameter::Emission,
                    row: 1,
                    col: 2,
                    ..
                }) => {}
                other => panic!("{bad}: {other:?}"),
            }
        }
        let (mut p, a, b) = two_state();
        p[0] = -0.6;
        assert!(matches!(
            DiscreteHmm::new(p, a, b),
            Err(HmmError::InvalidProbability {
                parameter: Parameter::Initial,
                ..
            })
        ));
    }

    #[test]
    fn rows_that_do_not_sum_to_one_are_errors() {
        let (p, mut a, b) = two_state();
        a[0] = vec![0.7, 0.2];
        assert!(matches!(
            DiscreteHmm::new(p, a, b),
            Err(HmmError::RowNotStochastic {
                parameter: Parameter::Transition,
                row: 0,
                ..
            })
        ));
        let (_, a, b) = two_state();
        assert!(matches!(
            DiscreteHmm::new(vec![0.0, 0.0], a, b),
            Err(HmmError::RowNotStochastic {
                parameter: Parameter::Initial,
                ..
            })
        ));
    }

    #[test]
    fn row_sum_tolerance_accepts_rounding_and_rejects_typos() {
        // A row normalised in f64 and a row printed with 12 significant digits pass ...
        let raw = [0.3, 0.9, 1.7, 0.2, 2.9];
        let total: f64 = raw.iter().sum();
        let normalised: Vec<f64> = raw.iter().map(|x| x / total).collect();
        let printed: Vec<f64> = normalised
            .iter()
            .map(|x| format!("{x:.12}").parse().unwrap())
            .collect();
        for row in [normalised, printed] {
            let sum: f64 = row.iter().sum();
            assert!((sum - 1.0).abs() < ROW_SUM_TOLERANCE / 10.0, "{sum}");
            assert!(DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![row]).is_ok());
        }
        // ... thirds typed with six digits (sum 0.999999) do not.
        let thirds = vec![0.333333; 3];
        assert!(DiscreteHmm::new(vec![1.0], vec![vec![1.0]], vec![thirds]).is_err());
    }

    #[test]
    fn models_can_be_shared_between_threads() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<DiscreteHmm>();
    }

    #[test]
    fn equality_ignores_the_log_cache() {
        let (p, a, b) = two_state();
        let m = DiscreteHmm::new(p, a, b).unwrap();
        let fresh = m.clone();
        m.viterbi(&[0, 1]).unwrap();
        assert_eq!(m, fresh);
    }

    #[test]
    fn serde_round_trip_validates() {
        let (p, a, b) = two_state();
        let m = DiscreteHmm::new(p, a, b).unwrap();
        let json = serde_json::to_string(&m).unwrap();
        let back: DiscreteHmm = serde_json::from_str(&json).unwrap();
        assert_eq!(back, m);
        let bad = json.replace("0.7", "0.8");
        assert!(serde_json::from_str::<DiscreteHmm>(&bad).is_err());
    }

    #[test]
    fn sequences_are_checked() {
        let (p, a, b) = two_state();
        let m = DiscreteHmm::new(p, a, b).unwrap();
        assert_eq!(
            m.check_sequence(&[], 4),
            Err(HmmError::EmptySequence { sequence: 4 })
        );
        assert_eq!(
            m.check_sequence(&[0, 2, 3], 1),
            Err(HmmError::SymbolOutOfRange {
                sequence: 1,
                position: 2,
                symbol: 3,
                n_symbols: 3
            })
        );
        assert!(m.check_sequence(&[0, 1, 2], 0).is_ok());
    }
}
