//! Opening a user's `.npz` safely: every array's size is checked before anything is read.
//!
//! `ndarray-npy` allocates an array as large as its `.npy` header says before it reads the
//! data, so a file of a few bytes whose header claims a shape of 10¹² elements would make the
//! process abort on allocation. [`open_npz`] reads each entry's header first and refuses an
//! array whose claimed size is more than the entry holds, or more than
//! [`MAX_NPZ_ARRAY_BYTES`]; and a file of more than [`MAX_NPZ_ENTRIES`] entries.

use std::io::{Read, Seek};

use ndarray_npy::NpzReader;

/// The largest array read from a `.npz` (bytes of data): 256 MiB, a hundred times the largest
/// demonstration file `imitgym demonstrate` writes, so that no honest file is refused and no
/// file can make imitgym allocate more. Tested by `tests/bad_inputs` (`npz_*/shape_bomb.npz`).
pub const MAX_NPZ_ARRAY_BYTES: u64 = 256 << 20;

/// The most entries a `.npz` may have: 100 000 (a gesture file holds two per example).
pub const MAX_NPZ_ENTRIES: usize = 100_000;

/// The longest `.npy` header read (bytes); numpy writes 128 or a few hundred.
const MAX_HEADER_BYTES: usize = 64 << 10;

/// Opens `reader` as a `.npz` after checking every entry: each array's `.npy` header is read
/// before its data, and an array whose claimed size is more than its entry holds or more than
/// [`MAX_NPZ_ARRAY_BYTES`], a compressed entry, or more than [`MAX_NPZ_ENTRIES`] entries is
/// refused (`ndarray-npy` allocates what a header claims before reading). The error says what
/// is wrong and names the entry at fault.
pub fn open_npz<R: Read + Seek>(mut reader: R) -> Result<NpzReader<R>, (Option<String>, String)> {
    {
        let mut zip =
            zip::ZipArchive::new(&mut reader).map_err(|e| (None, format!("not a .npz: {e}")))?;
        if zip.len() > MAX_NPZ_ENTRIES {
            return Err((
                None,
                format!(
                    "{} entries, more than the {MAX_NPZ_ENTRIES} imitgym reads",
                    zip.len()
                ),
            ));
        }
        for i in 0..zip.len() {
            let raw = zip
                .by_index_raw(i)
                .map_err(|e| (None, format!("entry {i}: {e}")))?;
            if raw.compression() != zip::CompressionMethod::Stored {
                let name = raw
                    .name()
                    .strip_suffix(".npy")
                    .unwrap_or(raw.name())
                    .to_string();
                return Err((
                    Some(name),
                    format!(
                        "compressed ({}); imitgym reads uncompressed .npz: write it with \
                         numpy.savez, not numpy.savez_compressed",
                        raw.compression()
                    ),
                ));
            }
            drop(raw);
            let mut entry = zip
                .by_index(i)
                .map_err(|e| (None, format!("entry {i}: {e}")))?;
            let name = entry
                .name()
                .strip_suffix(".npy")
                .unwrap_or(entry.name())
                .to_string();
            let size = entry.size();
            let (claim, header) =
                claimed_bytes(&mut entry).map_err(|why| (Some(name.clone()), why))?;
            let size = size.saturating_sub(header);
            let claimed = claim.data;
            if claim.allocation.max(claimed) > MAX_NPZ_ARRAY_BYTES {
                return Err((
                    Some(name),
                    format!(
                        "its header claims {} bytes of data, more than the \
                         {MAX_NPZ_ARRAY_BYTES} imitgym reads",
                        claim.allocation.max(claimed)
                    ),
                ));
            }
            if claimed > size {
                return Err((
                    Some(name),
                    format!("its header claims {claimed} bytes of data; the entry holds {size}"),
                ));
            }
        }
    }
    reader.rewind().map_err(|e| (None, e.to_string()))?;
    NpzReader::new(reader).map_err(|e| (None, format!("not a .npz: {e}")))
}

