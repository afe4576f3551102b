//! `imitgym robot check`: a URDF made into an imitator, shown before it is used.

use std::path::{Path, PathBuf};

use anyhow::Context;
use imitgym_agents::write_atomically;
use imitgym_env::ImitatorSetting;
use imitgym_env::base_pose::{BaseSearch, auto_base, reach_points};
use imitgym_env::cache::{CacheSetting, mesh_cache_dir};
use imitgym_robot::{HandSpec, Imitator, ImitatorOptions, JointKind, Pose};
use imitgym_sim::render::{Camera, save_png};
use imitgym_sim::{HOLD_SETTLE_S, hold_rest, render_rest};

/// Simulated time of the rest-posture check (s): the round-trip test's 5 s.
const HOLD_S: f64 = 5.0;

/// How far (m) short of its geometry's tip the hand point `robot check` suggests stands, along
/// the tool axis: 3 cm, inside half a box's height (3.5 cm), so that pushing a box at
/// mid-height the tip stays above the table.
const TIP_MARGIN: f64 = 0.03;

/// A hold error above this (rad or m) is flagged: the tests' bound.
const HOLD_TOLERANCE: f64 = 0.01;

/// `--imitator` and its options, for the commands that run episodes (`demo`, `table1`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ImitatorArgs {
    /// Reproduce with this URDF robot instead of the DB humanoid (which still demonstrates);
    /// the paper's agent then acts with hand targets.
    #[arg(long)]
    pub imitator: Option<PathBuf>,
    /// With --imitator: its hand links, `LINK[@x,y,z][,LINK[@x,y,z]]`, as for `robot check`.
    #[arg(long, requires = "imitator", allow_hyphen_values = true)]
    pub hands: Option<String>,
    /// With --imitator: directories holding its `package://` packages (repeatable).
    #[arg(long, requires = "imitator")]
    pub package_path: Vec<PathBuf>,
    /// With --imitator: its root link's pose, `x,y,z` or `x,y,z,roll,pitch,yaw`, or `auto`
    /// (the default): the nearest to where it stands on the floor from which a hand reaches
    /// every place a box can be put at.
    #[arg(long, requires = "imitator", allow_hyphen_values = true)]
    pub base: Option<String>,
    /// With --imitator: the robot's weight is carried outside its motors, as a counterbalance
    /// its URDF does not describe carries it (Baxter's shoulder springs, the PR2's
    /// counterweights): MuJoCo's `gravcomp` on every link. Without it the motors hold the
    /// robot up within their `<limit effort>`.
    #[arg(long, requires = "imitator")]
    pub counterbalanced: bool,
}

impl ImitatorArgs {
    /// The env's imitator setting (the DB humanoid without --imitator). The URDF is read
    /// here, so that a bad file or hand is reported before any episode runs.
    pub fn setting(&self) -> anyhow::Result<ImitatorSetting> {
        let Some(urdf) = &self.imitator else {
            return Ok(ImitatorSetting::Db);
        };
        let hands = match &self.hands {
            Some(text) => hands(text)?,
            None => return Err(no_hands(urdf)),
        };
        let (options, _) = options_with_base(
            urdf,
            hands,
            &self.package_path,
            self.base.as_deref(),
            self.counterbalanced,
        )?;
        Imitator::from_file(urdf, &options).map_err(|e| crate::in_file(urdf, e))?;
        Ok(ImitatorSetting::Urdf {
            path: urdf.clone(),
            options,
        })
    }
}

/// What `robot check` was asked.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The URDF file.
    pub urdf: PathBuf,
    /// The hand links, comma-separated, each `LINK` or `LINK@x,y,z` (an offset in the link's
    /// frame, m); the first plays the right hand, the second the left.
    #[arg(long, allow_hyphen_values = true)]
    pub hands: Option<String>,
    /// Directories holding the URDF's `package://` packages (repeatable; then
    /// `ROS_PACKAGE_PATH`).
    #[arg(long)]
    pub package_path: Vec<PathBuf>,
    /// The root link's pose in the world: `x,y,z` or `x,y,z,roll,pitch,yaw`, or `auto` (the
    /// default): the nearest to where the robot stands on the floor at rest from which a hand
    /// reaches every place a box can be put at (checked by the env's IK).
    #[arg(long, allow_hyphen_values = true)]
    pub base: Option<String>,
    /// The robot's weight is carried outside its motors, as a counterbalance its URDF does not
    /// describe carries it (Baxter's shoulder springs, the PR2's counterweights): MuJoCo's
    /// `gravcomp` on every link. Without it the motors hold the robot up within their
    /// `<limit effort>`.
    #[arg(long)]
    pub counterbalanced: bool,
    /// Write the generated MJCF robot here.
    #[arg(long)]
    pub mjcf: Option<PathBuf>,
    /// Render the robot at the table at rest into this PNG.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Camera of the picture.
    #[arg(long, default_value = "overview")]
    pub camera: String,
}

fn numbers(what: &str, text: &str) -> anyhow::Result<Vec<f64>> {
    text.split(',')
        .map(|x| {
            x.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .with_context(|| format!("{what} {text:?}: {x:?} is not a finite number"))
        })
        .collect()
}

