//! The paper's agent: the imitator of Billard et al. (2004), Sections 2, 4 and 5, as an
//! unprivileged [`Agent`]: it sees the observed demonstrations only, discovers what to imitate
//! and reproduces only that.
//!
//! | part | paper | here |
//! | --- | --- | --- |
//! | observation process | Section 4.1, eq. 5–8 | [`strategy::determine`] (with P(s12), P(s4) and the tie rules) |
//! | weights | eq. 2–3, Section 4.2.2 | [`strategy::weights`] |
//! | metric J | eq. 1, Section 4.2 | [`metric`], on D and the reproduction's D′ |
//! | levels 1–3 | Sections 4.2.1–4.2.2 | [`manipulation`]: target object, three target points, hand |
//! | closing the loop | (open loop in the paper) | [`steering`]: a directed push (s21) turned when its box heads off |
//! | level 4 | Sections 4.2.3, 5 | [`gesture`]: N = 7, M = 5 HMMs, threshold −0.3, spline; optionally reproduced from other models ([`PaperConfig::reproduction`], [`alignment`]) |
//! | discretisation | Section 4.2.3, Fig. 6 | [`discretise`] |
//!
//! The letters' models come from a training session of its own before any episode, as in the
//! paper (four labelled performances of each letter, [`gesture::train_letters`], drawn from
//! [`LETTER_TRAINING_SEED`]), shared by every episode of an agent factory. An episode's five
//! demonstrations are unlabelled: they are recognised against those models.

pub mod alignment;
pub mod dataset;
pub mod discretise;
pub mod gesture;
pub mod hand_path;
pub mod manipulation;
pub mod metric;
pub mod protocol;
pub mod steering;
pub mod strategy;

use std::collections::BTreeMap;

use imitgym_env::gesture::{APPROACH_TIME, GESTURE_JOINT_INDICES, Letter, SETTLE_TIME};
use imitgym_env::{
    Action, ActionMode, Agent, AgentError, Demonstrator, Direction, Discovery, EpisodeKind,
    ImitatorSetting, Invariant, Observation, Observed, ObservedDemonstration, Recognition,
    Reproduction, StrategyKind,
};
use imitgym_sim::{Hand, IkMethod, ReachPlanner, Scene, Simulation};
use ndarray::{Array2, Axis};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::reference::TargetStream;
use gesture::{Encoded, GestureConfig, GestureModels, LetterModels, encode, letter_label};
use hand_path::{HandPusher, HandStream};
use manipulation::{PlannedPush, PushQueue, PushTargets};
use steering::Steering;
use strategy::Determination;

/// Performances of each letter in the training session: the paper's "each gesture was
/// presented four times".
pub const TRAINING_PER_LETTER: usize = 4;

/// The seed of the letters' training session: the agent's own, unrelated to any episode's.
pub const LETTER_TRAINING_SEED: u64 = 0x1E77_E250_2004;

/// The seed of the agent's own choices (the target object drawn from P(X'_O)) in trial `k`
/// is this plus `k`.
pub const PAPER_AGENT_SEED: u64 = 0xB111_A2D0_0004;

/// How the paper's agent is set up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperConfig {
    /// Level 4's N, M and threshold: the models that recognise the gesture, and reproduce
    /// it unless `reproduction` is given.
    pub gesture: GestureConfig,
    /// The models that reproduce a recognised gesture (their N, M, mapping and time
    /// alignment), trained on the same training session; `None`: the recognising ones.
    pub reproduction: Option<GestureConfig>,
    /// Seed of its own random choices.
    pub seed: u64,
    /// The IK of its reaches (levels 1–3): the QP by default, or the paper's pseudo-inverse
    /// with null-space optimisation (its footnote 1), which keeps no joint limit.
    pub ik: IkMethod,
}

impl Default for PaperConfig {
    fn default() -> Self {
        PaperConfig {
            gesture: GestureConfig::default(),
            reproduction: None,
            seed: PAPER_AGENT_SEED,
            ik: IkMethod::Qp,
        }
    }
}

/// The DB humanoid's planning of pushes: joint-space plans kept clear of the other boxes.
struct DbBody {
    demonstrator: Demonstrator,
    /// Its own reach planners (right, left), for turning a directed push's stroke.
    planners: Box<[ReachPlanner; 2]>,
    /// The hands' positions at rest (right, left).
    rest_hands: [[f64; 3]; 2],
}

/// Another imitator's pushes: hand paths sent as hand targets ([`hand_path`]).
struct HandBody {
    pusher: HandPusher,
    stream: HandStream,
}

