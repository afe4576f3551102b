//! The paper's pseudo-inverse (its footnote 1) against the QP, on the pushes an imitator plans
//! with the demonstrator's planner: from each slot centre and each reserved-region centre, in
//! every direction, with either hand. The pseudo-inverse keeps no joint limit: this measures
//! how many of its plans leave the joint ranges and by how much (the paper's agent with
//! `-pinv` clamps such targets into the ranges, so its reach then falls short).
//!
//! `cargo test --release -p imitgym-env --test integration ik_methods:: -- --nocapture` prints the counts.

use imitgym_env::Demonstrator;
use imitgym_env::direction::Direction;
use imitgym_env::layout::slot_centres;
use imitgym_sim::{Hand, IkMethod, REST_POSTURE, Scene};

/// Box centres: the four slot centres and two points of the reserved regions, beyond the
/// slots and in a far corner.
fn positions() -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = slot_centres().to_vec();
    p.extend([[0.6, 0.0], [0.46, 0.3]]);
    p
}

#[test]
fn the_pseudo_inverse_leaves_the_joint_ranges_where_the_qp_does_not() {
    let scene = Scene::builtin().unwrap();
    let z = scene.layout().table_height + scene.layout().boxes[0].half_size;
    let mut counts = Vec::new();
    for method in [IkMethod::Qp, IkMethod::PseudoInverse] {
        let mut demonstrator = Demonstrator::with_ik(&scene, method).unwrap();
        let (mut planned, mut outside, mut worst, mut tried) = (0, 0, 0.0f64, 0);
        for p in positions() {
            for d in Direction::ALL {
                for hand in Hand::BOTH {
                    tried += 1;
                    demonstrator.forget();
                    let plan = demonstrator
                        .plan_push_and_return(&REST_POSTURE, [p[0], p[1], z], d, hand)
                        .unwrap();
                    if plan.is_some() {
                        planned += 1;
                        let v = demonstrator.planned_limit_violation();
                        if v > 1e-6 {
                            outside += 1;
                        }
                        worst = worst.max(v);
                    }
                }
            }
        }
        println!(
            "{}: {planned} of {tried} pushes planned, {outside} of them leave the joint ranges \
             (worst by {worst:.3} rad)",
            method.name()
        );
        counts.push((planned, outside, worst));
    }
    let (qp, pinv) = (counts[0], counts[1]);
    assert_eq!(qp.1, 0, "the QP keeps the joint limits");
    assert_eq!(qp.2, 0.0);
    assert!(pinv.0 > 0, "the pseudo-inverse plans pushes");
    assert!(pinv.1 > 0, "and some of them leave the joint ranges");
}
