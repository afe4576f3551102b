//! End to end: planning (QP IK) and a pushing rollout (MuJoCo with contacts) are bit-identical
//! for the same inputs, and differ for different ones.

use imitgym_sim::{Hand, REST_POSTURE, ReachPlanner, Scene, Simulation};

fn push(dy: f64) -> (u64, [f64; 3]) {
    let scene = Scene::builtin().unwrap();
    let mut sim = Simulation::new(&scene);
    let b = sim.box_pose(1).unwrap().pos;
    let pts = [
        [b[0] - 0.1, b[1] + dy, b[2] + 0.1],
        [b[0] - 0.1, b[1] + dy, b[2]],
        [b[0] + 0.1, b[1] + dy, b[2]],
    ];
    let mut planner = ReachPlanner::new(&scene, Hand::Right, true).unwrap();
    let traj = planner.plan(&REST_POSTURE, &pts, 0.6).unwrap();
    traj.follow(&mut sim, 0.2).unwrap();
    (sim.state().digest(), sim.box_pose(1).unwrap().pos)
}

#[test]
fn same_push_same_bits_different_push_different_bits() {
    let (a, pa) = push(0.0);
    let (b, pb) = push(0.0);
    assert_eq!(a, b);
    assert_eq!(pa, pb);
    assert!(pa[0] > 0.45, "the box was pushed forward: {pa:?}");
    let (c, _) = push(0.01);
    assert_ne!(a, c);
}
