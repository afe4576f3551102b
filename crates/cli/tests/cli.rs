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
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("camera named `nosuchcamera`"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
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
    // --out naming an existing directory: an error, and no temporary file left beside it.
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("taken")).unwrap();
    let out = imitgym()
        .args(["render", "--width", "64", "--height", "48", "--out"])
        .arg(dir.path().join("taken"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("directory"));
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["taken"], "{names:?}");
    // A directory for --scene is named as such, and MuJoCo writes no log file.
    let dir = tempfile::tempdir().unwrap();
    let out = imitgym()
        .current_dir(dir.path())
        .args(["render", "--scene", "."])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("a directory, not an MJCF file"), "{err}");
    assert!(!dir.path().join("MUJOCO_LOG.TXT").exists());
    // demo refuses a renderer it cannot use before any work, and leaves no directory.
    let out = imitgym()
        .current_dir(dir.path())
        .env("IMITGYM_GL", "vulkan")
        .args(["demo", "--out", "demo_out", "--task", "box-goal"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("IMITGYM_GL"));
    assert!(!dir.path().join("demo_out").exists());
    let out = imitgym()
        .current_dir(dir.path())
        .args(["demo", "--out", "demo_out", "--task", "no-such-task"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no-such-task"));
    assert!(!dir.path().join("demo_out").exists());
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
    // The reset seeds of `bench env`: an empty or malformed range is refused before any work.
    for (seeds, says) in [("5..5", "is empty"), ("7", "not a range"), ("a..9", "`a`")] {
        let bad = imitgym()
            .args(["bench", "env", "--seeds", seeds])
            .output()
            .unwrap();
        assert!(!bad.status.success());
        let err = String::from_utf8_lossy(&bad.stderr);
        assert!(
            err.contains("--seeds") && err.contains(says) && !err.contains("panicked"),
            "{seeds}: {err}"
        );
    }
}

/// `bench robot` runs its robots through the env (it broke once unseen: the test arm with its
/// hand point at the tool's root reached no box place and the env refused its task): every
/// robot, the corpus' two meshed arms when the corpus is there (`make test` fetches it), with
/// finite figures. What the figures are is the benchmark's business, not a test's.
#[test]
fn bench_robot_measures_every_robot() {
    let out = imitgym()
        .args(["bench", "robot", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let robots = v["robots"].as_array().unwrap();
    let names: Vec<&str> = robots
        .iter()
        .map(|r| r["robot"].as_str().unwrap())
        .collect();
    let corpus =
        std::env::var_os("IMITGYM_ROBOT_CORPUS").is_some_and(|d| std::path::Path::new(&d).is_dir());
    assert_eq!(robots.len(), if corpus { 5 } else { 3 }, "{names:?}");
    for r in robots {
        for k in [
            "second_load_ms",
            "env_steps_per_s",
            "env_ratio_to_db_humanoid",
        ] {
            let x = r[k].as_f64().unwrap_or(f64::NAN);
            assert!(x.is_finite() && x > 0.0, "{}: {k} = {x}", r["robot"]);
        }
    }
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

#[test]
fn table1_pools_the_report_by_level_beside_the_papers_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("table1.json");
    let out = imitgym()
        .args([
            "table1",
            "--tasks",
            "box-goal",
            "--agents",
            "paper,do-nothing",
            "--trials",
            "1",
            "--ik",
            "both",
            "--out",
        ])
        .arg(&json)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The paper's row of level 1 and the measured columns beside it.
    assert!(stdout.contains("| 1 | 10 | 0.0 |"), "{stdout}");
    assert!(
        stdout.contains("paper: reproduction / retrieval (%)"),
        "{stdout}"
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    assert_eq!(v["trials"], 1);
    assert_eq!(v["tasks"]["box-goal"]["level"], 1);
    // The paper's own figures beside the measured ones.
    assert_eq!(v["paper"][0]["level"], 1);
    assert_eq!(v["paper"][0]["robot_learning_percent"], "10");
    assert_eq!(v["paper"][3]["simulation_retrieval_percent"], 0.0);
    let level1 = &v["levels"][0];
    assert_eq!(level1["paper"]["level"], 1);
    assert_eq!(level1["agents"]["paper"]["episodes"], 1);
    assert_eq!(level1["agents"]["paper"]["retrieval_error_percent"], 0.0);
    assert_eq!(
        level1["agents"]["do-nothing"]["retrieval_error_percent"],
        100.0
    );
    // --ik both: the paper's agent with the pseudo-inverse beside it, the others once.
    assert_eq!(level1["agents"]["paper-pinv"]["episodes"], 1);
    assert_eq!(
        level1["agents"]["paper-pinv"]["retrieval_error_percent"],
        0.0
    );
    assert_eq!(level1["agents"].as_object().unwrap().len(), 3);
    assert!(v["levels"][3]["agents"].as_object().unwrap().is_empty());
}

/// Writes `examples` (label, time, T × C values) as `<label>/<index>` and `/t` arrays.
fn write_gestures(path: &std::path::Path, examples: &[(&str, Vec<f64>, ndarray::Array2<f64>)]) {
    let mut npz = ndarray_npy::NpzWriter::new(std::fs::File::create(path).unwrap());
    let mut count = std::collections::HashMap::new();
    for (label, t, x) in examples {
        let k = count.entry(*label).or_insert(0);
        npz.add_array(format!("{label}/{k}"), x).unwrap();
        npz.add_array(format!("{label}/{k}/t"), &ndarray::Array1::from(t.clone()))
            .unwrap();
        *k += 1;
    }
    npz.finish().unwrap();
}

/// Two channels drawing `shape` (a rise-and-fall or a ramp) over 1.5 s at `rate` Hz, from and
/// back to rest, scaled by `amp`.
fn stroke(shape: &str, rate: f64, amp: f64) -> (Vec<f64>, ndarray::Array2<f64>) {
    let n = (2.5 * rate) as usize;
    let t: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
    let x = ndarray::Array2::from_shape_fn((n, 2), |(k, c)| {
        let s = ((t[k] - 0.5) / 1.5).clamp(0.0, 1.0);
        let phase = std::f64::consts::PI * s;
        amp * match (shape, c) {
            ("hump", 0) => phase.sin(),
            ("hump", _) => 0.5 * (1.0 - phase.cos()),
            (_, 0) => (2.0 * phase).sin(),
            _ => -0.5 * (1.0 - (2.0 * phase).cos()),
        }
    });
    (t, x)
}

#[test]
fn gestures_fit_and_recognise_a_users_recordings() {
    let dir = tempfile::tempdir().unwrap();
    let (train, test, models) = (
        dir.path().join("train.npz"),
        dir.path().join("test.npz"),
        dir.path().join("models.json"),
    );
    let ex = |shape: &'static str, rate: f64, amp: f64| {
        let (t, x) = stroke(shape, rate, amp);
        (if shape == "hump" { "hump" } else { "wave" }, t, x)
    };
    write_gestures(
        &train,
        &[
            ex("hump", 100.0, 0.8),
            ex("hump", 100.0, 0.9),
            ex("hump", 100.0, 1.0),
            ex("wave", 100.0, 0.8),
            ex("wave", 100.0, 0.9),
            ex("wave", 100.0, 1.0),
        ],
    );
    // Held out: other amplitudes, recorded at other rates.
    write_gestures(&test, &[ex("hump", 50.0, 0.85), ex("wave", 200.0, 0.95)]);
    let fit = imitgym()
        .args(["gestures", "fit", "--train"])
        .arg(&train)
        .arg("--out")
        .arg(&models)
        .output()
        .unwrap();
    assert!(
        fit.status.success(),
        "{}",
        String::from_utf8_lossy(&fit.stderr)
    );
    let out = imitgym()
        .args(["gestures", "recognise", "--json", "--models"])
        .arg(&models)
        .arg("--test")
        .arg(&test)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["accuracy"], 1.0, "{v:#}");
    assert_eq!(v["examples"][0]["key"], "hump/0");
    assert_eq!(v["examples"][0]["recognised"], "hump");
    assert!(
        v["examples"][1]["scores"]["hump"].as_f64().unwrap() < -0.3,
        "{v:#}"
    );
    // Bad input: a label with one example, and a file that is not a models file.
    write_gestures(&train, &[ex("hump", 100.0, 0.8)]);
    let bad = imitgym()
        .args(["gestures", "fit", "--train"])
        .arg(&train)
        .arg("--out")
        .arg(dir.path().join("m2.json"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success());
    assert!(
        err.contains("`hump/0`") && err.contains("at least 2") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!dir.path().join("m2.json").exists());
    let bad = imitgym()
        .args(["gestures", "recognise", "--models"])
        .arg(&test)
        .arg("--test")
        .arg(&test)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success() && err.contains("models"), "{err}");
}

/// Pixels of a PNG that are not (near) white, that are the reproduction's red, and that are
/// dark (text, axes).
fn png_census(path: &std::path::Path) -> (u32, u32, usize, usize, usize) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let (w, h) = img.dimensions();
    let ink = img
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c < 235))
        .count();
    let red = img
        .pixels()
        .filter(|p| p.0[0] > 170 && p.0[1] < 80 && p.0[2] < 80)
        .count();
    let dark = img.pixels().filter(|p| p.0.iter().all(|&c| c < 80)).count();
    (w, h, ink, red, dark)
}

