//! Determinism across processes and machines: digests of the demonstrations and of a
//! fixed-action rollout, for two seeds of every task, against `tests/golden/digests.json`.
//! Regenerate (after a deliberate change of the physics, the demonstrator or the toolchain)
//! with `UPDATE_GOLDEN=1 cargo test -p imitgym-tests --test integration golden_rollouts::`.

use std::collections::BTreeMap;

use imitgym_env::{Action, Env, EnvConfig, ResetOptions, TaskSpec};

const SEEDS: [u64; 2] = [1, 2];
/// Control steps of the fixed-action rollout.
const STEPS: usize = 150;

fn fnv(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

fn digests() -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for task in TaskSpec::builtin_ids() {
        let mut env = Env::new(&EnvConfig::new(task)).unwrap();
        for seed in SEEDS {
            let (_, observed) = env.reset(Some(seed), ResetOptions::default()).unwrap();
            // serde_json writes every f64 in its shortest round-trip form: equal text is equal
            // bits.
            let demos = serde_json::to_string(&observed.demonstrations).unwrap();
            for k in 0..STEPS {
                let mut a = vec![0.0; 30];
                a[3] = (k as f64 * 0.03).sin() * 0.6;
                a[6] = (k as f64 * 0.05).cos() * 0.4;
                a[13] = -0.3;
                env.step(&Action::JointPosition(a)).unwrap();
            }
            out.insert(
                format!("{task}/{seed}"),
                format!(
                    "demonstrations {:016x} rollout {:016x}",
                    fnv(demos.as_bytes()),
                    env.simulation().state().digest()
                ),
            );
        }
    }
    out
}

#[test]
fn digests_match_the_golden_file() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/digests.json");
    let now = digests();
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        let text = serde_json::to_string_pretty(&now).unwrap() + "\n";
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text).unwrap();
        std::fs::rename(&tmp, &path).unwrap();
        return;
    }
    let golden: BTreeMap<String, String> = serde_json::from_str(
        &std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDEN=1 makes it)", path.display())),
    )
    .unwrap();
    assert_eq!(
        golden.keys().collect::<Vec<_>>(),
        now.keys().collect::<Vec<_>>()
    );
    let differ: Vec<_> = now
        .iter()
        .filter(|(k, v)| golden.get(*k) != Some(*v))
        .map(|(k, v)| format!("{k}: now {v}, golden {}", golden[k]))
        .collect();
    assert!(
        differ.is_empty(),
        "not bit-identical to the golden file:\n{}",
        differ.join("\n")
    );
}
