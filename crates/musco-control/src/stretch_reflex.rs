//! Spinal stretch reflex: a delayed proportional–derivative feedback of
//! each muscle's fibre length and velocity added to a feed-forward
//! excitation (the muscle-level feedback of e.g. Geyer & Herr 2010, and of
//! the "servo" reflex models reviewed by Kistemaker et al. 2006):
//!
//! ```text
//! e_i(t) = clamp( e_ff,i(t)
//!                 + kp_i·(l_MTC,ref,i(t) − l_CE,i(t−Δ) − l_SE,i)
//!                 + kd_i·(−v_CE,i(t−Δ)),
//!                 e_min,i, e_max,i )
//! ```
//!
//! `l_MTC,ref − l_SE` is the reference fibre length implied by a reference
//! musculotendon length and a (constant) series-elastic length, so the
//! length term is the fibre stretch beyond its reference, seen by the spinal
//! cord after the loop delay Δ (25 ms default: short-latency stretch reflex
//! of the leg). `l_CE` should be measured along the tendon
//! (`l_CE·cos α`) for the difference to be a length error along the path.
//! The delayed signals come from one [`DelayLine`] of `2·nm` signals.

use crate::delay_line::DelayLine;
use crate::error::{check_finite, check_setting, ControlError};

/// Default loop delay Δ [s].
pub const DEFAULT_REFLEX_DELAY: f64 = 0.025;

/// Per-muscle settings of a [`StretchReflex`] (each vector has `nm` values),
/// validated once by [`StretchReflex::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct StretchReflexSettings {
    /// Communication step h [s] (> 0); one [`StretchReflex::step`] per step.
    pub step: f64,
    /// Loop delay Δ [s]. Default 0.025. ≥ 0, a whole multiple of `step`.
    pub delay: f64,
    /// Length gains kp [1/m] (nm). Default 0. Finite.
    pub kp: Vec<f64>,
    /// Velocity gains kd [s/m] (nm). Default 0. Finite.
    pub kd: Vec<f64>,
    /// Series-elastic (tendon) lengths l_SE [m] (nm), e.g. tendon slack
    /// lengths. Default 0. Finite.
    pub tendon_length: Vec<f64>,
    /// Lowest excitation e_min (nm). Default 0. Finite, < `excitation_max`.
    pub excitation_min: Vec<f64>,
    /// Highest excitation e_max (nm). Default 1. Finite, > `excitation_min`.
    pub excitation_max: Vec<f64>,
}

impl StretchReflexSettings {
    /// Defaults for `nm` muscles and communication step `step` [s]: zero
    /// gains and tendon lengths, Δ = 25 ms, excitations in [0, 1].
    pub fn new(nm: usize, step: f64) -> Self {
        StretchReflexSettings {
            step,
            delay: DEFAULT_REFLEX_DELAY,
            kp: vec![0.0; nm],
            kd: vec![0.0; nm],
            tendon_length: vec![0.0; nm],
            excitation_min: vec![0.0; nm],
            excitation_max: vec![1.0; nm],
        }
    }

    /// Number of muscles nm.
    pub fn nm(&self) -> usize {
        self.kp.len()
    }

    /// Checks every field against its documented bounds.
    pub fn validate(&self) -> Result<(), ControlError> {
        let nm = self.nm();
        check_finite("kp", &self.kp, nm)?;
        check_finite("kd", &self.kd, nm)?;
        check_finite("tendon_length", &self.tendon_length, nm)?;
        check_finite("excitation_min", &self.excitation_min, nm)?;
        check_finite("excitation_max", &self.excitation_max, nm)?;
        for (i, (&lo, &hi)) in self
            .excitation_min
            .iter()
            .zip(&self.excitation_max)
            .enumerate()
        {
            check_setting(
                &format!("excitation_max[{i}]"),
                hi,
                hi > lo,
                "must be > excitation_min",
            )?;
        }
        crate::delay_line::steps_in_delay(self.delay, self.step)?;
        Ok(())
    }
}

