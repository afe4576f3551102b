//! Writing demonstrations to a `.npz` readable by numpy (`numpy.load`).

use std::fs::File;
use std::path::Path;

use ndarray::{Array1, Array2};
use ndarray_npy::NpzWriter;

use crate::EnvError;
use crate::observed::{DemonstrationTruth, ObservedDemonstration};

/// Writes demonstrations to `path` as a `.npz`: for manipulation demonstration i,
/// `demo{i}_box_time`, `_box_pos`, `_box_vel`, `_box_acc` (T×3×3, 60 Hz), `_joint_time`,
/// `_joint_pos`, `_joint_vel`, `_joint_acc` (T×30, 100 Hz), `_hand_pos`, `_hand_vel`,
/// `_hand_acc` (T×2×3), `_contacts` (T×2×3, uint8) and `_events` (one row per hit: start, end,
/// box, direction 1..8, hand 0 right / 1 left, closer 0/1, dx, dy); for gesture demonstration
/// i, `demo{i}_gesture_time` (T) and `demo{i}_gesture_joints` (T×4: R_SFE, R_SAA, R_HR, R_EB,
/// with sensor noise). With `truth`, also `demo{i}_pushes` (what the demonstrator did: box,
/// direction, hand, closer) and for gestures `demo{i}_letter` (the letter, one byte). And
/// `meta` (UTF-8 bytes of `meta_json`). Written to a temporary file, then renamed.
pub fn write_npz(
    path: &Path,
    demos: &[ObservedDemonstration],
    truth: Option<&[DemonstrationTruth]>,
    meta_json: &str,
) -> Result<(), EnvError> {
    let err = |e: &dyn std::fmt::Display| EnvError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let mut target = imitgym_sim::AtomicFile::create(path).map_err(|e| err(&e))?;
    let result = (|| -> Result<File, EnvError> {
        let mut npz = NpzWriter::new(target.take_file());
        let add_err = |e: ndarray_npy::WriteNpzError| err(&e);
        for (i, d) in demos.iter().enumerate() {
            let p = |s: &str| format!("demo{i}_{s}");
            match d {
                ObservedDemonstration::Gesture { time, joints } => {
                    npz.add_array(p("gesture_time"), time).map_err(add_err)?;
                    npz.add_array(p("gesture_joints"), joints)
                        .map_err(add_err)?;
                }
                ObservedDemonstration::Manipulation {
                    recording: r,
                    events: evs,
                } => {
                    npz.add_array(p("box_time"), &r.box_time).map_err(add_err)?;
                    npz.add_array(p("box_pos"), &r.box_pos).map_err(add_err)?;
                    npz.add_array(p("box_vel"), &r.box_vel).map_err(add_err)?;
                    npz.add_array(p("box_acc"), &r.box_acc).map_err(add_err)?;
                    npz.add_array(p("joint_time"), &r.joint_time)
                        .map_err(add_err)?;
                    npz.add_array(p("joint_pos"), &r.joint_pos)
                        .map_err(add_err)?;
                    npz.add_array(p("joint_vel"), &r.joint_vel)
                        .map_err(add_err)?;
                    npz.add_array(p("joint_acc"), &r.joint_acc)
                        .map_err(add_err)?;
                    npz.add_array(p("hand_pos"), &r.hand_pos).map_err(add_err)?;
                    npz.add_array(p("hand_vel"), &r.hand_vel).map_err(add_err)?;
                    npz.add_array(p("hand_acc"), &r.hand_acc).map_err(add_err)?;
                    npz.add_array(p("contacts"), &r.contacts.mapv(u8::from))
                        .map_err(add_err)?;
                    let mut events = Array2::<f64>::zeros((evs.len(), 8));
                    for (k, e) in evs.iter().enumerate() {
                        let row = [
                            e.start,
                            e.end,
                            e.box_index as f64,
                            f64::from(e.direction.number()),
                            e.hand.index() as f64,
                            f64::from(u8::from(e.closer)),
                            e.displacement[0],
                            e.displacement[1],
                        ];
                        events.row_mut(k).assign(&Array1::from(row.to_vec()));
                    }
                    npz.add_array(p("events"), &events).map_err(add_err)?;
                }
            }
            let Some(t) = truth.and_then(|t| t.get(i)) else {
                continue;
            };
            if let Some(g) = &t.gesture {
                npz.add_array(p("letter"), &Array1::from(vec![g.letter.as_char() as u8]))
                    .map_err(add_err)?;
            } else {
                let mut pushes = Array2::<i64>::zeros((t.pushes.len(), 4));
                for (k, q) in t.pushes.iter().enumerate() {
                    let row = [
                        q.box_index as i64,
                        i64::from(q.direction.number()),
                        q.hand.index() as i64,
                        i64::from(q.closer),
                    ];
                    pushes.row_mut(k).assign(&Array1::from(row.to_vec()));
                }
                npz.add_array(p("pushes"), &pushes).map_err(add_err)?;
            }
        }
        npz.add_array("meta", &Array1::from(meta_json.as_bytes().to_vec()))
            .map_err(|e| err(&e))?;
        npz.finish().map_err(|e| err(&e))
    })();
    // On an error `target` drops uncommitted and removes its temporary file.
    target.commit_file(result?).map(|_| ()).map_err(|e| err(&e))
}