/// The paper's imitator (see the [module docs](self)). With the DB humanoid (or a robot of
/// its joints and hands, such as its URDF) it plans its pushes in joint space and acts in
/// `joint_position` mode; with any other imitator it reproduces levels 1–3, and the letters
/// as the demonstrator's hand path, with hand paths in `hand_targets` mode ([`hand_path`]).
pub struct PaperAgent {
    /// The DB humanoid's planners, when the scene's robot is the DB humanoid.
    db: Option<DbBody>,
    /// The scene's robot, for another imitator's hand paths.
    scene: Scene,
    /// Another imitator's hand paths (made at the first episode, from its hands' chains).
    hands: Option<HandBody>,
    letters: LetterModels,
    config: PaperConfig,
    rng: ChaCha8Rng,
    observed: Option<Observed>,
    determination: Option<Determination>,
    queue: Option<PushQueue>,
    stream: TargetStream,
    recognised: Option<Recognition>,
    encoded: Vec<Encoded>,
    metric: BTreeMap<String, f64>,
    /// The aims its pushes are planned with, per hand and direction (rad).
    aims: [[f64; 8]; 2],
    /// The directed push in progress, watched ([`steering`]).
    steering: Option<Steering>,
}

impl std::fmt::Debug for PaperAgent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PaperAgent")
            .field("config", &self.config)
            .field("determination", &self.determination)
            .field("recognised", &self.recognised)
            .finish()
    }
}

impl PaperAgent {
    /// An agent with the robot's own kinematics (`scene`'s), the letters' models `letters`,
    /// and `config`. `letters` recognise with `config.gesture` and reproduce with
    /// `config.reproduction` (or `config.gesture`): [`LetterModels::trained_for`] with those
    /// two configurations ([`LetterModels::trained`] when `reproduction` is `None`).
    pub fn new(
        scene: &Scene,
        letters: LetterModels,
        config: PaperConfig,
    ) -> Result<Self, AgentError> {
        config.gesture.validate()?;
        if let Some(r) = &config.reproduction {
            r.validate()?;
        }
        let db = if scene.layout().is_db_humanoid() {
            let sim = Simulation::new(scene);
            Some(DbBody {
                planners: Box::new([
                    ReachPlanner::with_method(scene, Hand::Right, true, config.ik)?,
                    ReachPlanner::with_method(scene, Hand::Left, true, config.ik)?,
                ]),
                rest_hands: [
                    sim.hand_position(Hand::Right)?,
                    sim.hand_position(Hand::Left)?,
                ],
                demonstrator: Demonstrator::with_ik(scene, config.ik)?,
            })
        } else {
            None
        };
        Ok(PaperAgent {
            db,
            scene: scene.clone(),
            hands: None,
            aims: [[0.0; 8]; 2],
            steering: None,
            letters,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            config,
            observed: None,
            determination: None,
            queue: None,
            stream: TargetStream::default(),
            recognised: None,
            encoded: Vec::new(),
            metric: BTreeMap::new(),
        })
    }

    /// The action mode the agent acts in with `imitator`: `joint_position` with the DB humanoid
    /// (its joint-space plans), `hand_targets` with any other (its hand paths).
    pub fn action_mode_for(imitator: &ImitatorSetting) -> ActionMode {
        match imitator {
            ImitatorSetting::Db => ActionMode::JointPosition,
            ImitatorSetting::Urdf { .. } => ActionMode::HandTargets,
        }
    }

    /// What the observation process found in the current episode.
    pub fn determination(&self) -> Option<&Determination> {
        self.determination.as_ref()
    }