/// The stretch reflex of `nm` muscles with its delay line and output
/// buffer, allocated once.
#[derive(Debug, Clone)]
pub struct StretchReflex {
    settings: StretchReflexSettings,
    /// Delays [l_CE (nm), v_CE (nm)].
    line: DelayLine,
    /// Current measurement [l_CE, v_CE] (2·nm), the delay line's input.
    measured: Vec<f64>,
    /// Excitations e (nm), the last output.
    excitation: Vec<f64>,
    /// False until the first step primes the delay line.
    primed: bool,
}

impl StretchReflex {
    /// A reflex whose delay line is primed by the first step: before Δ has
    /// passed, the delayed fibre state is the first one measured (as if the
    /// muscles had been still before the start). [`prime`](Self::prime)
    /// sets another history.
    pub fn new(settings: StretchReflexSettings) -> Result<Self, ControlError> {
        settings.validate()?;
        let nm = settings.nm();
        let line = DelayLine::new(2 * nm, settings.delay, settings.step, &vec![0.0; 2 * nm])?;
        Ok(StretchReflex {
            settings,
            line,
            measured: vec![0.0; 2 * nm],
            excitation: vec![0.0; nm],
            primed: false,
        })
    }

    /// The settings.
    pub fn get_settings(&self) -> &StretchReflexSettings {
        &self.settings
    }

    /// Number of muscles nm.
    pub fn nm(&self) -> usize {
        self.settings.nm()
    }

    /// Loop delay in communication steps.
    pub fn delay_steps(&self) -> usize {
        self.line.steps()
    }

    /// The last excitations (nm).
    pub fn get_excitation(&self) -> &[f64] {
        &self.excitation
    }

    /// Sets the delayed history to constant fibre lengths `l_ce` [m] and
    /// velocities `v_ce` [m/s] (nm each).
    pub fn prime(&mut self, l_ce: &[f64], v_ce: &[f64]) -> Result<(), ControlError> {
        let nm = self.nm();
        check_finite("l_ce", l_ce, nm)?;
        check_finite("v_ce", v_ce, nm)?;
        self.measured[..nm].copy_from_slice(l_ce);
        self.measured[nm..].copy_from_slice(v_ce);
        self.line.fill(&self.measured)?;
        self.primed = true;
        Ok(())
    }

    /// Forgets the history: the next step primes the delay line again.
    pub fn reset(&mut self) {
        self.primed = false;
    }

    /// One communication step for all muscles: feed-forward excitations
    /// `e_ff`, reference musculotendon lengths `l_mtc_ref` [m], and the
    /// fibre lengths `l_ce` [m] and velocities `v_ce` [m/s] measured now
    /// (nm each, finite). Returns the excitations (nm). Does not allocate.
    pub fn step(
        &mut self,
        e_ff: &[f64],
        l_mtc_ref: &[f64],
        l_ce: &[f64],
        v_ce: &[f64],
    ) -> Result<&[f64], ControlError> {
        let nm = self.nm();
        check_finite("e_ff", e_ff, nm)?;
        check_finite("l_mtc_ref", l_mtc_ref, nm)?;
        check_finite("l_ce", l_ce, nm)?;
        check_finite("v_ce", v_ce, nm)?;
        self.measured[..nm].copy_from_slice(l_ce);
        self.measured[nm..].copy_from_slice(v_ce);
        if !self.primed {
            self.line.fill(&self.measured)?;
            self.primed = true;
        }
        let delayed = self.line.push(&self.measured)?;
        let (l_del, v_del) = delayed.split_at(nm);
        let s = &self.settings;
        for i in 0..nm {
            let length_error = l_mtc_ref[i] - l_del[i] - s.tendon_length[i];
            let e = e_ff[i] + s.kp[i] * length_error - s.kd[i] * v_del[i];
            self.excitation[i] = e.clamp(s.excitation_min[i], s.excitation_max[i]);
        }
        Ok(&self.excitation)
    }
}