#[test]
fn report_writes_every_figure_as_a_non_trivial_png_and_an_index() {
    let dir = tempfile::tempdir().unwrap();
    let out = imitgym()
        .args([
            "report",
            "--task",
            "box-goal",
            "--seed",
            "3",
            "--trials",
            "1",
            "--tasks",
            "box-goal",
            "--agents",
            "paper,do-nothing",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    for (name, red_expected) in [
        ("fig6_A.png", true),
        ("fig7_strategies.png", false),
        ("fig8_noise.png", true),
        ("fig9_letters.png", true),
    ] {
        let path = dir.path().join(name);
        let (w, h, ink, red, dark) = png_census(&path);
        let share = ink as f64 / (w * h) as f64;
        println!(
            "{name}: {w}x{h}, {:.1} % ink, {red} red, {dark} dark",
            100.0 * share
        );
        assert!(w >= 800 && h >= 500, "{name}: {w}x{h}");
        // Drawn on, but not a filled block: axes, text and series.
        assert!((0.03..0.7).contains(&share), "{name}: {share}");
        assert!(dark > 2000, "{name}: {dark} dark pixels (text, axes)");
        if red_expected {
            assert!(
                red > 1000,
                "{name}: the reproduction (red) has {red} pixels"
            );
        }
    }
    let index = std::fs::read_to_string(dir.path().join("index.md")).unwrap();
    for link in [
        "(fig6_A.png)",
        "(fig7_strategies.png)",
        "(fig8_noise.png)",
        "(fig9_letters.png)",
        "| 1 | 10 | 0.0 |",
    ] {
        assert!(index.contains(link), "index.md lacks {link}:\n{index}");
    }
    let data: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("figures.json")).unwrap()).unwrap();
    let letters = data["fig6_fig9_letters"].as_array().unwrap();
    assert_eq!(letters.len(), 4, "A-D");
    for l in letters {
        assert_eq!(l["demonstrations"].as_array().unwrap().len(), 4);
        assert_eq!(l["points"].as_array().unwrap().len(), 8, "N + 1 = 8 points");
        assert!(l["reproduction"]["hand"].as_array().unwrap().len() > 100);
        let e = l["error_percent"].as_f64().unwrap();
        assert!(e < 15.0, "{}: reproduction {e} % off", l["letter"]);
    }
    assert_eq!(data["fig8_noise"]["points"].as_array().unwrap().len(), 8);
    assert_eq!(data["fig7_strategy"]["discovered"], "s11");
    assert_eq!(data["fig7_strategy"]["truth"], "s11");
    let table: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("table1.json")).unwrap()).unwrap();
    assert_eq!(table["trials"], 1);
}

