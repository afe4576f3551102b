//! Where MuJoCo's messages go: the `log` crate, installed once by [`init`].

use std::io::Write;
use std::sync::Once;

use mujoco_rs::logging::set_log_handler;
use mujoco_rs::wrappers::mj_logging::{MjLogMessage, MjtLogLevel, MjtLogTopic};

static INIT: Once = Once::new();

/// Installs imitgym's handler for MuJoCo's messages. Idempotent (a [`Once`]); every constructor
/// of this crate that touches MuJoCo ([`Scene`](crate::Scene) loading, [`Simulation::new`],
/// [`MjKinematics`](crate::MjKinematics), the renderer) calls it first, so applications only
/// need to call it themselves if other code in the process uses MuJoCo before imitgym does.
///
/// MuJoCo's default handler prints to stderr and appends to a `MUJOCO_LOG.TXT` in the working
/// directory; a library run thousands of times must do neither. Instead:
///
/// - warnings (such as MuJoCo's "simulation is unstable" on a bad `qacc`) go to
///   `log::warn!` with target `mujoco`. They are still counted in `mjData.warning`, which is
///   what [`Simulation::step`] reports as a [`Divergence`](crate::Divergence);
/// - errors go to `log::error!` with target `mujoco` *and* to stderr: MuJoCo ends the process
///   (exit code 1) once the handler returns, and that must never be silent;
/// - info and debug messages (MuJoCo's timing diagnostics, such as the compile time of every
///   model, and sleep events) go to `log::info!` / `log::debug!` with target
///   `mujoco::time_cmp`, `mujoco::time_stp` or `mujoco::sleep`: a handler other than MuJoCo's
///   own receives them all, so filter them in the `log` backend (e.g.
///   `RUST_LOG=mujoco::time_cmp=off` with `env_logger`).
///
/// [`Simulation::new`]: crate::Simulation::new
/// [`Simulation::step`]: crate::Simulation::step
pub fn init() {
    INIT.call_once(|| {
        // SAFETY: mujoco-rs requires that no other thread uses MuJoCo during this call. Every
        // MuJoCo object in this crate is made by a constructor that calls `init` first, and the
        // `Once` blocks those constructors on other threads until this closure has returned;
        // the docs above ask code that uses mujoco-rs directly to call `init` before it does.
        unsafe { set_log_handler(handle) };
    });
}

/// Leaves MuJoCo's process-wide log handler to the host: after this call, [`init`] installs
/// nothing, and MuJoCo's messages go wherever the process's other MuJoCo user sends them (for
/// the `mujoco` Python package, MuJoCo's own handler: warnings to stderr and `MUJOCO_LOG.TXT`).
///
/// For a library loaded into a process that owns MuJoCo already: imitgym's Python extension
/// shares the `mujoco` wheel's `libmujoco`, and importing it must not change that package's
/// behaviour. Divergence detection does not depend on the handler (it reads `mjData.warning`).
/// Returns whether it took effect (`false`: [`init`] had already installed imitgym's handler).
pub fn defer_to_host() -> bool {
    let mut deferred = false;
    INIT.call_once(|| deferred = true);
    deferred
}

/// The handler: one `log` record per message, and errors also to stderr. Runs on whichever
/// thread MuJoCo warns on and must not panic (it is called across the C boundary).
fn handle(message: &MjLogMessage) {
    let target = match message.topic() {
        MjtLogTopic::mjTOPIC_NONE => "mujoco",
        MjtLogTopic::mjTOPIC_TIME_STP => "mujoco::time_stp",
        MjtLogTopic::mjTOPIC_TIME_CMP => "mujoco::time_cmp",
        MjtLogTopic::mjTOPIC_SLEEP => "mujoco::sleep",
    };
    let level = match message.level() {
        MjtLogLevel::mjLOG_ERROR => log::Level::Error,
        MjtLogLevel::mjLOG_WARNING => log::Level::Warn,
        MjtLogLevel::mjLOG_INFO => log::Level::Info,
        MjtLogLevel::mjLOG_DEBUG => log::Level::Debug,
    };
    // Nothing is formatted for a message no one reads: MuJoCo reports every island that falls
    // asleep or wakes (`mujoco::sleep`), and a step must not allocate (the env's
    // step_allocations test).
    if level != log::Level::Error && !log::log_enabled!(target: target, level) {
        return;
    }
    // mujoco-rs' accessors panic on invalid UTF-8, which only text that a caller passed to
    // MuJoCo can contain (MuJoCo's own is ASCII); catch it, as a panic here would abort.
    let text = std::panic::catch_unwind(|| describe(message))
        .unwrap_or_else(|_| "(a MuJoCo message that is not valid UTF-8)".to_string());
    match message.level() {
        MjtLogLevel::mjLOG_ERROR => {
            log::error!(target: target, "{text}");
            // Ignore a failed write: there is nowhere left to report it, and a panic here
            // would abort instead of exiting.
            let _ = writeln!(
                std::io::stderr(),
                "MuJoCo error (the process exits now): {text}"
            );
        }
        MjtLogLevel::mjLOG_WARNING => log::warn!(target: target, "{text}"),
        MjtLogLevel::mjLOG_INFO => log::info!(target: target, "{text}"),
        MjtLogLevel::mjLOG_DEBUG => log::debug!(target: target, "{text}"),
    }
}

/// `func: subject` and, on the next line, the body, as mujoco-rs' own `log` bridge writes them.
fn describe(message: &MjLogMessage) -> String {
    let func = message.func().unwrap_or_default();
    let body = message.body().unwrap_or_default();
    let sep = if func.is_empty() { "" } else { ": " };
    let nl = if body.is_empty() { "" } else { "\n" };
    format!("{func}{sep}{}{nl}{body}", message.subject())
}