    /// Recognises the episode's gesture and plans its reproduction.
    fn observe_gesture(
        &mut self,
        observed: &Observed,
        first: &Observation,
    ) -> Result<(), AgentError> {
        let cfg = self.config.gesture;
        let mut encoded = Vec::new();
        for (k, d) in observed.demonstrations.iter().enumerate() {
            if let ObservedDemonstration::Gesture { time, joints } = d {
                encoded.push(encode(
                    &format!("demonstration {}", k + 1),
                    time.view(),
                    joints.view(),
                    &cfg,
                )?);
            }
        }
        // Each demonstration recognised on its own; the episode's gesture is the outcome most
        // of them had (a new gesture counts as one outcome), equal counts going to the larger
        // mean score (a new gesture's being the threshold).
        let library = self.letters.get()?;
        let mut votes: Vec<(Option<String>, usize, f64)> = Vec::new();
        for e in &encoded {
            let r = library.recognise(e, cfg.threshold)?;
            let score = r
                .label
                .as_ref()
                .and_then(|l| r.scores.iter().find(|(m, _)| m == l))
                .map_or(cfg.threshold, |(_, s)| *s);
            match votes.iter_mut().find(|(l, _, _)| *l == r.label) {
                Some(v) => {
                    v.1 += 1;
                    v.2 += score;
                }
                None => votes.push((r.label, 1, score)),
            }
        }
        let winner = votes
            .iter()
            .max_by(|a, b| {
                a.1.cmp(&b.1)
                    .then((a.2 / a.1 as f64).total_cmp(&(b.2 / b.1 as f64)))
            })
            .and_then(|v| v.0.clone());
        let reproducing = self.config.reproduction.unwrap_or(cfg);
        let new_models;
        let reproduction_library = self.letters.reproduction()?;
        let models: &GestureModels = match winner
            .as_deref()
            .and_then(|l| library.get(l).map(|m| (l, m)))
        {
            Some((label, m)) => {
                self.recognised = Letter::ALL
                    .into_iter()
                    .find(|&l| letter_label(l) == m.label)
                    .map(Recognition::Letter);
                reproduction_library.get(label).ok_or_else(|| {
                    format!(
                        "the reproducing models have no gesture `{label}` (train the letters \
                         with LetterModels::trained_for and this agent's configurations)"
                    )
                })?
            }
            None => {
                // No model passed: a new set of models, from this episode's demonstrations
                // (encoded again as a training set when the reproducing models are not the
                // recognising ones).
                self.recognised = Some(Recognition::New);
                new_models = if self.config.reproduction.is_some() {
                    let names: Vec<String> = (1..=observed.demonstrations.len())
                        .map(|k| format!("demonstration {k}"))
                        .collect();
                    let examples: Vec<_> = observed
                        .demonstrations
                        .iter()
                        .zip(&names)
                        .filter_map(|(d, name)| match d {
                            ObservedDemonstration::Gesture { time, joints } => {
                                Some((name.as_str(), time.view(), joints.view()))
                            }
                            _ => None,
                        })
                        .collect();
                    let set = gesture::encode_set(&examples, &reproducing)?;
                    GestureModels::train("new", &set, &reproducing)?
                } else {
                    GestureModels::train("new", &encoded, &cfg)?
                };
                &new_models
            }
        };
        // Amplitude and speed: the demonstrations' mean range and duration.
        let (range, duration) = gesture::mean_extent(&encoded);
        let points = models.reproduce(&range)?;
        // The DB humanoid draws from where it is; the letter another imitator draws is the
        // humanoid's hand path, from its rest.
        let start: [f64; imitgym_sim::N_JOINTS] = match &self.db {
            Some(_) => first.joint_pos[..]
                .try_into()
                .map_err(|_| "the DB humanoid has 30 joints")?,
            None => imitgym_sim::REST_POSTURE,
        };
        let traj = gesture::drawing_trajectory(
            &start,
            points.view(),
            duration,
            APPROACH_TIME,
            SETTLE_TIME,
        )?;
        self.encoded = encoded;
        if self.db.is_none() {
            return self.draw_with_hand(observed, first, &traj, duration);
        }
        let dt = observed.dt;
        let steps = (traj.duration() / dt).ceil() as usize;
        self.stream =
            TargetStream::new((1..=steps).map(|k| traj.sample(k as f64 * dt).0).collect());
        Ok(())
    }

