//! Cross-crate end-to-end tests live in `tests/tests/`; this library holds what they share
//! with the helper programs in `src/bin/`.

/// The contents of generation `generation` of the interrupted-writes test's file: a header
/// line naming the generation and the length, then `len` bytes of a pattern of the
/// generation, so that a reader can tell a whole file from a truncated or mixed one.
pub fn generation_file(generation: u64, len: usize) -> Vec<u8> {
    let mut v = format!("imitgym generation {generation} length {len}\n").into_bytes();
    v.extend((0..len).map(|i| pattern_byte(generation, i)));
    v
}

fn pattern_byte(generation: u64, i: usize) -> u8 {
    (generation as usize)
        .wrapping_mul(31)
        .wrapping_add(i / 4096) as u8
}

/// The generation of `bytes` when they are one whole [`generation_file`], else why not.
pub fn whole_generation(bytes: &[u8]) -> Result<u64, String> {
    let end = bytes
        .iter()
        .position(|&b| b == b'\n')
        .ok_or("no header line")?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "a header that is not text")?;
    let words: Vec<&str> = header.split(' ').collect();
    let (generation, len) = match words.as_slice() {
        ["imitgym", "generation", g, "length", n] => (
            g.parse::<u64>().map_err(|_| "a bad generation")?,
            n.parse::<usize>().map_err(|_| "a bad length")?,
        ),
        _ => return Err(format!("header `{header}`")),
    };
    let body = &bytes[end + 1..];
    if body.len() != len {
        return Err(format!(
            "generation {generation}: {} bytes of {len} (truncated)",
            body.len()
        ));
    }
    if let Some(i) = (0..len).find(|&i| body[i] != pattern_byte(generation, i)) {
        return Err(format!(
            "generation {generation}: byte {i} of another write"
        ));
    }
    Ok(generation)
}

/// The test fixtures directory (`tests/fixtures`: the test robots and their meshes).
pub fn fixtures() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures")
}

/// A hand at `link` with `offset` (m, in the link's frame), moved by its whole chain.
pub fn hand(link: &str, offset: [f64; 3]) -> imitgym_robot::HandSpec {
    imitgym_robot::HandSpec {
        link: link.into(),
        offset,
        joints: None,
    }
}

/// SplitMix64 in [0, 1): reproducible configurations without a rand dependency.
pub fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}
