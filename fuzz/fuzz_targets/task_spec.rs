//! The task-spec parser on any text: an `Ok` or a typed `EnvError`, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = imitgym_env::TaskSpec::from_toml_str(text, "fuzz.toml");
    }
});