#[test]
fn report_without_a_font_is_a_clear_error_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = imitgym()
        .env("IMITGYM_FONT", "/nonexistent/font.ttf")
        .args(["report", "--out"])
        .arg(dir.path().join("r"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("/nonexistent/font.ttf") && stderr.contains("IMITGYM_FONT"),
        "{stderr}"
    );
    assert!(!dir.path().join("r").exists(), "nothing is written");
}

#[test]
fn cache_build_info_clear() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = imitgym()
            .env("IMITGYM_CACHE", dir.path())
            .args(args)
            .output()
            .unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned()
                + &String::from_utf8_lossy(&out.stderr),
        )
    };
    let build = ["cache", "build", "--task", "box-goal", "--seeds", "5..7"];
    let (ok, text) = run(&build);
    assert!(ok, "{text}");
    assert!(
        text.contains("2 computed, 0 already cached, 0 failed"),
        "{text}"
    );
    let (ok, text) = run(&build);
    assert!(ok, "{text}");
    assert!(text.contains("0 computed, 2 already cached"), "{text}");
    let (ok, text) = run(&["cache", "info"]);
    assert!(ok && text.contains(": 2 entries"), "{text}");
    let (ok, text) = run(&["cache", "clear"]);
    assert!(ok && text.contains("removed 2 entries"), "{text}");
    let (ok, text) = run(&["cache", "build", "--task", "box-goal", "--seeds", "7..5"]);
    assert!(!ok && text.contains("empty"), "{text}");
    let (ok, text) = run(&[
        "cache",
        "build",
        "--task",
        "no-such-task",
        "--seeds",
        "0..1",
    ]);
    assert!(!ok && text.contains("no-such-task"), "{text}");
    let out = imitgym()
        .env("IMITGYM_CACHE", "off")
        .args(["cache", "info"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("IMITGYM_CACHE"));
}

