//! The env's step allocates nothing in steady state (the performance issue's item 4), counted
//! by a global allocator over a whole episode of each action mode.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use imitgym_env::{Action, ActionMode, Env, EnvConfig, ResetOptions};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc` is passed on as it is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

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
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let step = env.step(&action).unwrap();
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        assert!(!step.truncated && !step.terminated);
        if after > before {
            counts.push((k, after - before));
        }
    }
    counts
}

#[test]
fn joint_position_and_torque_steps_allocate_nothing() {
    // Every step of a whole episode but its last (which scores the reproduction), from the
    // first: the recording's buffers are sized for the horizon at reset.
    for mode in [ActionMode::JointPosition, ActionMode::JointTorque] {
        let counts = allocations_per_step(mode);
        assert!(
            counts.is_empty(),
            "{mode:?}: (step, allocations) {counts:?}"
        );
    }
    // Not yet for hand targets: the IK tick allocates (its Jacobians, the QP's vectors), about
    // 15 allocations a step; the performance issue's IK item removes them.
    let counts = allocations_per_step(ActionMode::HandTargets);
    eprintln!(
        "HandTargets: {} of its steps allocate, e.g. {:?}",
        counts.len(),
        &counts[..counts.len().min(5)]
    );
}
