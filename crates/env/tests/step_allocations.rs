//! The env's step allocates nothing in steady state (the performance issue's item 4), counted
//! by a global allocator over a whole episode of each action mode, and tick by tick for the
//! `hand_targets` mode's IK.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use imitgym_env::{Action, ActionMode, Env, EnvConfig, HandTargetIk, ResetOptions};

struct Counting;

thread_local! {
    /// This thread's allocations: the tests of this file run on threads of their own at once.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    // A thread's last allocations may come after its local storage is gone: not counted.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();

        // SAFETY: the caller's contract for `alloc` is passed on as it is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// Hand targets that sweep the table in front of the robot and back over the episode, so
/// that the IK's ticks meet its velocity limits, its joint limits and free motion (each hand
/// along its own loop; `k` the control step).
fn sweeping_targets(k: usize) -> Action {
    let t = k as f64 * 0.01;
    let (s, c) = ((1.3 * t).sin(), (0.7 * t).cos());
    Action::HandTargets(
        [
            [0.3 + 0.25 * s, -0.25 + 0.2 * c, 1.0 + 0.15 * s * c],
            [0.35 - 0.2 * c, 0.25 + 0.25 * s, 1.05 - 0.1 * s],
        ]
        .into(),
    )
}

fn allocations_per_step(mode: ActionMode) -> Vec<(usize, usize)> {
    let mut config = EnvConfig::new("box-goal");
    config.action_mode = mode;
    let mut env = Env::new(&config).unwrap();
    env.reset(Some(3), ResetOptions::default()).unwrap();
    let action = match mode {
        ActionMode::JointPosition => Action::JointPosition(vec![0.1; 30]),
        ActionMode::JointTorque => Action::JointTorque(vec![0.0; 30]),
        ActionMode::HandTargets => {
            Action::HandTargets([[0.3, -0.2, 1.05], [0.3, 0.2, 1.05]].into())
        }
    };
    let mut counts = Vec::new();
    for k in 0..env.horizon() - 1 {
        let swept;
        let action = match mode {
            ActionMode::HandTargets => {
                swept = sweeping_targets(k);
                &swept
            }
            _ => &action,
        };
        let before = allocations();
        let step = env.step(action).unwrap();
        let after = allocations();
        assert!(!step.truncated && !step.terminated);
        if after > before {
            counts.push((k, after - before));
        }
    }
    counts
}

#[test]
fn steps_allocate_nothing_in_steady_state() {
    // Every step of a whole episode but its last (which scores the reproduction), from the
    // first: the recording's buffers are sized for the horizon at reset.
    for mode in [ActionMode::JointPosition, ActionMode::JointTorque] {
        let counts = allocations_per_step(mode);
        assert!(
            counts.is_empty(),
            "{mode:?}: (step, allocations) {counts:?}"
        );
    }
    // Hand targets: the IK tick's buffers are sized on its first tick, and Clarabel's on the
    // first two ticks it solves (the solver is built on the first); the test below tells
    // which ticks those are.
    let counts = allocations_per_step(ActionMode::HandTargets);
    eprintln!("HandTargets: (step, allocations) {counts:?}");
    assert!(
        counts.len() <= 3,
        "HandTargets: (step, allocations) {counts:?}"
    );
}

/// Hand targets that jump every 0.3 s between far corners of the reachable space (each hand
/// its own cycle), so that the IK's ticks bind many rows at once and some go to Clarabel.
fn jumping_targets(k: usize) -> [[f64; 3]; 2] {
    let corner = |c: usize, side: f64| {
        [
            [0.05, 0.65][c & 1],
            side * [0.05, 0.6][(c >> 1) & 1],
            [0.75, 1.45][(c >> 2) & 1],
        ]
    };
    let c = k / 30;
    [corner(c % 8, -1.0), corner((c * 3 + 5) % 8, 1.0)]
}

/// What one Clarabel solve allocates once the solver is built: one block. clarabel 0.11.1's
/// timers clear their nested map of sub-timers at every solve (`timers.rs`, `reset`), and
/// the next solve's first sub-timer allocates it again; nothing in the solver's settings turns
/// the timers off.
const CLARABEL_SOLVE_ALLOCATIONS: usize = 1;

/// The `hand_targets` IK alone, tick by tick toward jumping targets: a tick on the active-set
/// fast path allocates nothing but on the first tick (the frames of the hands' sites), and one
/// Clarabel solves allocates [`CLARABEL_SOLVE_ALLOCATIONS`] but on the first two ticks it
/// solves (the solver is built on the first).
#[test]
fn hand_target_ticks_allocate_nothing_after_warm_up() {
    let scene = imitgym_sim::Scene::builtin().unwrap();
    let mut ik = HandTargetIk::new(&scene, None).unwrap();
    let mut q = scene.layout().rest.clone();
    let (mut fast, mut interior, mut clarabel_seen) = (0, 0, 0);
    let mut allocating = Vec::new();
    for k in 0..3000 {
        let targets = jumping_targets(k);
        let before = allocations();
        let next = ik.tick(&q, &targets, 0.01).unwrap();
        let after = allocations();
        let step = ik.last_step().expect("a tick was taken");
        let warm_up = k == 0 || (step.interior_point && clarabel_seen < 2);
        if step.interior_point {
            clarabel_seen += 1;
        }
        let allowed = if step.interior_point {
            CLARABEL_SOLVE_ALLOCATIONS
        } else {
            0
        };
        if after - before > allowed && !warm_up {
            allocating.push((k, step.interior_point, after - before));
        }
        if !warm_up {
            if step.interior_point {
                interior += 1;
            } else {
                fast += 1;
            }
        }
        q.copy_from_slice(&next);
    }
    eprintln!("after warm-up: {fast} fast-path ticks, {interior} Clarabel ticks");
    assert!(
        allocating.is_empty(),
        "(tick, Clarabel's, allocations) {allocating:?}"
    );
    // Both paths were exercised after the warm-up, or the assertion above says little.
    assert!(
        fast > 100 && interior > 10,
        "{fast} fast, {interior} Clarabel"
    );
}