/// The bytes an `.npy` entry's header makes `ndarray-npy` allocate, and the bytes of the
/// header itself (magic string, version, length and dictionary). The dictionary is parsed as
/// `ndarray-npy` parses it (`py_literal`), and a header it would read otherwise than this
/// count (a repeated or unknown key, a shape that is not a tuple of integers) is refused:
/// `ndarray-npy` keeps the last of repeated keys, so a count of the first could pass a
/// header whose last shape claims petabytes.
fn claimed_bytes(entry: &mut impl Read) -> Result<(Claim, u64), String> {
    let mut head = [0u8; 8];
    entry
        .read_exact(&mut head)
        .map_err(|_| "not an .npy array (shorter than its magic string)".to_string())?;
    if &head[..6] != b"\x93NUMPY" {
        return Err("not an .npy array (no \\x93NUMPY magic string)".into());
    }
    let (len, length_field) = match head[6] {
        1 => {
            let mut b = [0u8; 2];
            entry.read_exact(&mut b).map_err(|e| e.to_string())?;
            (usize::from(u16::from_le_bytes(b)), 2)
        }
        2 | 3 => {
            let mut b = [0u8; 4];
            entry.read_exact(&mut b).map_err(|e| e.to_string())?;
            (u32::from_le_bytes(b) as usize, 4)
        }
        v => return Err(format!(".npy format version {v}, not 1, 2 or 3")),
    };
    if len > MAX_HEADER_BYTES {
        return Err(format!("an .npy header of {len} bytes"));
    }
    let mut header = vec![0u8; len];
    entry
        .read_exact(&mut header)
        .map_err(|_| "a truncated .npy header".to_string())?;
    let header = String::from_utf8_lossy(&header);
    let claim = parse_header(header.trim_end())?;
    Ok((claim, (8 + length_field + len) as u64))
}

/// What an `.npy` header claims: the bytes of data the entry must hold (elements times the
/// type descriptor's item size), and the bytes `ndarray-npy` allocates for it before it checks
/// the type (elements times 8: every array imitgym reads is of `f64`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Claim {
    data: u64,
    allocation: u64,
}

