//! PID controller in the discrete form of Åström & Hägglund (*Advanced PID
//! Control*, 2006, §3.5 and §13.6): derivative on the measurement with a
//! first-order filter, forward-Euler integral, output limits and
//! anti-windup by conditional integration (clamping) or back-calculation.
//!
//! With error `e_k = r_k − y_k` and step `h_k`, one call computes
//!
//! ```text
//! P_k = kp·e_k
//! D_k = (T_f·D_{k−1} − kd·(y_k − y_{k−1})) / (T_f + h_k)      (D_0 = 0)
//! v_k = P_k + I_k + D_k,    u_k = clamp(v_k, u_min, u_max)
//! I_{k+1} = I_k + ki·h_k·e_k                                   (no anti-windup)
//!         = I_k + ki·h_k·e_k   unless v_k > u_max and ki·e_k > 0,
//!                              or v_k < u_min and ki·e_k < 0    (clamping)
//!         = I_k + ki·h_k·e_k + (h_k/T_t)·(u_k − v_k)           (back-calculation)
//! ```
//!
//! `D_k` is the backward-Euler discretisation of `−kd·s/(T_f·s + 1)·y`; with
//! `T_f = 0` it is the plain backward difference `−kd·(y_k − y_{k−1})/h_k`.
//! Differentiating the measurement instead of the error avoids the
//! derivative kick on setpoint steps; `D_0 = 0` avoids a kick at start.

use crate::error::{check_setting, ControlError};

/// How the integral is kept from winding up while the output saturates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AntiWindup {
    /// No protection: the integral keeps integrating the error.
    None,
    /// Conditional integration: the integral is frozen while the
    /// unsaturated output is beyond a limit and the error drives it further.
    Clamping,
    /// Back-calculation: the integral is driven towards the saturated
    /// output with time constant `tracking_time` [s] (> 0; Åström & Hägglund
    /// suggest `√(T_i·T_d)` with `T_i = kp/ki`, `T_d = kd/kp`).
    BackCalculation {
        /// Tracking time constant T_t [s], > 0.
        tracking_time: f64,
    },
}

/// Settings of a [`Pid`], validated once by [`Pid::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidSettings {
    /// Proportional gain kp [output/input]. Default 1. Finite.
    pub kp: f64,
    /// Integral gain ki [output/(input·s)]. Default 0. Finite.
    pub ki: f64,
    /// Derivative gain kd [output·s/input]. Default 0. Finite.
    pub kd: f64,
    /// Time constant T_f of the derivative's first-order filter [s].
    /// Default 0 (no filter). ≥ 0, finite.
    pub derivative_filter_time: f64,
    /// Lower output limit u_min. Default −∞. < `output_max`.
    pub output_min: f64,
    /// Upper output limit u_max. Default +∞. > `output_min`.
    pub output_max: f64,
    /// Anti-windup scheme. Default [`AntiWindup::Clamping`].
    pub anti_windup: AntiWindup,
}

impl Default for PidSettings {
    fn default() -> Self {
        PidSettings {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
            derivative_filter_time: 0.0,
            output_min: f64::NEG_INFINITY,
            output_max: f64::INFINITY,
            anti_windup: AntiWindup::Clamping,
        }
    }
}

impl PidSettings {
    /// Checks every field against its documented bounds.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_setting("kp", self.kp, self.kp.is_finite(), "must be finite")?;
        check_setting("ki", self.ki, self.ki.is_finite(), "must be finite")?;
        check_setting("kd", self.kd, self.kd.is_finite(), "must be finite")?;
        let tf = self.derivative_filter_time;
        check_setting(
            "derivative_filter_time",
            tf,
            tf.is_finite() && tf >= 0.0,
            "must be finite and >= 0",
        )?;
        check_setting(
            "output_min",
            self.output_min,
            self.output_min < f64::INFINITY,
            "must be < +inf",
        )?;
        check_setting(
            "output_max",
            self.output_max,
            self.output_max > self.output_min,
            "must be > output_min",
        )?;
        if let AntiWindup::BackCalculation { tracking_time } = self.anti_windup {
            check_setting(
                "tracking_time",
                tracking_time,
                tracking_time.is_finite() && tracking_time > 0.0,
                "must be finite and > 0",
            )?;
        }
        Ok(())
    }
}

/// A scalar PID controller with output limits and anti-windup.
#[derive(Debug, Clone)]
pub struct Pid {
    settings: PidSettings,
    /// Integral term I_k [output units].
    integral: f64,
    /// Filtered derivative term D_{k−1} [output units].
    derivative: f64,
    /// Previous measurement y_{k−1}; `None` before the first step.
    previous_measurement: Option<f64>,
}

impl Pid {
    /// A controller at rest (zero integral, no previous measurement).
    pub fn new(settings: PidSettings) -> Result<Self, ControlError> {
        settings.validate()?;
        Ok(Pid {
            settings,
            integral: 0.0,
            derivative: 0.0,
            previous_measurement: None,
        })
    }

    /// The settings.
    pub fn get_settings(&self) -> &PidSettings {
        &self.settings
    }

    /// The integral term I_k that the next step will use [output units].
    pub fn get_integral(&self) -> f64 {
        self.integral
    }

    /// Sets the integral term (e.g. for bumpless transfer from another
    /// controller).
    pub fn set_integral(&mut self, value: f64) {
        self.integral = value;
    }

    /// Back to rest: zero integral and derivative, no previous measurement.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.previous_measurement = None;
    }

    /// One control step of length `dt` [s] (> 0): returns the limited
    /// output u_k for `setpoint` r_k and `measurement` y_k, and updates the
    /// state. Errors (state unchanged) on a non-positive `dt` or non-finite
    /// input.
    pub fn step(&mut self, dt: f64, setpoint: f64, measurement: f64) -> Result<f64, ControlError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ControlError::setting("dt", dt, "must be finite and > 0"));
        }
        if !setpoint.is_finite() {
            return Err(ControlError::NotFinite {
                argument: "setpoint",
                index: 0,
                value: setpoint,
            });
        }
        if !measurement.is_finite() {
            return Err(ControlError::NotFinite {
                argument: "measurement",
                index: 0,
                value: measurement,
            });
        }
        let s = &self.settings;
        let e = setpoint - measurement;
        let p = s.kp * e;
        let d = match self.previous_measurement {
            None => 0.0,
            Some(y_prev) => {
                let tf = s.derivative_filter_time;
                (tf * self.derivative - s.kd * (measurement - y_prev)) / (tf + dt)
            }
        };
        let v = p + self.integral + d;
        let u = v.clamp(s.output_min, s.output_max);
        let increment = s.ki * dt * e;
        self.integral += match s.anti_windup {
            AntiWindup::None => increment,
            AntiWindup::Clamping => {
                let winding_up =
                    (v > s.output_max && increment > 0.0) || (v < s.output_min && increment < 0.0);
                if winding_up {
                    0.0
                } else {
                    increment
                }
            }
            AntiWindup::BackCalculation { tracking_time } => {
                increment + dt / tracking_time * (u - v)
            }
        };
        self.derivative = d;
        self.previous_measurement = Some(measurement);
        Ok(u)
    }
}