    /// Level 4 with another imitator: the letter the DB humanoid would draw (`trajectory`, the
    /// letter's `duration` after its approach and settling), as its right hand's path, scaled
    /// by the ratio of the imitator's reach to the humanoid's (within
    /// [`hand_path::LETTER_SCALE`]) where the humanoid draws it, and drawn by the imitator's
    /// first hand in `hand_targets` mode; smaller ([`hand_path::LETTER_SHRINK`]) while its IK
    /// cannot follow it within [`hand_path::HAND_PATH_TOLERANCE`] on average (the correspondence
    /// problem of the paper's reference 1, solved in the hand's space). If it cannot at any
    /// size there, the letter is placed as far from the imitator's right shoulder as the
    /// humanoid's is from its own, scaled, and shrunk the same way; if that cannot be followed
    /// either, the size and place followed most closely is drawn (the score is free of where
    /// and how large the letter is).
    fn draw_with_hand(
        &mut self,
        observed: &Observed,
        first: &Observation,
        trajectory: &imitgym_sim::JointTrajectory,
        duration: f64,
    ) -> Result<(), AgentError> {
        self.observe_hands(observed, first)?;
        let dt = observed.dt;
        let from = APPROACH_TIME + SETTLE_TIME;
        let letter =
            hand_path::demonstrator_hand_path(trajectory, from, from + duration + SETTLE_TIME, dt)?;
        let reach = |scene: &Scene| -> Result<f64, AgentError> {
            Ok(Simulation::new(scene).hand_reach(Hand::Right)?.1)
        };
        let [lo, hi] = hand_path::LETTER_SCALE;
        let first_scale = (reach(&self.scene)? / reach(&Scene::builtin()?)?).clamp(lo, hi);
        // Where the humanoid draws it first; then, for a robot whose hand cannot follow it
        // there (too short for the table, its shoulders lower), as far from its own right
        // shoulder as the humanoid's letter is from the humanoid's, scaled.
        let centre = hand_path::centre(&letter);
        let own_shoulder = observed.imitator.shoulders.first().copied();
        let db_shoulder = observed.shoulders[Hand::Right.index()];
        let body = self.hands.as_mut().ok_or("no hand paths")?;
        let mut best: Option<(Vec<imitgym_sim::HandValues>, f64)> = None;
        'placed: for p in 0..2 {
            let mut scale = first_scale;
            for _ in 0..=hand_path::LETTER_SHRINKS {
                let shift: [f64; 3] = match (p, own_shoulder) {
                    (0, _) => [0.0; 3],
                    (_, Some(s)) => std::array::from_fn(|k| {
                        s[k] + scale * (centre[k] - db_shoulder[k]) - centre[k]
                    }),
                    (_, None) => break 'placed,
                };
                let path: Vec<[f64; 3]> = hand_path::scaled_letter(&letter, scale)
                    .into_iter()
                    .map(|q| std::array::from_fn(|k| q[k] + shift[k]))
                    .collect();
                let Some((targets, miss)) = body.pusher.follow(
                    &first.joint_pos,
                    &first.hand_pos,
                    Hand::Right,
                    &path,
                    APPROACH_TIME,
                    dt,
                )?
                else {
                    break 'placed;
                };
                // If none can be followed, the one followed most closely is drawn.
                let followed = miss <= hand_path::HAND_PATH_TOLERANCE;
                if best.as_ref().is_none_or(|(_, m)| miss < *m) || followed {
                    best = Some((targets, miss));
                }
                if followed {
                    break 'placed;
                }
                scale *= hand_path::LETTER_SHRINK;
            }
        }
        body.stream = HandStream::new(best.map(|b| b.0).unwrap_or_default(), first.hand_pos);
        Ok(())
    }
}

impl PaperAgent {
    /// Aims `hand`'s pushes in `d` by `aim` (the planner of the body, the demonstrator's or
    /// another imitator's hand paths, and the agent's own record of it).
    fn set_aim(&mut self, hand: Hand, d: Direction, aim: f64) {
        if !aim.is_finite() {
            return;
        }
        if let Some(db) = self.db.as_mut() {
            db.demonstrator.set_aim(hand, d, aim);
        }
        if let Some(body) = self.hands.as_mut() {
            body.pusher.set_aim(hand, d, aim);
        }
        self.aims[hand.index()][d.index()] = aim.clamp(
            -imitgym_env::demonstrator::MAX_AIM,
            imitgym_env::demonstrator::MAX_AIM,
        );
    }

    /// Starts sending the push `p`, planned from `now`; a push in the demonstrated direction
    /// (s21) is watched ([`steering`]).
    fn start_push(
        &mut self,
        p: PlannedPush,
        now: &Observation,
        invariant: Option<Invariant>,
        dt: f64,
    ) {
        let watched = matches!(invariant, Some(Invariant::Direction(_)));
        let b = now.box_pose[p.box_index];
        let at = [b[0], b[1], b[2]];
        let aim = self.aims[p.hand.index()][p.direction.index()];
        match p.targets {
            PushTargets::Joints(targets) => {
                self.steering =
                    watched.then(|| Steering::new(p.box_index, at, p.direction, p.hand, aim, dt));
                self.stream = TargetStream::new(targets);
            }
            PushTargets::Hands(push) => {
                if let Some(body) = self.hands.as_mut() {
                    self.steering = watched.then(|| {
                        Steering::of_hand_push(
                            p.box_index,
                            at,
                            (p.direction, p.hand, aim),
                            push.stroke_end,
                            push.stroke_steps,
                        )
                    });
                    let held = body.stream.last_sent();
                    body.stream = HandStream::new(push.targets, held);
                }
            }
        }
    }