/// [`Claim`] of an `.npy` header dictionary (the text after the length field, without its
/// newline).
fn parse_header(text: &str) -> Result<Claim, String> {
    use py_literal::Value;
    let Ok(Value::Dict(entries)) = text.parse::<Value>() else {
        return Err("an .npy header that is not a Python dictionary".into());
    };
    let (mut descr, mut shape, mut order) = (None, None, None);
    for (key, value) in entries {
        let Value::String(key) = key else {
            return Err("an .npy header with a key that is not a string".into());
        };
        let slot = match key.as_str() {
            "descr" => &mut descr,
            "shape" => &mut shape,
            "fortran_order" => &mut order,
            other => return Err(format!("an .npy header with the unknown key `{other}`")),
        };
        if slot.replace(value).is_some() {
            return Err(format!("an .npy header with the key `{key}` twice"));
        }
    }
    let (Some(descr), Some(shape), Some(_)) = (descr, shape, order) else {
        return Err("an .npy header without its descr, fortran_order and shape".into());
    };
    let Value::Tuple(dims) = shape else {
        return Err("an .npy header whose shape is not a tuple".into());
    };
    let mut elements: u64 = 1;
    for dim in &dims {
        let d = match dim {
            Value::Integer(i) => i.to_string().parse::<u64>().ok(),
            _ => None,
        }
        .ok_or_else(|| format!("an .npy shape ({dims:?}) of other than non-negative integers"))?;
        elements = elements
            .checked_mul(d)
            .ok_or_else(|| format!("an .npy shape ({dims:?}) too large to count"))?;
    }
    // The item size: the digits of a simple descriptor (`'<f8'`: 8), 1 for anything else (a
    // structured type is refused by the typed read that follows).
    let item: u64 = match &descr {
        Value::String(d) => d
            .chars()
            .skip_while(|c| !c.is_ascii_digit())
            .take_while(char::is_ascii_digit)
            .collect::<String>()
            .parse()
            .unwrap_or(1),
        _ => 1,
    }
    .max(1);
    let too_large = || format!("an .npy shape ({dims:?}) too large to count");
    Ok(Claim {
        data: elements.checked_mul(item).ok_or_else(too_large)?,
        allocation: elements
            .checked_mul(std::mem::size_of::<f64>() as u64)
            .ok_or_else(too_large)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Cursor, Write};

    fn npz(entries: &[(&str, Vec<u8>)]) -> Vec<u8> {
        let mut out = Cursor::new(Vec::new());
        {
            let mut w = zip::ZipWriter::new(&mut out);
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Stored);
            for (name, bytes) in entries {
                w.start_file(*name, opts).unwrap();
                w.write_all(bytes).unwrap();
            }
            w.finish().unwrap();
        }
        out.into_inner()
    }

    fn npy(header: &str, data: &[u8]) -> Vec<u8> {
        let mut h = header.to_string();
        while !(10 + h.len() + 1).is_multiple_of(64) {
            h.push(' ');
        }
        h.push('\n');
        let mut v = b"\x93NUMPY\x01\x00".to_vec();
        v.extend((h.len() as u16).to_le_bytes());
        v.extend(h.as_bytes());
        v.extend(data);
        v
    }

    /// The error of a file that must be refused.
    fn refused(bytes: Vec<u8>) -> (Option<String>, String) {
        match open_npz(Cursor::new(bytes)) {
            Ok(_) => panic!("opened"),
            Err(e) => e,
        }
    }

    #[test]
    fn an_honest_array_opens_and_a_lying_or_huge_shape_is_refused_before_any_allocation() {
        let ok = npz(&[(
            "a.npy",
            npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 1), }",
                &[0; 16],
            ),
        )]);
        let mut r = open_npz(Cursor::new(ok)).unwrap();
        let a: ndarray::Array2<f64> = r.by_name("a").unwrap();
        assert_eq!(a.dim(), (2, 1));
        let lying = npz(&[(
            "a.npy",
            npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 8), }",
                &[0; 16],
            ),
        )]);
        let (key, why) = refused(lying);
        assert_eq!(key.as_deref(), Some("a"));
        assert!(why.contains("claims 128 bytes"), "{why}");
        let huge = npz(&[(
            "a.npy",
            npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (1000000, 1000000), }",
                &[],
            ),
        )]);
        let (_, why) = refused(huge);
        assert!(why.contains("more than the"), "{why}");
        let overflow = npz(&[(
            "a.npy",
            npy(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999, 99999999999), }",
                &[],
            ),
        )]);
        assert!(refused(overflow).1.contains("too large"));
        // ndarray-npy keeps the last of repeated keys: a first shape of nothing does not let a
        // second of petabytes through, nor does a shape hidden in the descriptor's text; an
        // unknown key is refused; one-byte items claim their data's bytes but allocate eight
        // each before the type check: counted at eight.
        for (header, data, says) in [
            (
                "{'descr': '<f8', 'fortran_order': False, 'shape': (0, 8), \
                 'shape': (100000000000000, 8), }",
                &[][..],
                "`shape` twice",
            ),
            (
                "{'descr': \"'shape': (1,)\", 'fortran_order': False, \
                 'shape': (100000000000000, 8), }",
                &[],
                "more than the",
            ),
            (
                "{'descr': '<f8', 'fortran_order': False, 'shape': (2,), 'x': 1, }",
                &[0; 16],
                "unknown key `x`",
            ),
            (
                "{'descr': '|u1', 'fortran_order': False, 'shape': (268435456,), }",
                &[],
                "claims 2147483648 bytes",
            ),
        ] {
            let why = refused(npz(&[("a.npy", npy(header, data))])).1;
            assert!(why.contains(says), "{header}: {why}");
        }
        assert!(open_npz(Cursor::new(b"not a zip".to_vec())).is_err());
    }
}
