//! `imitgym bench ...`: measurements printed as one JSON object.

use std::io::Write;
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};
use serde_json::Value;

pub mod agents;
pub mod all;
pub mod env;
pub mod hmm;
pub mod ik;
pub mod robot;
pub mod step;

/// The Python interpreter the benchmarks compare against (mink, hmmlearn): `$IMITGYM_PYTHON`,
/// or `python3` from the `PATH`.
pub fn python() -> String {
    std::env::var("IMITGYM_PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Runs `script` under [`python()`] with `input` as JSON on its stdin and returns the JSON it
/// prints; `Err(reason)`, for the benchmark's report, if it cannot be started, fails (the last
/// line of its stderr, after `hint`: what the interpreter needs) or prints no JSON.
pub fn run_script(script: &str, input: &Value, hint: &str) -> std::result::Result<Value, String> {
    let python = python();
    let run = || -> Result<Value> {
        let mut child = Command::new(&python)
            .arg(script)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .with_context(|| format!("{python} could not be started"))?;
        child
            .stdin
            .take()
            .with_context(|| format!("stdin of {python} {script}"))?
            .write_all(input.to_string().as_bytes())?;
        let out = child.wait_with_output()?;
        if !out.status.success() {
            let err = String::from_utf8_lossy(&out.stderr);
            bail!(
                "{python} {script} exited with {} ({hint}): {}",
                out.status,
                err.lines().last().unwrap_or("").trim()
            );
        }
        serde_json::from_slice(&out.stdout).with_context(|| format!("parsing {script}'s JSON"))
    };
    run().map_err(|e| format!("{e:#}"))
}