    /// Sets up another imitator's hand paths for an episode (made at the first), from the hands
    /// as `first` shows them.
    fn observe_hands(
        &mut self,
        observed: &Observed,
        first: &Observation,
    ) -> Result<(), AgentError> {
        if observed.action_mode != ActionMode::HandTargets {
            return Err(format!(
                "the paper's agent drives imitator `{}` with hand_targets actions (its joint-space \
                 planner is the DB humanoid's); this env is in {} mode",
                observed.imitator.name,
                observed.action_mode.name()
            )
            .into());
        }
        if self.hands.is_none() {
            let chains = observed.imitator.hand_chains.as_ref().ok_or_else(|| {
                format!(
                    "imitator `{}`: the observed view gives no hands' chains",
                    observed.imitator.name
                )
            })?;
            self.hands = Some(HandBody {
                pusher: HandPusher::new(&self.scene, chains)?,
                stream: HandStream::default(),
            });
        }
        if let Some(body) = self.hands.as_mut() {
            body.stream = HandStream::new(Vec::new(), first.hand_pos);
        }
        Ok(())
    }
}

impl Agent for PaperAgent {
    fn observe(&mut self, observed: &Observed, first: &Observation) -> Result<(), AgentError> {
        self.observed = Some(observed.clone());
        self.metric.clear();
        self.recognised = None;
        self.encoded.clear();
        self.queue = None;
        self.steering = None;
        self.stream = TargetStream::default();
        let determination = strategy::determine(observed);
        self.determination = Some(determination.clone());
        if observed.kind == EpisodeKind::Gesture {
            return self.observe_gesture(observed, first);
        }
        let Some(db) = self.db.as_mut() else {
            self.observe_hands(observed, first)?;
            let mut queue = PushQueue::new(&determination, observed, &mut self.rng);
            if let Some(body) = self.hands.as_mut() {
                // As the DB humanoid's plans below: aims depend on this episode only.
                body.pusher.forget_aims();
                self.aims = [[0.0; 8]; 2];
                // The hands wait where they are out of the way of the trunk
                // (`HandTargetBox::waiting`) while another pushes; a letter is drawn with the
                // other hand at its rest.
                let waiting = body.pusher.waiting(&first.hand_pos);
                body.stream = HandStream::new(Vec::new(), waiting);
                body.pusher.start_from(waiting);
                if let Some(p) = queue.next(&mut body.pusher, observed, first)? {
                    self.start_push(p, first, determination.invariant, observed.dt);
                }
            }
            self.queue = Some(queue);
            return Ok(());
        };
        // Plans depend on this episode only, not on the ones before; pushes aim against the
        // drift the demonstrations showed.
        db.demonstrator.forget();
        for p in db.planners.iter_mut() {
            p.reset();
        }
        self.aims = [[0.0; 8]; 2];
        for (h, row) in manipulation::observed_drift(observed).iter().enumerate() {
            for (d, drift) in row.iter().enumerate() {
                if let Some(drift) = drift {
                    self.set_aim(Hand::BOTH[h], Direction::ALL[d], -drift);
                }
            }
        }
        let mut queue = PushQueue::new(&determination, observed, &mut self.rng);
        let planned = match self.db.as_mut() {
            Some(db) => queue.next(&mut db.demonstrator, observed, first)?,
            None => None,
        };
        if let Some(p) = planned {
            self.start_push(p, first, determination.invariant, observed.dt);
        }
        self.queue = Some(queue);
        Ok(())
    }