#[test]
fn robot_check_prints_the_chains_writes_the_mjcf_and_renders_the_robot_at_the_table() {
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures");
    let dir = tempfile::tempdir().unwrap();
    let (mjcf, png) = (dir.path().join("torso2.xml"), dir.path().join("torso2.png"));
    let out = imitgym()
        .args(["robot", "check"])
        .arg(fixtures.join("robots/torso2.urdf"))
        .args([
            "--hands",
            "right_palm@0,0,-0.1,left_palm@0,0,-0.1",
            "--package-path",
        ])
        .arg(&fixtures)
        .arg("--mjcf")
        .arg(&mjcf)
        .arg("--out")
        .arg(&png)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("chain: torso_lift, right_shoulder_pitch"),
        "{text}"
    );
    assert!(!text.contains("warning:"), "{text}");
    assert!(text.contains("(ok)"), "{text}");
    assert!(
        std::fs::read_to_string(&mjcf)
            .unwrap()
            .contains("<motor name=\"torso_lift\"")
    );
    let (w, h, _, _, _) = png_census(&png);
    assert_eq!((w, h), (640, 480));
    // The table and the boxes are there around the robot.
    let img = image::open(&png).unwrap().to_rgb8();
    let green = img
        .pixels()
        .filter(|p| p.0[1] > 90 && p.0[1] as f32 > 1.8 * p.0[0] as f32)
        .count();
    assert!(green > 150, "green box pixels {green}");
}

#[test]
fn soak_drives_every_adversary_without_a_panic_and_reports_memory() {
    let dir = tempfile::tempdir().unwrap();
    // One-second episodes, so that each of the six adversaries has several in a short run.
    let task = dir.path().join("short.toml");
    std::fs::write(
        &task,
        "id = \"short-box-goal\"\nstrategy = \"s11\"\nlevel = 1\ndescription = \"one second\"\nhorizon_s = 1.0\n",
    )
    .unwrap();
    let out = imitgym()
        .args(["soak", "--steps", "1800", "--quiet", "--task"])
        .arg(&task)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["steps"], 1800);
    assert_eq!(v["panics"], 0, "{v}");
    assert_eq!(v["errors"], 0, "{v}");
    let adversaries = v["adversaries"].as_object().unwrap();
    assert_eq!(adversaries.len(), 6);
    let mut divergences = 0;
    for (name, a) in adversaries {
        assert!(a["episodes"].as_u64().unwrap() >= 2, "{name}: {a}");
        assert!(a["steps"].as_u64().unwrap() >= a["episodes"].as_u64().unwrap());
        assert!(a["divergences"].as_u64().unwrap() <= a["episodes"].as_u64().unwrap());
        divergences += a["divergences"].as_u64().unwrap();
    }
    assert_eq!(v["divergences"], divergences);
    for k in ["start", "warm", "end"] {
        assert!(v["rss_kb"][k].as_u64().unwrap() > 10_000, "{v}");
    }
    assert!(v["rss_growth_percent"].is_number());
    assert!(v["steps_per_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn demo_runs_with_an_imitator_from_urdf_and_renders_it() {
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures");
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("demo_arm7");
    let out = imitgym()
        .args(["demo", "--task", "box-goal", "--seed", "2", "--imitator"])
        .arg(fixtures.join("robots/arm7.urdf"))
        .args(["--hands", "tool@0,0,0.08", "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("`arm7` (7 joints, 1 hand) reproduces"),
        "{text}"
    );
    assert!(text.contains("its reproduction: error"), "{text}");
    for name in ["scene.png", "side_by_side_1.png", "reproduction.gif"] {
        let img = image::open(out_dir.join(name)).unwrap().to_rgb8();
        // Pictures of a scene, not of nothing: more than a handful of distinct colours.
        let mut colours: Vec<[u8; 3]> = img.pixels().map(|p| p.0).collect();
        colours.sort_unstable();
        colours.dedup();
        assert!(colours.len() > 50, "{name}: {} colours", colours.len());
    }
    // --hands without --imitator is a usage error.
    let out = imitgym()
        .args(["demo", "--hands", "tool"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("--imitator"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn robot_check_chooses_the_base_pose_with_base_auto() {
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures");
    let out = imitgym()
        .args(["robot", "check"])
        .arg(fixtures.join("robots/arm7.urdf"))
        .args(["--hands", "tool@0,0,0.08", "--base", "auto"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        text.contains("base (--base auto): [0.0, 0.0, 0.0]"),
        "{text}"
    );
    assert_eq!(text.matches(": the right hand").count(), 13, "{text}");
}