fn hand(spec: &str) -> anyhow::Result<HandSpec> {
    let (link, offset) = match spec.split_once('@') {
        None => (spec, [0.0; 3]),
        Some((link, o)) => match numbers("--hands offset", o)?.as_slice() {
            [x, y, z] => (link, [*x, *y, *z]),
            _ => anyhow::bail!("--hands {spec:?}: the offset is x,y,z (m)"),
        },
    };
    Ok(HandSpec {
        link: link.to_string(),
        offset,
        joints: None,
    })
}

fn base(text: Option<&str>) -> anyhow::Result<Pose> {
    let Some(text) = text else {
        return Ok(Pose::default());
    };
    match numbers("--base", text)?.as_slice() {
        [x, y, z] => Ok(Pose {
            xyz: [*x, *y, *z],
            rpy: [0.0; 3],
        }),
        [x, y, z, r, p, w] => Ok(Pose {
            xyz: [*x, *y, *z],
            rpy: [*r, *p, *w],
        }),
        _ => anyhow::bail!("--base {text:?}: x,y,z or x,y,z,roll,pitch,yaw (m, rad)"),
    }
}

/// `LINK[@x,y,z][,LINK[@x,y,z]]`: the commas of an offset belong to the hand before them.
pub(crate) fn hands(text: &str) -> anyhow::Result<Vec<HandSpec>> {
    let mut specs: Vec<String> = Vec::new();
    for token in text.split(',') {
        match specs.last_mut() {
            Some(last) if last.contains('@') && token.trim().parse::<f64>().is_ok() => {
                last.push(',');
                last.push_str(token);
            }
            _ => specs.push(token.to_string()),
        }
    }
    specs.iter().map(|s| hand(s)).collect()
}

/// The imitator options of `urdf` with `hands`, `packages`, `counterbalanced` and the
/// `--base` text: a pose, or `auto` (the default): the pose [`auto_base`] finds from where the
/// robot stands on the floor, printed on stderr. When no pose lets a hand reach every place a
/// box can be put at, the best is used and said so: the manipulation tasks refuse the robot.
fn options_with_base(
    urdf: &Path,
    hands: Vec<HandSpec>,
    packages: &[PathBuf],
    base_text: Option<&str>,
    counterbalanced: bool,
) -> anyhow::Result<(ImitatorOptions, Option<BaseSearch>)> {
    let mut options = ImitatorOptions {
        hands,
        base: Pose::default(),
        packages: packages.to_vec(),
        mesh_cache: mesh_cache_dir(&CacheSetting::Default),
        counterbalanced,
        ..ImitatorOptions::default()
    };
    if let Some(text) = base_text.map(str::trim)
        && text != "auto"
    {
        options.base = base(Some(text))?;
        return Ok((options, None));
    }
    let search = auto_base(urdf, &options).map_err(|e| crate::in_file(urdf, e))?;
    let c = &search.best;
    if search.complete {
        eprintln!(
            "--base auto: {:?} (every one of the {} places a box can be put at reached; {} poses tried)",
            c.base.xyz,
            c.reached.len(),
            c.tried
        );
    } else {
        eprintln!(
            "--base auto: {:?}, where a hand reaches {} of the {} places a box can be put at, the \
             best of the {} poses tried: the manipulation tasks will refuse this robot",
            c.base.xyz,
            c.reached.len(),
            reach_points().len(),
            c.tried
        );
    }
    options.base = c.base;
    Ok((options, Some(search)))
}

fn no_hands(urdf: &Path) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: say which links are the hands: --hands LINK[@x,y,z][,LINK[@x,y,z]]",
        urdf.display()
    )
}

