//! The `imitgym` binary: render writes a real picture, bad input is a clear error.

use std::process::Command;

fn imitgym() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imitgym"))
}

#[test]
fn render_writes_a_640x480_png_with_robot_table_and_the_three_box_colours() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("scene.png");
    let st = imitgym()
        .args([
            "render", "--camera", "overview", "--width", "640", "--height", "480", "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (640, 480));
    let count = |f: &dyn Fn(f32, f32, f32) -> bool| {
        img.pixels()
            .filter(|p| {
                let [r, g, b] = p.0.map(|c| c as f32 / 255.0);
                f(r, g, b)
            })
            .count()
    };
    let green = count(&|r, g, b| g > 0.35 && g > 1.8 * r && g > 1.8 * b);
    let pink = count(&|r, g, b| r > 0.5 && b > 0.3 && r > 1.4 * g && b > 1.2 * g && r > b);
    let blue = count(&|r, g, b| b > 0.4 && b > 2.0 * r && b > 1.5 * g);
    let wood = count(&|r, g, b| r > 0.2 && r > 1.2 * g && g > 1.15 * b && r < 0.9);
    let grey =
        count(&|r, g, b| r > 0.45 && (r - g).abs() < 0.05 && (g - b).abs() < 0.08 && b >= r - 0.02);
    assert!(
        green > 150 && pink > 150 && blue > 150,
        "green {green} pink {pink} blue {blue}"
    );
    assert!(wood > 5000 && grey > 5000, "table {wood} robot {grey}");
    // No temporary file is left beside the output.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn bad_requests_fail_with_a_message_not_a_panic() {
    let out = imitgym()
        .args(["render", "--camera", "nosuchcamera", "--out", "/tmp/x.png"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("camera named `nosuchcamera`"), "{err}");
    assert!(!err.contains("panicked"));
    let out = imitgym()
        .args(["render", "--scene", "/nonexistent.xml"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent.xml"));
    let out = imitgym()
        .args(["render", "--width", "99999"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("frame size"));
}

#[test]
fn bench_agents_prints_the_report_json() {
    let out = imitgym()
        .args([
            "bench",
            "agents",
            "--tasks",
            "box-goal",
            "--agents",
            "oracle,do-nothing",
            "--trials",
            "1",
            "--seed",
            "5",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["seed"], 5);
    assert_eq!(v["trials"], 1);
    let agents = &v["tasks"]["box-goal"]["agents"];
    assert_eq!(agents["oracle"]["privileged"], true);
    assert_eq!(agents["oracle"]["retrieval_error_percent"], 0.0);
    assert_eq!(agents["do-nothing"]["retrieval_error_percent"], 100.0);
    let bad = imitgym()
        .args(["bench", "agents", "--agents", "genius", "--trials", "1"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("unknown agent `genius`") && !err.contains("panicked"),
        "{err}"
    );
}

#[test]
fn discover_finds_the_strategy_of_demonstrate_and_names_what_is_wrong_with_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let npz = dir.path().join("demos.npz");
    let st = imitgym()
        .args(["demonstrate", "--task", "box-goal", "--seed", "3", "--out"])
        .arg(&npz)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let out = imitgym()
        .args(["discover", "--json", "--demos"])
        .arg(&npz)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["demonstrations"], 5);
    assert_eq!(v["strategy"], "s11", "{v}");
    assert_eq!(v["probabilities"]["s11"], 1.0);
    assert!(v["probabilities"]["s21"].as_f64().unwrap() < 1.0);
    // The words, without Rust debug output.
    let words = imitgym()
        .args(["discover", "--demos"])
        .arg(&npz)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&words.stdout);
    assert!(text.contains("strategy s11: move the"), "{text}");
    assert!(!text.contains("Box("), "{text}");
    // A file without events, and one that is not a .npz: errors that say so.
    let empty = dir.path().join("empty.npz");
    {
        let mut w = ndarray_npy::NpzWriter::new(std::fs::File::create(&empty).unwrap());
        w.add_array("other", &ndarray::arr1(&[1.0f64])).unwrap();
        w.finish().unwrap();
    }
    let bad = imitgym()
        .args(["discover", "--demos"])
        .arg(&empty)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("demo0_events") && err.contains("other"),
        "{err}"
    );
    let text_file = dir.path().join("not.npz");
    std::fs::write(&text_file, "hello").unwrap();
    let bad = imitgym()
        .args(["discover", "--demos"])
        .arg(&text_file)
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("not a .npz"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}
