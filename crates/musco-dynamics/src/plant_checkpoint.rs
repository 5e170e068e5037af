//! Saving and resuming a `Plant` exactly, for a co-simulation shell (the
//! FMU's state serialization and its recovery after a failed advance).
//!
//! Besides time and state, a plant's future depends on its integrator's
//! step size and on ẏ at the step start, which `advance_to` keeps across
//! calls; `set_state` alone discards that derivative and re-evaluates it.
//! These accessors let the shell save it and hand it back, so that a
//! resumed plant continues bit for bit.

use crate::plant::Plant;

impl Plant {
    /// State y (`layout` order) at the start of the integrator's current
    /// step: after `advance_to` returns `Ok`, the state at `time()`; after
    /// it fails, the last accepted state (at the time the error names for
    /// `StepTooSmall` and dynamics errors).
    pub fn accepted_state(&self) -> &[f64] {
        &self.integrator.y0
    }

    /// ẏ at `accepted_state()`, if it is current (None after `set_state`,
    /// `set_controls` or `invalidate`).
    pub fn accepted_derivative(&self) -> Option<&[f64]> {
        self.integrator.f0_valid.then_some(&self.integrator.f0[..])
    }

    /// Sets time and state y and declares `ydot` the derivative there (as
    /// saved from `accepted_derivative` with the same controls), so that the
    /// next `advance_to` does not re-evaluate it. Panics if the lengths are
    /// not `layout.ny`.
    pub fn set_state_and_derivative(&mut self, t: f64, y: &[f64], ydot: &[f64]) {
        assert_eq!(ydot.len(), self.layout.ny, "set_state_and_derivative: ẏ has the wrong length");
        self.set_state(t, y);
        self.integrator.y0.copy_from_slice(y);
        self.integrator.f0.copy_from_slice(ydot);
        self.integrator.f0_valid = true;
    }
}
