//! Reading demonstrations' events back from a `.npz` written by [`crate::write_npz`] (or by a
//! user in the same format), for the observation process on anyone's data.

use std::fs::File;
use std::io::{Read, Seek};
use std::path::Path;

use imitgym_sim::{Hand, N_BOXES};
use ndarray::Array2;

use crate::EnvError;
use crate::direction::Direction;
use crate::events::Event;

/// Columns of a `demo{i}_events` array: start, end, box, direction 1..8, hand (0 right, 1
/// left), closer (0/1), dx, dy.
pub const EVENT_COLUMNS: usize = 8;

/// The events of every manipulation demonstration in `path`: the arrays `demo0_events`,
/// `demo1_events`, ... (one row per hit, [`EVENT_COLUMNS`] columns, as [`crate::write_npz`]
/// writes them), in order, up to the first index that is missing.
///
/// # Errors
/// [`EnvError::Read`] naming the file and, where one is at fault, the array: a file that is
/// not a `.npz`, no `demo0_events`, an array that is not a float64 matrix of 8 columns, a
/// non-finite value, a box outside 0..3, a direction outside 1..8, a hand or closer flag that
/// is not 0 or 1, or a hit that ends before it starts.
pub fn read_events_npz(path: &Path) -> Result<Vec<Vec<Event>>, EnvError> {
    let file = File::open(path).map_err(|e| EnvError::Read {
        path: path.to_path_buf(),
        key: None,
        reason: e.to_string(),
    })?;
    read_events_from(file, path)
}

/// [`read_events_npz`] of a `.npz` already open (or in memory); `path` names it in errors.
pub fn read_events_from<R: Read + Seek>(
    reader: R,
    path: &Path,
) -> Result<Vec<Vec<Event>>, EnvError> {
    let err = |key: Option<&str>, reason: String| EnvError::Read {
        path: path.to_path_buf(),
        key: key.map(str::to_string),
        reason,
    };
    let mut npz = crate::npz::open_npz(reader).map_err(|(key, why)| err(key.as_deref(), why))?;
    let names = npz.names().map_err(|e| err(None, e.to_string()))?;
    let mut demos = Vec::new();
    for i in 0.. {
        let key = format!("demo{i}_events");
        if !names.contains(&key) {
            break;
        }
        let a: Array2<f64> = npz
            .by_name(&key)
            .map_err(|e| err(Some(&key), format!("not a 2-d float64 array: {e}")))?;
        demos.push(parse_events(&a).map_err(|reason| err(Some(&key), reason))?);
    }
    if demos.is_empty() {
        return Err(err(
            Some("demo0_events"),
            format!(
                "no demonstration events in the file (it holds: {})",
                if names.is_empty() {
                    "nothing".to_string()
                } else {
                    names.join(", ")
                }
            ),
        ));
    }
    Ok(demos)
}

/// One `demo{i}_events` array as events; the reason it is malformed otherwise.
fn parse_events(a: &Array2<f64>) -> Result<Vec<Event>, String> {
    if a.ncols() != EVENT_COLUMNS {
        return Err(format!(
            "{} columns, expected {EVENT_COLUMNS} (start, end, box, direction, hand, closer, \
             dx, dy)",
            a.ncols()
        ));
    }
    let mut out = Vec::with_capacity(a.nrows());
    for (r, row) in a.rows().into_iter().enumerate() {
        if let Some(c) = row.iter().position(|v| !v.is_finite()) {
            return Err(format!("row {r}, column {c} is {}", row[c]));
        }
        let int = |c: usize, lo: u32, hi: u32, what: &str| -> Result<u32, String> {
            let v = row[c];
            if v.fract() != 0.0 || v < f64::from(lo) || v > f64::from(hi) {
                Err(format!(
                    "row {r}: {what} is {v}, expected an integer in {lo}..={hi}"
                ))
            } else {
                Ok(v as u32)
            }
        };
        let box_index = int(2, 0, N_BOXES as u32 - 1, "the box")? as usize;
        let direction = Direction::from_number(int(3, 1, 8, "the direction")? as u8)
            .ok_or_else(|| format!("row {r}: bad direction"))?;
        let hand = if int(4, 0, 1, "the hand")? == 0 {
            Hand::Right
        } else {
            Hand::Left
        };
        let closer = int(5, 0, 1, "the closer flag")? == 1;
        if row[1] < row[0] {
            return Err(format!(
                "row {r}: the hit ends ({}) before it starts ({})",
                row[1], row[0]
            ));
        }
        out.push(Event {
            start: row[0],
            end: row[1],
            box_index,
            direction,
            hand,
            closer,
            displacement: [row[6], row[7]],
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn rows_become_events_and_bad_rows_are_named() {
        let ok = array![[0.5, 1.2, 2.0, 3.0, 1.0, 0.0, 0.01, 0.14]];
        let e = parse_events(&ok).unwrap();
        assert_eq!(e[0].box_index, 2);
        assert_eq!(e[0].direction.number(), 3);
        assert_eq!(e[0].hand, Hand::Left);
        assert!(!e[0].closer);
        for (bad, says) in [
            (array![[0.5, 1.2, 3.0, 3.0, 1.0, 0.0, 0.0, 0.0]], "the box"),
            (
                array![[0.5, 1.2, 1.0, 9.0, 1.0, 0.0, 0.0, 0.0]],
                "the direction",
            ),
            (array![[0.5, 1.2, 1.0, 2.0, 0.5, 0.0, 0.0, 0.0]], "the hand"),
            (
                array![[0.5, f64::NAN, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0]],
                "column 1",
            ),
            (
                array![[1.5, 1.2, 1.0, 2.0, 0.0, 0.0, 0.0, 0.0]],
                "before it starts",
            ),
        ] {
            let e = parse_events(&bad).unwrap_err();
            assert!(e.contains(says), "{e}");
        }
        assert!(
            parse_events(&array![[1.0, 2.0]])
                .unwrap_err()
                .contains("2 columns")
        );
    }
}
