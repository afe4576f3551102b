//! The gesture-recording reader on any bytes: labelled examples or a typed `DatasetError`,
//! never a panic, never an allocation larger than `MAX_NPZ_ARRAY_BYTES`.
#![no_main]

use std::io::Cursor;
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ =
        imitgym_agents::paper::dataset::read_gesture_from(Cursor::new(data), Path::new("fuzz.npz"));
});
