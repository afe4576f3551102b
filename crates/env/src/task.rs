//! Task specifications (`envs/*.toml`), parsed into plain typed structs before anything touches
//! MuJoCo.

use std::path::Path;

use serde::Deserialize;

use crate::EnvError;

/// The paper's control strategies (Section 4), and `discover` (one of the manipulation five,
/// drawn at reset and hidden).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Deserialize, serde::Serialize,
)]
pub enum StrategyKind {
    /// s11: move one specific box.
    #[serde(rename = "s11")]
    S11,
    /// s12: move the boxes in a specific sequence.
    #[serde(rename = "s12")]
    S12,
    /// s21: move the boxes in a specific direction.
    #[serde(rename = "s21")]
    S21,
    /// s31: use one specific hand.
    #[serde(rename = "s31")]
    S31,
    /// s32: use the hand closest to the box.
    #[serde(rename = "s32")]
    S32,
    /// s4: reproduce a gesture (a stylized letter).
    #[serde(rename = "s4")]
    S4,
    /// One of s11, s12, s21, s31, s32, drawn at reset.
    #[serde(rename = "discover")]
    Discover,
}

impl StrategyKind {
    /// The five manipulation strategies `discover` draws from.
    pub const MANIPULATION: [StrategyKind; 5] = [
        StrategyKind::S11,
        StrategyKind::S12,
        StrategyKind::S21,
        StrategyKind::S31,
        StrategyKind::S32,
    ];

    /// The six strategies an agent may report, in the paper's order (s11, s12, s21, s31,
    /// s32, s4).
    pub const ALL: [StrategyKind; 6] = [
        StrategyKind::S11,
        StrategyKind::S12,
        StrategyKind::S21,
        StrategyKind::S31,
        StrategyKind::S32,
        StrategyKind::S4,
    ];

    /// Parses `s11`, `s12`, `s21`, `s31`, `s32`, `s4` or `discover`.
    pub fn parse(s: &str) -> Option<Self> {
        [Self::Discover]
            .into_iter()
            .chain(Self::ALL)
            .find(|k| k.name() == s)
    }

    /// The paper's level of imitation (1..4; 0 for `discover`).
    pub fn level(self) -> u8 {
        match self {
            StrategyKind::S11 | StrategyKind::S12 => 1,
            StrategyKind::S21 => 2,
            StrategyKind::S31 | StrategyKind::S32 => 3,
            StrategyKind::S4 => 4,
            StrategyKind::Discover => 0,
        }
    }

    /// `s11`, `s12`, ...
    pub fn name(self) -> &'static str {
        match self {
            StrategyKind::S11 => "s11",
            StrategyKind::S12 => "s12",
            StrategyKind::S21 => "s21",
            StrategyKind::S31 => "s31",
            StrategyKind::S32 => "s32",
            StrategyKind::S4 => "s4",
            StrategyKind::Discover => "discover",
        }
    }
}

/// How the reproduction scene differs from the demonstrations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ReproductionLayout {
    /// Exactly the layout of the first demonstration.
    Same,
    /// The first demonstration's arrangement, jittered again.
    Jittered,
    /// A new arrangement of the boxes over the demonstrations' slots, jittered: copying a
    /// demonstration's motion moves whatever box stands where the demonstrated one stood
    /// (under it, replaying demonstration 1 passed box-direction, hand-choice and hand-closest
    /// in 88 %, 100 % and 100 % of 50 seeds).
    Shuffled,
    /// The default: the boxes where no demonstration's hand or arm went. A layout is reserved
    /// before the demonstrations are drawn ([`crate::layout::BoxLayout::reserved`], in
    /// [`crate::layout::RESERVED_REGIONS`], beyond the slots), the demonstrator keeps every
    /// stroke and arm clear of it, and once the demonstrations are made it is checked on what was recorded: every box
    /// [`crate::layout::RELOCATION_CLEARANCE`] from every stroke and
    /// [`crate::layout::RELOCATION_ARM_CLEARANCE`] from the arms' geoms at every recorded
    /// posture (`imitgym_sim::Clearance::sweep`), so that a copied motion passes every box.
    /// When the demonstrations could not be made around a reserved layout
    /// ([`crate::RESERVED_LAYOUT_ATTEMPTS`]), or it is not clear of them, a layout clear of
    /// what was recorded is drawn instead ([`crate::layout::BoxLayout::relocated`]), and
    /// `GroundTruth::reproduction_layout_redrawn` says so; demonstrations around which none can
    /// be drawn are drawn again ([`crate::DEMONSTRATION_ATTEMPTS`]).
    #[default]
    Relocated,
}

impl ReproductionLayout {
    /// Parses `same`, `jittered`, `shuffled` or `relocated`.
    pub fn parse(s: &str) -> Result<Self, EnvError> {
        match s {
            "same" => Ok(Self::Same),
            "jittered" => Ok(Self::Jittered),
            "shuffled" => Ok(Self::Shuffled),
            "relocated" => Ok(Self::Relocated),
            other => Err(EnvError::Option {
                name: "layout",
                value: other.to_string(),
                allowed: "one of same, jittered, shuffled, relocated".into(),
            }),
        }
    }

    /// The layout's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Same => "same",
            Self::Jittered => "jittered",
            Self::Shuffled => "shuffled",
            Self::Relocated => "relocated",
        }
    }
}

/// Where the boxes go: three slots (left, middle, right) filled by a permutation of the boxes,
/// each jittered.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LayoutSpec {
    /// Uniform jitter of each box in x and y (m).
    pub jitter_m: f64,
    /// The reproduction scene.
    pub reproduction: ReproductionLayout,
}