/// Checks the URDF, prints what it found, writes the MJCF and the picture when asked.
pub fn check(args: &Args) -> anyhow::Result<()> {
    let hands = match &args.hands {
        Some(text) => hands(text)?,
        None => return Err(no_hands(&args.urdf)),
    };
    let (options, choice) = options_with_base(
        &args.urdf,
        hands,
        &args.package_path,
        args.base.as_deref(),
        args.counterbalanced,
    )?;
    let imitator =
        Imitator::from_file(&args.urdf, &options).map_err(|e| crate::in_file(&args.urdf, e))?;
    let model = imitator.model();
    println!(
        "robot \"{}\": {} links, {} joints ({} actuated), root link \"{}\"",
        model.name,
        model.links.len(),
        model.joints.len(),
        imitator.actuated_joints().len(),
        model.links[model.root].name
    );
    println!(
        "{:<28} {:<11} {:>22} {:>10}",
        "joint", "type", "range", "effort"
    );
    for j in &model.joints {
        let range = j.range.map_or("unlimited".to_string(), |[lo, hi]| {
            format!("{lo:.3} .. {hi:.3}")
        });
        let kind = match (&j.mimic, j.kind) {
            (Some(m), _) => format!("mimic {}", m.joint),
            (None, k) => k.name().to_string(),
        };
        let effort = match (j.kind, j.effort) {
            (JointKind::Fixed, _) => "-".to_string(),
            (_, Some(e)) => format!("{e}"),
            (_, None) => "default".to_string(),
        };
        let range = if j.kind == JointKind::Fixed {
            "-".into()
        } else {
            range
        };
        println!("{:<28} {:<11} {range:>22} {effort:>10}", j.name, kind);
    }
    for h in imitator.hands() {
        println!(
            "hand {} = link \"{}\" + {:?} m; arm from {}; chain: {}",
            h.site,
            h.link,
            h.offset,
            h.shoulder_joint,
            h.joints.join(", ")
        );
    }
    for w in imitator.warnings() {
        println!("warning: {w}");
    }
    // A push puts the hand point at a box's mid-height with the tool turned down: geometry
    // reaching further beyond the point along the tool axis goes into the table.
    let scene = imitgym_sim::Scene::imitator(imitator.mjcf())?;
    let half_box = scene.layout().boxes[0].half_size;
    for (h, tool) in imitator
        .hands()
        .iter()
        .zip(imitgym_env::tool_overhangs(&scene)?)
    {
        if tool.overhang > half_box {
            // The point moved along the axis to TIP_MARGIN short of the tip.
            let shift = tool.overhang - TIP_MARGIN;
            let at: Vec<String> = (0..3)
                .map(|k| format!("{:.3}", h.offset[k] + shift * tool.axis[k] + 0.0))
                .collect();
            println!(
                "warning: hand {}: the geometry of \"{}\" and the links below it reaches {:.3} m \
                 beyond the hand point along its tool axis {:.2?}, more than half a box's height \
                 ({half_box:.3} m): pushing a box it would be in the table; put the hand point \
                 near the tip: --hands {}@{} (in the link's frame)",
                h.site,
                h.link,
                tool.overhang,
                tool.axis,
                h.link,
                at.join(",")
            );
        }
    }
    for (hand, why) in imitgym_env::hands_that_cannot_push(&scene)? {
        let h = &imitator.hands()[hand.index()];
        println!(
            "warning: hand {} (link \"{}\"): {why}; the manipulation tasks will refuse this robot",
            h.site, h.link
        );
    }
    if let Some(search) = &choice {
        let c = &search.best;
        if search.complete {
            println!(
                "base (--base auto): {:?}, the nearest of {} poses tried from which a hand \
                 reaches every place a box can be put at (checked by the env's IK):",
                c.base.xyz, c.tried
            );
        } else {
            println!(
                "base (--base auto): {:?}; from none of the {} poses tried does a hand reach \
                 every place a box can be put at (checked by the env's IK); from this one, {} \
                 of {}:",
                c.base.xyz,
                c.tried,
                c.reached.len(),
                reach_points().len()
            );
            println!(
                "warning: the manipulation tasks will refuse this robot; the gestures do not \
                 need the table"
            );
        }
        for p in reach_points() {
            match c.reached.iter().find(|(q, _)| *q == p) {
                Some((_, h)) => println!("  ({:.3}, {:.3}): the {} hand", p[0], p[1], h.name()),
                None => println!("  ({:.3}, {:.3}): no hand", p[0], p[1]),
            }
        }
    }
    let hold = hold_rest(imitator.mjcf(), HOLD_S)?;
    // The hands' chains must hold; other joints (grippers, heads, legs, wheels) only move the
    // robot's look, and are reported apart.
    let on_chain = |name: &str| {
        imitator
            .hands()
            .iter()
            .any(|h| h.joints.iter().any(|j| j == name))
    };
    let worst = |chain: bool| {
        hold.max_error
            .iter()
            .zip(&hold.joints)
            .filter(|(_, j)| on_chain(&j.name) == chain)
            .fold((0.0f64, ""), |(w, n), (e, j)| {
                if *e > w {
                    (*e, j.name.as_str())
                } else {
                    (w, n)
                }
            })
    };
    let (worst_chain, at) = worst(true);
    println!(
        "compiles in the imitgym world; rest posture held for {HOLD_S} s after {HOLD_SETTLE_S} s of \
         settling: largest error on the hands' chains {worst_chain:.2e}{} ({})",
        if at.is_empty() {
            String::new()
        } else {
            format!(" at {at}")
        },
        if hold.diverged {
            "DIVERGED"
        } else if worst_chain < HOLD_TOLERANCE {
            "ok"
        } else {
            "too large: motors too weak, or the robot rests on the table?"
        }
    );
    let (worst_off, off_at) = worst(false);
    if !off_at.is_empty() {
        println!(
            "off the hands' chains: largest error {worst_off:.2e} at {off_at}{}",
            if worst_off < HOLD_TOLERANCE {
                ""
            } else {
                " (not used to imitate)"
            }
        );
    }
    if let Some(path) = &args.mjcf {
        write_atomically(path, imitator.mjcf())?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.out {
        let img = render_rest(
            imitator.mjcf(),
            &Camera::Named(args.camera.clone()),
            640,
            480,
        )?;
        save_png(&img, path)?;
        println!("wrote {} (640x480, camera {})", path.display(), args.camera);
    }
    if hold.diverged {
        anyhow::bail!("the robot's simulation diverged at rest");
    }
    Ok(())
}
