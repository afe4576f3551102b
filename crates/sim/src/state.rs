//! A snapshot of the simulation's integration state, to compare, digest and restore.

/// Everything that determines the future of an awake [`crate::Simulation`] given the same
/// commands: time, positions, velocities, actuator state, controls and the solver's warm
/// start. A sleeping island's latent state is not in it ([`crate::Simulation::state`]): a
/// [`crate::Checkpoint`] is the bit-identical save of a simulation whose boxes sleep.
#[derive(Debug, Clone, PartialEq)]
pub struct SimState {
    /// Physics steps taken since reset.
    pub steps: u64,
    /// Simulation time (s).
    pub time: f64,
    /// `qpos` (nq).
    pub qpos: Vec<f64>,
    /// `qvel` (nv).
    pub qvel: Vec<f64>,
    /// `act` (na).
    pub act: Vec<f64>,
    /// `ctrl` (nu).
    pub ctrl: Vec<f64>,
    /// `qacc_warmstart` (nv): without it a restored run is close but not bit-identical.
    pub qacc_warmstart: Vec<f64>,
}

impl SimState {
    /// A digest of every bit of the state (FNV-1a over the IEEE-754 words), for determinism
    /// checks and golden files.
    pub fn digest(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |x: u64| {
            for b in x.to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        };
        eat(self.steps);
        eat(self.time.to_bits());
        for v in [
            &self.qpos,
            &self.qvel,
            &self.act,
            &self.ctrl,
            &self.qacc_warmstart,
        ] {
            eat(v.len() as u64);
            v.iter().for_each(|x| eat(x.to_bits()));
        }
        h
    }
}