    fn act(&mut self, observation: &Observation) -> Result<Action, AgentError> {
        let observed = self.observed.as_ref().ok_or("act called before observe")?;
        let dt = observed.dt;
        if let Some(body) = self.hands.as_mut() {
            // Another imitator: at the end of a push, the next one from where its hand is.
            if body.stream.finished()
                && let Some(queue) = self.queue.as_mut()
                && !queue.is_done()
            {
                body.pusher.start_from(body.stream.last_sent());
                if let Some(p) = queue.next(&mut body.pusher, observed, observation)? {
                    let invariant = self.determination.as_ref().and_then(|d| d.invariant);
                    self.start_push(p, observation, invariant, dt);
                }
            }
            let body = self.hands.as_mut().ok_or("no hand paths")?;
            // A directed push whose box heads off the direction is turned.
            let mut found = None;
            if let Some(st) = self.steering.as_mut() {
                let p = observation.box_pose[st.box_index];
                if let Some(aim) = st.judge(body.stream.sent(), [p[0], p[1], p[2]]) {
                    let turned = hand_path::turned_stroke(
                        &body.stream.last_sent(),
                        st.hand,
                        st.stroke_end,
                        st.direction,
                        (st.aim, aim),
                        dt,
                    );
                    if let Some(targets) = turned {
                        let held = body.stream.last_sent();
                        body.stream = HandStream::new(targets, held);
                    }
                    // What the box did is worth knowing for a further push even when this
                    // one could not be turned.
                    found = Some((st.hand, st.direction, aim));
                }
            }
            if let Some((hand, direction, aim)) = found {
                self.set_aim(hand, direction, aim);
            }
            let body = self.hands.as_mut().ok_or("no hand paths")?;
            return Ok(Action::HandTargets(body.stream.next_target()));
        }
        // Back at rest after a push: plan the next one (s12, or s21 when the path fell
        // short) from where the boxes are now.
        let mut next = None;
        if self.stream.finished()
            && let Some(queue) = self.queue.as_mut()
            && !queue.is_done()
            && let Some(db) = self.db.as_mut()
        {
            next = queue.next(&mut db.demonstrator, observed, observation)?;
        }
        if let Some(p) = next {
            let invariant = self.determination.as_ref().and_then(|d| d.invariant);
            self.start_push(p, observation, invariant, dt);
        }
        // A directed push whose box heads off the direction is turned.
        if let Some(st) = self.steering.as_mut()
            && let Some(db) = self.db.as_mut()
        {
            let p = observation.box_pose[st.box_index];
            if let Some(aim) = st.judge(self.stream.sent(), [p[0], p[1], p[2]]) {
                let h = st.hand.index();
                let (hand, direction) = (st.hand, st.direction);
                let turned = st.turned(
                    &mut db.planners[h],
                    &self.stream.last_sent(),
                    observation.hand_pos[h],
                    db.rest_hands[h],
                    aim,
                    dt,
                )?;
                if let Some(targets) = turned {
                    self.stream = TargetStream::new(targets);
                }
                // What the box did is worth knowing for a further push even when this one
                // could not be turned.
                self.set_aim(hand, direction, aim);
            }
        }
        let observed = self.observed.as_ref().ok_or("act called before observe")?;
        Ok(self.stream.next(observed))
    }

    fn finish(&mut self, reproduction: &Reproduction) -> Result<(), AgentError> {
        let (Some(observed), Some(det)) = (&self.observed, &self.determination) else {
            return Ok(());
        };
        let weights = strategy::weights(&det.probabilities);
        self.metric = match observed.kind {
            EpisodeKind::Manipulation => {
                let demos: Vec<_> = observed
                    .demonstrations
                    .iter()
                    .filter_map(|d| d.recording().map(|r| (r, d.events())))
                    .collect();
                let j = metric::manipulation_metric(
                    &demos,
                    &reproduction.recording,
                    &reproduction.events,
                );
                metric::metric_map(j, None, &weights)
            }
            // J4 compares joint paths, which another imitator does not share with the DB
            // humanoid.
            EpisodeKind::Gesture if self.db.is_none() => metric::metric_map(None, None, &weights),
            EpisodeKind::Gesture => {
                let rec = &reproduction.recording;
                let joints: Array2<f64> = rec.joint_pos.select(Axis(1), &GESTURE_JOINT_INDICES);
                let j4 = encode(
                    "reproduction",
                    rec.joint_time.view(),
                    joints.view(),
                    &self.config.gesture,
                )
                .ok()
                .map(|e| {
                    let shown: Vec<_> = self.encoded.iter().map(|d| d.points.view()).collect();
                    metric::joint_metric(&shown, e.points.view())
                });
                metric::metric_map(None, j4, &weights)
            }
        };
        Ok(())
    }

    fn report(&self) -> Option<Discovery> {
        let det = self.determination.as_ref()?;
        let invariant = match det.strategy? {
            StrategyKind::S4 => match self.recognised? {
                Recognition::Letter(l) => Some(Invariant::Letter(l)),
                Recognition::New => None,
            },
            _ => det.invariant,
        };
        Some(Discovery {
            strategy: det.strategy,
            invariant,
            recognised: self.recognised,
            probabilities: Some(det.probabilities),
            weights: strategy::weights(&det.probabilities),
            metric: self.metric.clone(),
            tied: det.tied.clone(),
        })
    }
}
