//! Transport delay `y(t) = x(t − Δ)` of a vector signal sampled on a fixed
//! communication grid `t_k = t_0 + k·h`.
//!
//! On that grid the delay is exact when `Δ = N·h` for a whole `N`: the value
//! pushed at step `k` comes out, bit for bit, at step `k + N`. No
//! interpolation is done, so a delay that is not a multiple of the step is
//! refused rather than rounded. The ring buffer of `N` samples is allocated
//! once; [`DelayLine::push`] only copies.

use crate::error::{check_finite, check_len, check_setting, ControlError};

/// Relative tolerance on `Δ/h` being a whole number (absorbs the rounding of
/// decimal steps such as 0.025/0.001).
const GRID_TOLERANCE: f64 = 1e-9;

/// The number of whole steps in `delay`, or an error naming the argument.
pub(crate) fn steps_in_delay(delay: f64, step: f64) -> Result<usize, ControlError> {
    check_setting(
        "step",
        step,
        step.is_finite() && step > 0.0,
        "must be finite and > 0",
    )?;
    check_setting(
        "delay",
        delay,
        delay.is_finite() && delay >= 0.0,
        "must be finite and >= 0",
    )?;
    let ratio = delay / step;
    let n = ratio.round();
    if (ratio - n).abs() > GRID_TOLERANCE * n.max(1.0) {
        return Err(ControlError::DelayNotMultipleOfStep { delay, step, ratio });
    }
    if n > 1e8 {
        return Err(ControlError::setting(
            "delay",
            delay,
            "must be at most 1e8 steps",
        ));
    }
    Ok(n as usize)
}

/// A fixed transport delay of `n` signals by `N` communication steps.
#[derive(Debug, Clone)]
pub struct DelayLine {
    /// Number of signals n.
    width: usize,
    /// Delay in steps N.
    steps: usize,
    /// Delay Δ [s].
    delay: f64,
    /// Communication step h [s].
    step: f64,
    /// N samples of n values, oldest at `head` (N·n).
    buffer: Vec<f64>,
    /// Slot of the oldest sample.
    head: usize,
    /// The last output (n).
    output: Vec<f64>,
}

impl DelayLine {
    /// A delay of `delay` [s] (≥ 0, a whole multiple of `step`) for `width`
    /// signals sampled every `step` [s] (> 0). Until `N` samples have been
    /// pushed the output is `initial` (`width` values, all finite).
    pub fn new(width: usize, delay: f64, step: f64, initial: &[f64]) -> Result<Self, ControlError> {
        let steps = steps_in_delay(delay, step)?;
        check_finite("initial", initial, width)?;
        let mut line = DelayLine {
            width,
            steps,
            delay,
            step,
            buffer: vec![0.0; steps * width],
            head: 0,
            output: initial.to_vec(),
        };
        line.fill_unchecked(initial);
        Ok(line)
    }

    /// Number of signals n.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Delay N in communication steps.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Delay Δ [s].
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// Communication step h [s].
    pub fn step(&self) -> f64 {
        self.step
    }

    /// Sets the whole history to `values` (`width` values): the next `N`
    /// outputs are `values`, as if the signal had been constant.
    pub fn fill(&mut self, values: &[f64]) -> Result<(), ControlError> {
        check_len("values", values, self.width)?;
        self.fill_unchecked(values);
        Ok(())
    }

    fn fill_unchecked(&mut self, values: &[f64]) {
        for slot in self.buffer.chunks_exact_mut(self.width.max(1)) {
            slot.copy_from_slice(values);
        }
        self.output.copy_from_slice(values);
        self.head = 0;
    }

    /// Pushes the sample `x(t_k)` (`width` values) and returns `x(t_k − Δ)`:
    /// the sample pushed `N` calls earlier (or the initial history). With
    /// `N = 0` the output is `input`.
    pub fn push(&mut self, input: &[f64]) -> Result<&[f64], ControlError> {
        check_len("input", input, self.width)?;
        if self.steps == 0 {
            self.output.copy_from_slice(input);
            return Ok(&self.output);
        }
        let n = self.width;
        let slot = &mut self.buffer[self.head * n..(self.head + 1) * n];
        self.output.copy_from_slice(slot);
        slot.copy_from_slice(input);
        self.head = if self.head + 1 == self.steps {
            0
        } else {
            self.head + 1
        };
        Ok(&self.output)
    }

    /// The last value returned by [`push`](Self::push) (or the initial
    /// history before the first push).
    pub fn get_output(&self) -> &[f64] {
        &self.output
    }
}
