//! What an unprivileged agent gets carries nothing of the ground truth. (The compile-fail
//! doc-tests of `imitgym_env::observed` show that no field or function leads there.)

use imitgym_env::{Env, EnvConfig, ObservedDemonstration, ResetOptions};

/// Every key of a JSON value, recursively.
fn keys(v: &serde_json::Value, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                out.push(k.clone());
                keys(x, out);
            }
        }
        serde_json::Value::Array(a) => a.iter().for_each(|x| keys(x, out)),
        _ => {}
    }
}

const FORBIDDEN: [&str; 9] = [
    "seed",
    "task",
    "strategy",
    "invariant",
    "pushes",
    "letter",
    "variation",
    "layout",
    "truth",
];

#[test]
fn the_observed_view_carries_no_ground_truth() {
    for task in ["discover", "gesture-letters"] {
        let mut env = Env::new(&EnvConfig::new(task)).unwrap();
        let (first, observed) = env.reset(Some(17), ResetOptions::default()).unwrap();
        let json = serde_json::to_value(&observed).unwrap();
        let mut all = Vec::new();
        keys(&json, &mut all);
        keys(&serde_json::to_value(&first).unwrap(), &mut all);
        for k in &all {
            assert!(
                !FORBIDDEN.contains(&k.as_str()),
                "{task}: the observed view has a key `{k}`"
            );
        }
        // The seed's value appears nowhere either.
        let text = json.to_string();
        assert!(!text.contains("\"17\""));
        let truth = env.ground_truth().unwrap();
        assert_eq!(truth.seed, 17);
        assert_eq!(truth.task, task);
        if task == "gesture-letters" {
            // Only the four noisy channels: they differ from the noise-free recording.
            for (d, t) in observed
                .demonstrations
                .iter()
                .zip(truth.demonstrations.iter())
            {
                let ObservedDemonstration::Gesture { joints, time } = d else {
                    panic!("a gesture episode")
                };
                assert_eq!(joints.ncols(), 4);
                assert_eq!(joints.nrows(), time.len());
                let clean = &t.gesture.as_ref().unwrap().recording.joint_pos;
                let noise: f64 = (0..joints.nrows())
                    .map(|r| (joints[[r, 0]] - clean[[r, 3]]).abs())
                    .sum::<f64>()
                    / joints.nrows() as f64;
                assert!(noise > 1e-4, "mean |noise| {noise}");
                assert!(d.recording().is_none());
            }
        } else {
            assert!(
                observed
                    .demonstrations
                    .iter()
                    .all(|d| d.recording().is_some())
            );
        }
    }
}