/// Jitter of the box positions (m, uniform in ±): enough that no two demonstrations share a
/// layout, small enough that the pushes stay clear of the other boxes (checked by the
/// demonstrator on every push; `crates/agents/tests/benchmark.rs`).
pub const DEFAULT_JITTER_M: f64 = 0.015;

impl Default for LayoutSpec {
    fn default() -> Self {
        LayoutSpec {
            jitter_m: DEFAULT_JITTER_M,
            reproduction: ReproductionLayout::Relocated,
        }
    }
}

/// A task, as read from its TOML file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// The id (`box-goal`, ...).
    pub id: String,
    /// The strategy whose invariant the demonstrations share.
    pub strategy: StrategyKind,
    /// The paper's level (must agree with the strategy).
    pub level: u8,
    /// One sentence for people.
    pub description: String,
    /// Demonstrations per episode (the paper: five).
    #[serde(default = "five")]
    pub demonstrations: usize,
    /// Length of the reproduction episode (s).
    pub horizon_s: f64,
    /// The box layout.
    #[serde(default)]
    pub layout: LayoutSpec,
}

/// The shortest reproduction episode (s): five 10 ms control steps, the least in which an
/// action is applied, observed and scored (the env tests' five-step task). A shorter horizon
/// rounded to no step at all: `horizon_s = 1e-9` gave an episode that ended before any action
/// and scored every imitator 100 %, and a `demo` GIF of no frames. `crates/env/tests/env_api.rs`
/// checks both sides.
pub const MIN_HORIZON_S: f64 = 0.05;

/// The longest reproduction episode (s): ten minutes, far beyond the paper's tasks (7–18 s),
/// so that a typo cannot make a run of hours.
pub const MAX_HORIZON_S: f64 = 600.0;

fn five() -> usize {
    5
}

/// The built-in tasks (`envs/*.toml`), compiled in.
const BUILTIN: [(&str, &str); 7] = [
    ("box-goal", include_str!("../../../envs/box-goal.toml")),
    (
        "box-sequence",
        include_str!("../../../envs/box-sequence.toml"),
    ),
    (
        "box-direction",
        include_str!("../../../envs/box-direction.toml"),
    ),
    (
        "hand-choice",
        include_str!("../../../envs/hand-choice.toml"),
    ),
    (
        "hand-closest",
        include_str!("../../../envs/hand-closest.toml"),
    ),
    (
        "gesture-letters",
        include_str!("../../../envs/gesture-letters.toml"),
    ),
    ("discover", include_str!("../../../envs/discover.toml")),
];

impl TaskSpec {
    /// The ids of the built-in tasks.
    pub fn builtin_ids() -> Vec<&'static str> {
        BUILTIN.iter().map(|(id, _)| *id).collect()
    }

    /// A built-in task by id, or a TOML file by path.
    pub fn load(id_or_path: &str) -> Result<Self, EnvError> {
        if let Some((_, text)) = BUILTIN.iter().find(|(id, _)| *id == id_or_path) {
            return Self::from_toml_str(text, &format!("builtin:{id_or_path}"));
        }
        let path = Path::new(id_or_path);
        if id_or_path.ends_with(".toml") || path.exists() {
            let text = std::fs::read_to_string(path).map_err(|e| EnvError::TaskSpec {
                source_name: id_or_path.to_string(),
                message: e.to_string(),
            })?;
            return Self::from_toml_str(&text, id_or_path);
        }
        Err(EnvError::UnknownTask {
            id: id_or_path.to_string(),
            known: Self::builtin_ids().join(", "),
        })
    }

    /// Parses and validates a task from TOML text; `source_name` names it in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, EnvError> {
        let err = |message: String| EnvError::TaskSpec {
            source_name: source_name.to_string(),
            message,
        };
        let spec: TaskSpec =
            toml::from_str(text).map_err(|e| err(e.to_string().trim_end().to_string()))?;
        spec.validate(source_name)?;
        Ok(spec)
    }

    /// Checks what a task file's parse checks, for a spec built or changed in code (its fields
    /// are public): the level agrees with the strategy, 2 to 20 demonstrations, a horizon in
    /// [[`MIN_HORIZON_S`], [`MAX_HORIZON_S`]], a layout jitter in [0, 0.03] m. Every env
    /// checks its spec so ([`crate::Env::with_spec`]); `source_name` names it in the error.
    ///
    /// # Errors
    /// [`EnvError::TaskSpec`], naming the key.
    pub fn validate(&self, source_name: &str) -> Result<(), EnvError> {
        let err = |message: String| EnvError::TaskSpec {
            source_name: source_name.to_string(),
            message,
        };
        let spec = self;
        if spec.level != spec.strategy.level() {
            return Err(err(format!(
                "key `level` = {} does not match strategy `{}` (level {})",
                spec.level,
                spec.strategy.name(),
                spec.strategy.level()
            )));
        }
        if !(2..=20).contains(&spec.demonstrations) {
            return Err(err(format!(
                "key `demonstrations` = {} must be in 2..=20",
                spec.demonstrations
            )));
        }
        if !(spec.horizon_s.is_finite()
            && (MIN_HORIZON_S..=MAX_HORIZON_S).contains(&spec.horizon_s))
        {
            return Err(err(format!(
                "key `horizon_s` = {} must be in [{MIN_HORIZON_S}, {MAX_HORIZON_S}] s (at least \
                 five control steps)",
                spec.horizon_s
            )));
        }
        if !(spec.layout.jitter_m.is_finite() && (0.0..=0.03).contains(&spec.layout.jitter_m)) {
            return Err(err(format!(
                "key `layout.jitter_m` = {} must be in [0, 0.03] m",
                spec.layout.jitter_m
            )));
        }
        Ok(())
    }
}
