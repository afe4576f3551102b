//! The URDF importer on any text: parsing and checking (urdf-rs, then the typed model), then,
//! for a model that passes, the imitator with a hand at its last link, which writes the MJCF.
//! Each step ends in a value or a typed `RobotError`, never a panic. MuJoCo is not called: its
//! compiler is not ours to fuzz. Meshes resolve against a directory that does not exist, so
//! a mesh is a typed error, not a read of the fuzzing machine's files.
#![no_main]

use libfuzzer_sys::fuzz_target;

use imitgym_robot::{HandSpec, Imitator, MeshResolver, Pose, RobotModel};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let meshes = MeshResolver::new("/nonexistent-imitgym-fuzz", &[]);
    let Ok(model) = RobotModel::parse(text, "fuzz.urdf", &meshes) else {
        return;
    };
    let Some(tip) = model.links.last().map(|l| l.name.clone()) else {
        return;
    };
    if let Ok(imitator) = Imitator::new(model, &[HandSpec::at(tip)], Pose::default()) {
        assert!(!imitator.mjcf().is_empty());
    }
});
