//! The `discover` demonstrations reader on any bytes: events or a typed `EnvError`, never a
//! panic, never an allocation larger than `MAX_NPZ_ARRAY_BYTES` (libFuzzer's `-rss_limit_mb`
//! catches one).
#![no_main]

use std::io::Cursor;
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = imitgym_env::read_events_from(Cursor::new(data), Path::new("fuzz.npz"));
});
