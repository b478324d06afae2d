//! Sensor models of the SIL runner: what the flight computer sees of the true aircraft.
//!
//! Inputs are the true quantities of one instant ([`TruthSample`]); each sensor samples
//! them on its own grid (`t = n / rate`) and delivers a [`Reading`] with a valid flag and
//! its times; [`SensorSuite::sample`] returns a [`SensorFrame`] whenever any sensor
//! updated. Sensors: IMU (body rates, specific force, attitude estimate), pitot airspeed,
//! barometric altitude, angle-of-attack vane, GPS position and velocity (NED).
//!
//! # Measurement model
//!
//! Per channel `i`, at sample `n` taken at time `t_n`:
//!
//! `y_n = Q( x(t_n) + b + ḃ t_n + d_n + σ ε_n + f )`, delivered `k` samples later,
//!
//! - `x` the true value, `b` the constant bias, `ḃ` a deterministic drift rate (barometer
//!   only), `f` an injected bias fault ([`SensorSuite::set_bias_fault`]);
//! - `σ ε_n` white noise, `ε_n` standard normal, `σ²` the configured variance — a
//!   **discrete per-sample variance** at the sensor's rate, not a spectral density;
//! - `d_n = d_{n−1} + q √(t_n − t_{n−1}) η_n` a random walk of density `q` [unit/√s]
//!   starting at 0 (so `Var d(t) = q² t`), `η_n` standard normal;
//! - `Q(y) = s · round(y/s)` the quantization to the step `s` (none for `s = 0`);
//! - the transport delay of `k` samples is a ring buffer of `k` entries: sample `n` is
//!   delivered with sample `n + k`; the first `k` deliveries are invalid.
//!
//! A sample is invalid when it drops out (randomly with the configured probability, or by
//! an injected [`SensorFault::Dropout`]), when a value is not finite, and — for the α vane
//! — when the true airspeed is below the vane's threshold (valid at and above 11 m/s,
//! METHODS §3.5). A
//! [`SensorFault::Stuck`] sensor repeats its last measurement. An invalid reading keeps
//! the last valid value (zero before any) and must not be used.
//!
//! Euler angles are measured as angles (noise added to the true 3-2-1 angles of `q_nb`),
//! with roll and yaw wrapped back to `(−π, π]`.
//!
//! # Noise figures (METHODS §3.6) and how their units are read
//!
//! METHODS gives variances with prefixed units: Euler angles (2.013, 9.682) µrad², body
//! rates (1.164, 0.683, 0.973) µrad²/s², accelerations (99.2, 124.3, 196.0) µm²/s⁴. The
//! prefix is read as applying to the whole squared unit, `µ(rad²) = 10⁻⁶ rad²`:
//!
//! - attitude 2.013·10⁻⁶ and 9.682·10⁻⁶ rad² (σ = 1.42 and 3.11 mrad, 0.08° and 0.18°);
//! - rates 1.164, 0.683, 0.973 ·10⁻⁶ rad²/s² (σ ≈ 1.08, 0.83, 0.99 mrad/s ≈ 0.06°/s);
//! - accelerations 99.2, 124.3, 196.0 ·10⁻⁶ m²/s⁴ (σ ≈ 10.0, 11.1, 14.0 mm/s² ≈ 1 mg).
//!
//! These are ordinary per-sample figures of a MEMS IMU at 100 Hz; the other reading,
//! `(µrad)² = 10⁻¹² rad²`, would mean σ ≈ 1.4 µrad (0.00008°) and σ ≈ 10 µm/s², far below
//! what such sensors resolve. The Euler figures are two, read as (roll, pitch); the yaw
//! variance is not given and defaults to the pitch value. The pitot figure 33.2612 m²/s²
//! (σ = 5.77 m/s) is a variance of the airspeed itself — consistent with METHODS's remark
//! that a moving average of about 71 samples brings it to R ≈ 0.48 (33.26/71 = 0.47). The
//! barometer has 1.2015 m² (σ = 1.10 m); its "drift of about 2 mm/s" is read as a random
//! walk of density 2 mm/√s (1σ drift of 2 mm after 1 s, growing as √t: 0.12 m after an
//! hour); the alternative reading, a steady 2 mm/s ramp, is available as
//! `drift_rate_mps`. The α-vane accuracy 0.004 rad is a 1σ figure: variance
//! 1.6·10⁻⁵ rad². GPS figures are not in METHODS; the defaults are those of a plain
//! single-frequency receiver: σ = 1.5 m horizontal, 3 m vertical, 0.1 m/s and 0.2 m/s,
//! 10 Hz.
//!
//! # Determinism
//!
//! Each sensor draws from two streams of [`fdm_core::random`] derived from the suite's
//! seed (noise and dropouts), and every sample draws the same number of values whatever
//! the configuration (two normals per channel and one uniform), so one seed gives one
//! sequence and changing, say, a dropout probability leaves the noise unchanged.
use crate::error::{Error, Result};
use fdm_core::quaternion::{EulerAngles, Quaternion};
use fdm_core::random::{stream, Pcg32};
use fdm_core::Vector3;
use serde::Deserialize;
use std::f64::consts::PI;
use std::path::Path;

/// The most samples a sensor may be delayed by.
pub const MAX_DELAY_SAMPLES: usize = 10_000;
/// Base of the sensors' stream ids within a scenario seed (see [`fdm_core::random`]).
pub const SENSOR_STREAM_BASE: u64 = 0x5345_4e53_0000_0000; // "SENS"

/// The true quantities the sensors measure, at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TruthSample {
    /// Inertial angular rate, body axes [rad/s] (what a gyro senses).
    pub omega_b_radps: Vector3<f64>,
    /// Specific force `a − g`, body axes [m/s²] (what an accelerometer senses).
    pub specific_force_b_mps2: Vector3<f64>,
    /// Attitude, body to NED.
    pub q_nb: Quaternion,
    /// True airspeed [m/s].
    pub airspeed_mps: f64,
    /// Altitude \[m\].
    pub altitude_m: f64,
    /// Angle of attack \[rad\].
    pub alpha_rad: f64,
    /// Position, NED \[m\].
    pub pos_ned_m: Vector3<f64>,
    /// Earth-relative velocity, NED [m/s].
    pub v_ned_mps: Vector3<f64>,
}

// ---------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------

/// The IMU: gyros, accelerometers and the attitude estimate, sampled together.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImuConfig {
    /// Sample rate \[Hz\].
    pub rate_hz: f64,
    /// Transport delay \[samples\].
    pub delay_samples: usize,
    /// Probability that a sample drops out [-].
    pub dropout_probability: f64,
    /// Body-rate noise variances, x y z [rad²/s²] (METHODS: 1.164, 0.683, 0.973 ·10⁻⁶).
    pub gyro_noise_variance_rad2ps2: [f64; 3],
    /// Body-rate biases [rad/s].
    pub gyro_bias_radps: [f64; 3],
    /// Body-rate random-walk densities [rad/s/√s].
    pub gyro_random_walk_radps_per_sqrt_s: [f64; 3],
    /// Body-rate quantization step [rad/s] (0: none).
    pub gyro_quantization_radps: f64,
    /// Specific-force noise variances, x y z [m²/s⁴] (METHODS: 99.2, 124.3, 196.0 ·10⁻⁶).
    pub accel_noise_variance_m2ps4: [f64; 3],
    /// Specific-force biases [m/s²].
    pub accel_bias_mps2: [f64; 3],
    /// Specific-force random-walk densities [m/s²/√s].
    pub accel_random_walk_mps2_per_sqrt_s: [f64; 3],
    /// Specific-force quantization step [m/s²] (0: none).
    pub accel_quantization_mps2: f64,
    /// Attitude noise variances, roll pitch yaw \[rad²\] (METHODS: 2.013, 9.682 ·10⁻⁶; yaw
    /// taken equal to pitch).
    pub attitude_noise_variance_rad2: [f64; 3],
    /// Attitude biases \[rad\].
    pub attitude_bias_rad: [f64; 3],
    /// Attitude random-walk densities [rad/√s].
    pub attitude_random_walk_rad_per_sqrt_s: [f64; 3],
    /// Attitude quantization step \[rad\] (0: none).
    pub attitude_quantization_rad: f64,
}

impl Default for ImuConfig {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            delay_samples: 0,
            dropout_probability: 0.0,
            gyro_noise_variance_rad2ps2: [1.164e-6, 0.683e-6, 0.973e-6],
            gyro_bias_radps: [0.0; 3],
            gyro_random_walk_radps_per_sqrt_s: [0.0; 3],
            gyro_quantization_radps: 0.0,
            accel_noise_variance_m2ps4: [99.2e-6, 124.3e-6, 196.0e-6],
            accel_bias_mps2: [0.0; 3],
            accel_random_walk_mps2_per_sqrt_s: [0.0; 3],
            accel_quantization_mps2: 0.0,
            attitude_noise_variance_rad2: [2.013e-6, 9.682e-6, 9.682e-6],
            attitude_bias_rad: [0.0; 3],
            attitude_random_walk_rad_per_sqrt_s: [0.0; 3],
            attitude_quantization_rad: 0.0,
        }
    }
}

/// The pitot-static airspeed.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PitotConfig {
    /// Sample rate \[Hz\].
    pub rate_hz: f64,
    /// Transport delay \[samples\].
    pub delay_samples: usize,
    /// Probability that a sample drops out [-].
    pub dropout_probability: f64,
    /// Airspeed noise variance [m²/s²] (METHODS: 33.2612).
    pub noise_variance_m2ps2: f64,
    /// Airspeed bias [m/s].
    pub bias_mps: f64,
    /// Airspeed random-walk density [m/s/√s].
    pub random_walk_mps_per_sqrt_s: f64,
    /// Quantization step [m/s] (0: none).
    pub quantization_mps: f64,
}

impl Default for PitotConfig {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            delay_samples: 0,
            dropout_probability: 0.0,
            noise_variance_m2ps2: 33.2612,
            bias_mps: 0.0,
            random_walk_mps_per_sqrt_s: 0.0,
            quantization_mps: 0.0,
        }
    }
}

/// The barometric altimeter.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BarometerConfig {
    /// Sample rate \[Hz\].
    pub rate_hz: f64,
    /// Transport delay \[samples\].
    pub delay_samples: usize,
    /// Probability that a sample drops out [-].
    pub dropout_probability: f64,
    /// Altitude noise variance \[m²\] (METHODS: 1.2015).
    pub noise_variance_m2: f64,
    /// Altitude bias \[m\].
    pub bias_m: f64,
    /// Random-walk drift density [m/√s] (METHODS' 2 mm/s read as 0.002 m/√s).
    pub random_walk_m_per_sqrt_s: f64,
    /// Deterministic drift rate [m/s], multiplied by the sample time.
    pub drift_rate_mps: f64,
    /// Quantization step \[m\] (0: none).
    pub quantization_m: f64,
}

impl Default for BarometerConfig {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            delay_samples: 0,
            dropout_probability: 0.0,
            noise_variance_m2: 1.2015,
            bias_m: 0.0,
            random_walk_m_per_sqrt_s: 0.002,
            drift_rate_mps: 0.0,
            quantization_m: 0.0,
        }
    }
}

/// The angle-of-attack vane.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlphaVaneConfig {
    /// Sample rate \[Hz\].
    pub rate_hz: f64,
    /// Transport delay \[samples\].
    pub delay_samples: usize,
    /// Probability that a sample drops out [-].
    pub dropout_probability: f64,
    /// Noise variance \[rad²\] (METHODS: accuracy 0.004 rad as 1σ, 1.6·10⁻⁵ rad²).
    pub noise_variance_rad2: f64,
    /// Bias \[rad\].
    pub bias_rad: f64,
    /// Random-walk density [rad/√s].
    pub random_walk_rad_per_sqrt_s: f64,
    /// Quantization step \[rad\] (0: none).
    pub quantization_rad: f64,
    /// True airspeed below which the vane does not align and reads invalid [m/s]
    /// (METHODS: 11).
    pub min_airspeed_mps: f64,
}

impl Default for AlphaVaneConfig {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            delay_samples: 0,
            dropout_probability: 0.0,
            noise_variance_rad2: 0.004 * 0.004,
            bias_rad: 0.0,
            random_walk_rad_per_sqrt_s: 0.0,
            quantization_rad: 0.0,
            min_airspeed_mps: 11.0,
        }
    }
}

/// The GPS receiver: NED position and velocity.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GpsConfig {
    /// Sample rate \[Hz\].
    pub rate_hz: f64,
    /// Transport delay \[samples\].
    pub delay_samples: usize,
    /// Probability that a sample drops out [-].
    pub dropout_probability: f64,
    /// Position noise variances, N E D \[m²\].
    pub position_noise_variance_m2: [f64; 3],
    /// Position biases \[m\].
    pub position_bias_m: [f64; 3],
    /// Position random-walk densities [m/√s].
    pub position_random_walk_m_per_sqrt_s: [f64; 3],
    /// Position quantization step \[m\] (0: none).
    pub position_quantization_m: f64,
    /// Velocity noise variances, N E D [m²/s²].
    pub velocity_noise_variance_m2ps2: [f64; 3],
    /// Velocity biases [m/s].
    pub velocity_bias_mps: [f64; 3],
    /// Velocity random-walk densities [m/s/√s].
    pub velocity_random_walk_mps_per_sqrt_s: [f64; 3],
    /// Velocity quantization step [m/s] (0: none).
    pub velocity_quantization_mps: f64,
}

impl Default for GpsConfig {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            delay_samples: 0,
            dropout_probability: 0.0,
            position_noise_variance_m2: [2.25, 2.25, 9.0],
            position_bias_m: [0.0; 3],
            position_random_walk_m_per_sqrt_s: [0.0; 3],
            position_quantization_m: 0.0,
            velocity_noise_variance_m2ps2: [0.01, 0.01, 0.04],
            velocity_bias_mps: [0.0; 3],
            velocity_random_walk_mps_per_sqrt_s: [0.0; 3],
            velocity_quantization_mps: 0.0,
        }
    }
}

/// Every sensor's configuration; missing tables and keys take the defaults above.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSuiteConfig {
    /// The IMU.
    pub imu: ImuConfig,
    /// The pitot airspeed.
    pub pitot: PitotConfig,
    /// The barometric altimeter.
    pub barometer: BarometerConfig,
    /// The α vane.
    pub alpha_vane: AlphaVaneConfig,
    /// The GPS receiver.
    pub gps: GpsConfig,
}

/// Checks one configuration entry, naming `key` in `file`.
struct Checker<'a> {
    file: &'a Path,
}

impl Checker<'_> {
    fn fail(&self, key: &str, reason: String) -> Error {
        Error::config(self.file, key, reason)
    }

    fn rate(&self, key: &str, v: f64) -> Result<()> {
        if v.is_finite() && v > 0.0 && v <= 1e6 {
            Ok(())
        } else {
            Err(self.fail(key, format!("must be a rate in (0, 1e6] Hz, got {v}")))
        }
    }

    fn non_negative(&self, key: &str, values: &[f64]) -> Result<()> {
        match values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
            None => Ok(()),
            Some(v) => Err(self.fail(key, format!("must be finite and ≥ 0, got {v}"))),
        }
    }

    fn finite(&self, key: &str, values: &[f64]) -> Result<()> {
        match values.iter().find(|v| !v.is_finite()) {
            None => Ok(()),
            Some(v) => Err(self.fail(key, format!("must be finite, got {v}"))),
        }
    }

    fn common(&self, prefix: &str, rate_hz: f64, delay: usize, dropout: f64) -> Result<()> {
        self.rate(&format!("{prefix}.rate_hz"), rate_hz)?;
        if delay > MAX_DELAY_SAMPLES {
            return Err(self.fail(
                &format!("{prefix}.delay_samples"),
                format!("must be at most {MAX_DELAY_SAMPLES}, got {delay}"),
            ));
        }
        if !(0.0..=1.0).contains(&dropout) {
            return Err(self.fail(
                &format!("{prefix}.dropout_probability"),
                format!("must be in [0, 1], got {dropout}"),
            ));
        }
        Ok(())
    }
}

impl SensorSuiteConfig {
    /// The same sensors without their random errors: every noise variance, random walk
    /// and dropout probability zero; rates, delays, biases and quantization kept (what
    /// a linear analysis of the loop, such as a margin sweep, should see).
    pub fn without_random_errors(&self) -> Self {
        let mut c = self.clone();
        let i = &mut c.imu;
        i.dropout_probability = 0.0;
        i.gyro_noise_variance_rad2ps2 = [0.0; 3];
        i.gyro_random_walk_radps_per_sqrt_s = [0.0; 3];
        i.accel_noise_variance_m2ps4 = [0.0; 3];
        i.accel_random_walk_mps2_per_sqrt_s = [0.0; 3];
        i.attitude_noise_variance_rad2 = [0.0; 3];
        i.attitude_random_walk_rad_per_sqrt_s = [0.0; 3];
        let p = &mut c.pitot;
        p.dropout_probability = 0.0;
        p.noise_variance_m2ps2 = 0.0;
        p.random_walk_mps_per_sqrt_s = 0.0;
        let b = &mut c.barometer;
        b.dropout_probability = 0.0;
        b.noise_variance_m2 = 0.0;
        b.random_walk_m_per_sqrt_s = 0.0;
        let a = &mut c.alpha_vane;
        a.dropout_probability = 0.0;
        a.noise_variance_rad2 = 0.0;
        a.random_walk_rad_per_sqrt_s = 0.0;
        let g = &mut c.gps;
        g.dropout_probability = 0.0;
        g.position_noise_variance_m2 = [0.0; 3];
        g.position_random_walk_m_per_sqrt_s = [0.0; 3];
        g.velocity_noise_variance_m2ps2 = [0.0; 3];
        g.velocity_random_walk_mps_per_sqrt_s = [0.0; 3];
        c
    }

    /// Checks every value (rates positive, variances, densities and steps non-negative,
    /// biases finite, delays at most [`MAX_DELAY_SAMPLES`], probabilities in [0, 1]);
    /// errors name `file` and the dotted key.
    pub fn validate(&self, file: &Path) -> Result<()> {
        let c = Checker { file };
        let i = &self.imu;
        c.common("imu", i.rate_hz, i.delay_samples, i.dropout_probability)?;
        c.non_negative(
            "imu.gyro_noise_variance_rad2ps2",
            &i.gyro_noise_variance_rad2ps2,
        )?;
        c.finite("imu.gyro_bias_radps", &i.gyro_bias_radps)?;
        c.non_negative(
            "imu.gyro_random_walk_radps_per_sqrt_s",
            &i.gyro_random_walk_radps_per_sqrt_s,
        )?;
        c.non_negative("imu.gyro_quantization_radps", &[i.gyro_quantization_radps])?;
        c.non_negative(
            "imu.accel_noise_variance_m2ps4",
            &i.accel_noise_variance_m2ps4,
        )?;
        c.finite("imu.accel_bias_mps2", &i.accel_bias_mps2)?;
        c.non_negative(
            "imu.accel_random_walk_mps2_per_sqrt_s",
            &i.accel_random_walk_mps2_per_sqrt_s,
        )?;
        c.non_negative("imu.accel_quantization_mps2", &[i.accel_quantization_mps2])?;
        c.non_negative(
            "imu.attitude_noise_variance_rad2",
            &i.attitude_noise_variance_rad2,
        )?;
        c.finite("imu.attitude_bias_rad", &i.attitude_bias_rad)?;
        c.non_negative(
            "imu.attitude_random_walk_rad_per_sqrt_s",
            &i.attitude_random_walk_rad_per_sqrt_s,
        )?;
        c.non_negative(
            "imu.attitude_quantization_rad",
            &[i.attitude_quantization_rad],
        )?;

        let p = &self.pitot;
        c.common("pitot", p.rate_hz, p.delay_samples, p.dropout_probability)?;
        c.non_negative("pitot.noise_variance_m2ps2", &[p.noise_variance_m2ps2])?;
        c.finite("pitot.bias_mps", &[p.bias_mps])?;
        c.non_negative(
            "pitot.random_walk_mps_per_sqrt_s",
            &[p.random_walk_mps_per_sqrt_s],
        )?;
        c.non_negative("pitot.quantization_mps", &[p.quantization_mps])?;

        let b = &self.barometer;
        c.common(
            "barometer",
            b.rate_hz,
            b.delay_samples,
            b.dropout_probability,
        )?;
        c.non_negative("barometer.noise_variance_m2", &[b.noise_variance_m2])?;
        c.finite("barometer.bias_m", &[b.bias_m])?;
        c.non_negative(
            "barometer.random_walk_m_per_sqrt_s",
            &[b.random_walk_m_per_sqrt_s],
        )?;
        c.finite("barometer.drift_rate_mps", &[b.drift_rate_mps])?;
        c.non_negative("barometer.quantization_m", &[b.quantization_m])?;

        let a = &self.alpha_vane;
        c.common(
            "alpha_vane",
            a.rate_hz,
            a.delay_samples,
            a.dropout_probability,
        )?;
        c.non_negative("alpha_vane.noise_variance_rad2", &[a.noise_variance_rad2])?;
        c.finite("alpha_vane.bias_rad", &[a.bias_rad])?;
        c.non_negative(
            "alpha_vane.random_walk_rad_per_sqrt_s",
            &[a.random_walk_rad_per_sqrt_s],
        )?;
        c.non_negative("alpha_vane.quantization_rad", &[a.quantization_rad])?;
        c.non_negative("alpha_vane.min_airspeed_mps", &[a.min_airspeed_mps])?;

        let g = &self.gps;
        c.common("gps", g.rate_hz, g.delay_samples, g.dropout_probability)?;
        c.non_negative(
            "gps.position_noise_variance_m2",
            &g.position_noise_variance_m2,
        )?;
        c.finite("gps.position_bias_m", &g.position_bias_m)?;
        c.non_negative(
            "gps.position_random_walk_m_per_sqrt_s",
            &g.position_random_walk_m_per_sqrt_s,
        )?;
        c.non_negative("gps.position_quantization_m", &[g.position_quantization_m])?;
        c.non_negative(
            "gps.velocity_noise_variance_m2ps2",
            &g.velocity_noise_variance_m2ps2,
        )?;
        c.finite("gps.velocity_bias_mps", &g.velocity_bias_mps)?;
        c.non_negative(
            "gps.velocity_random_walk_mps_per_sqrt_s",
            &g.velocity_random_walk_mps_per_sqrt_s,
        )?;
        c.non_negative(
            "gps.velocity_quantization_mps",
            &[g.velocity_quantization_mps],
        )?;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Readings, faults
// ---------------------------------------------------------------------------------------

/// One sensor's latest output.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reading<T> {
    /// The measured value (the last valid one when `valid` is false; zero before any).
    pub value: T,
    /// Whether `value` is a measurement delivered now or earlier and still usable.
    pub valid: bool,
    /// Whether the sensor delivered this reading in the current [`SensorSuite::sample`].
    pub fresh: bool,
    /// When the reading was delivered \[s\] (`NaN` before the first delivery).
    pub sample_time_s: f64,
    /// When the truth it shows was sampled \[s\]: the delivery time less the transport
    /// delay (`NaN` before the first delivery).
    pub truth_time_s: f64,
}

/// What the IMU measures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuReading {
    /// Body rates [rad/s].
    pub omega_b_radps: Vector3<f64>,
    /// Specific force, body axes [m/s²].
    pub specific_force_b_mps2: Vector3<f64>,
    /// Attitude estimate, 3-2-1 Euler angles \[rad\].
    pub euler: EulerAngles,
}

/// What the GPS measures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GpsReading {
    /// Position, NED \[m\].
    pub pos_ned_m: Vector3<f64>,
    /// Velocity, NED [m/s].
    pub v_ned_mps: Vector3<f64>,
}

/// Everything the sensors show at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SensorFrame {
    /// The time of the [`SensorSuite::sample`] call \[s\].
    pub time_s: f64,
    /// The IMU.
    pub imu: Reading<ImuReading>,
    /// Pitot airspeed [m/s].
    pub airspeed_mps: Reading<f64>,
    /// Barometric altitude \[m\].
    pub baro_altitude_m: Reading<f64>,
    /// α vane \[rad\].
    pub alpha_rad: Reading<f64>,
    /// GPS position and velocity.
    pub gps: Reading<GpsReading>,
}

/// The sensors of a suite.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SensorId {
    /// The IMU.
    Imu,
    /// The pitot airspeed.
    Pitot,
    /// The barometric altimeter.
    Barometer,
    /// The α vane.
    AlphaVane,
    /// The GPS receiver.
    Gps,
}

/// One measured quantity, for [`SensorSuite::set_bias_fault`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// IMU body rate x [rad/s].
    RateX,
    /// IMU body rate y [rad/s].
    RateY,
    /// IMU body rate z [rad/s].
    RateZ,
    /// IMU specific force x [m/s²].
    SpecificForceX,
    /// IMU specific force y [m/s²].
    SpecificForceY,
    /// IMU specific force z [m/s²].
    SpecificForceZ,
    /// IMU roll \[rad\].
    Roll,
    /// IMU pitch \[rad\].
    Pitch,
    /// IMU yaw \[rad\].
    Yaw,
    /// Pitot airspeed [m/s].
    Airspeed,
    /// Barometric altitude \[m\].
    BaroAltitude,
    /// α vane \[rad\].
    Alpha,
    /// GPS position north \[m\].
    PositionNorth,
    /// GPS position east \[m\].
    PositionEast,
    /// GPS position down \[m\].
    PositionDown,
    /// GPS velocity north [m/s].
    VelocityNorth,
    /// GPS velocity east [m/s].
    VelocityEast,
    /// GPS velocity down [m/s].
    VelocityDown,
}

impl Channel {
    /// The sensor of this channel and its index within the sensor.
    pub fn location(self) -> (SensorId, usize) {
        use Channel::*;
        match self {
            RateX => (SensorId::Imu, 0),
            RateY => (SensorId::Imu, 1),
            RateZ => (SensorId::Imu, 2),
            SpecificForceX => (SensorId::Imu, 3),
            SpecificForceY => (SensorId::Imu, 4),
            SpecificForceZ => (SensorId::Imu, 5),
            Roll => (SensorId::Imu, 6),
            Pitch => (SensorId::Imu, 7),
            Yaw => (SensorId::Imu, 8),
            Airspeed => (SensorId::Pitot, 0),
            BaroAltitude => (SensorId::Barometer, 0),
            Alpha => (SensorId::AlphaVane, 0),
            PositionNorth => (SensorId::Gps, 0),
            PositionEast => (SensorId::Gps, 1),
            PositionDown => (SensorId::Gps, 2),
            VelocityNorth => (SensorId::Gps, 3),
            VelocityEast => (SensorId::Gps, 4),
            VelocityDown => (SensorId::Gps, 5),
        }
    }
}

/// A sensor's health.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SensorFault {
    /// Measures normally.
    #[default]
    None,
    /// Delivers invalid readings.
    Dropout,
    /// Repeats the last measurement taken before the fault.
    Stuck,
}

// ---------------------------------------------------------------------------------------
// The generic sensor
// ---------------------------------------------------------------------------------------

/// One channel's error model.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct ChannelModel {
    noise_std: f64,
    bias: f64,
    drift_rate_per_s: f64,
    random_walk_per_sqrt_s: f64,
    quantization: f64,
}

/// A measurement on its way through the transport delay.
#[derive(Clone, Copy, Debug)]
struct Sample<const N: usize> {
    values: [f64; N],
    valid: bool,
    time_s: f64,
}

/// A fixed ring buffer of `k` samples: each push returns the one pushed `k` pushes ago.
#[derive(Clone, Debug)]
struct DelayLine<const N: usize> {
    buffer: Box<[Sample<N>]>,
    head: usize,
    filled: usize,
}

impl<const N: usize> DelayLine<N> {
    fn new(delay_samples: usize) -> Self {
        let empty = Sample {
            values: [0.0; N],
            valid: false,
            time_s: f64::NAN,
        };
        Self {
            buffer: vec![empty; delay_samples].into_boxed_slice(),
            head: 0,
            filled: 0,
        }
    }

    /// Pushes `s` and returns the sample delayed by `k`, or `None` while filling.
    fn push(&mut self, s: Sample<N>) -> Option<Sample<N>> {
        let k = self.buffer.len();
        if k == 0 {
            return Some(s);
        }
        let out = std::mem::replace(&mut self.buffer[self.head], s);
        self.head = (self.head + 1) % k;
        if self.filled < k {
            self.filled += 1;
            None
        } else {
            Some(out)
        }
    }
}

/// A sensor of `N` channels sampled together (module header).
#[derive(Clone, Debug)]
struct Sensor<const N: usize> {
    period_s: f64,
    next_index: u64,
    last_time_s: Option<f64>,
    channels: [ChannelModel; N],
    drift: [f64; N],
    noise: Pcg32,
    dropouts: Pcg32,
    dropout_probability: f64,
    delay: DelayLine<N>,
    fault: SensorFault,
    bias_fault: [f64; N],
    last_measured: Option<[f64; N]>,
    stuck_value: Option<[f64; N]>,
    output: Reading<[f64; N]>,
}

impl<const N: usize> Sensor<N> {
    fn new(
        rate_hz: f64,
        delay_samples: usize,
        dropout_probability: f64,
        channels: [ChannelModel; N],
        seed: u64,
        sensor_index: u64,
    ) -> Self {
        let id = SENSOR_STREAM_BASE + 2 * sensor_index;
        Self {
            period_s: 1.0 / rate_hz,
            next_index: 0,
            last_time_s: None,
            channels,
            drift: [0.0; N],
            noise: stream(seed, id),
            dropouts: stream(seed, id + 1),
            dropout_probability,
            delay: DelayLine::new(delay_samples),
            fault: SensorFault::None,
            bias_fault: [0.0; N],
            last_measured: None,
            stuck_value: None,
            output: Reading {
                value: [0.0; N],
                valid: false,
                fresh: false,
                sample_time_s: f64::NAN,
                truth_time_s: f64::NAN,
            },
        }
    }

    /// Whether a sample is due at `time_s` (a sample grid point at or before it not yet
    /// taken; a tolerance of 10⁻⁹ periods absorbs rounding of `n · period`).
    fn due(&self, time_s: f64) -> bool {
        let grid = self.next_index as f64 * self.period_s;
        time_s + 1e-9 * self.period_s >= grid && self.last_time_s.is_none_or(|t| time_s > t)
    }

    /// Samples `truth` at `time_s` if due; `valid` is the sensor's own validity (the
    /// vane's airspeed threshold). Returns whether a reading was delivered.
    fn sample(&mut self, time_s: f64, truth: &[f64; N], valid: bool) -> bool {
        self.output.fresh = false;
        if !time_s.is_finite() || !self.due(time_s) {
            return false;
        }
        self.next_index = (time_s / self.period_s + 1e-9).floor().max(0.0) as u64 + 1;
        let elapsed = self.last_time_s.map_or(0.0, |t| (time_s - t).max(0.0));
        self.last_time_s = Some(time_s);

        // Fixed draws: N white, N random-walk normals; one uniform for the dropout.
        let mut white = [0.0; N];
        for w in white.iter_mut() {
            *w = self.noise.normal();
        }
        let mut walk = [0.0; N];
        for w in walk.iter_mut() {
            *w = self.noise.normal();
        }
        let dropped = self.dropouts.uniform() < self.dropout_probability;

        let mut measured = [0.0; N];
        for i in 0..N {
            let c = &self.channels[i];
            self.drift[i] += c.random_walk_per_sqrt_s * elapsed.sqrt() * walk[i];
            measured[i] = truth[i]
                + c.bias
                + c.drift_rate_per_s * time_s
                + self.drift[i]
                + c.noise_std * white[i]
                + self.bias_fault[i];
        }
        if self.fault == SensorFault::Stuck {
            let held = *self
                .stuck_value
                .get_or_insert(self.last_measured.unwrap_or(measured));
            measured = held;
        } else {
            self.stuck_value = None;
            self.last_measured = Some(measured);
        }
        for (m, c) in measured.iter_mut().zip(self.channels.iter()) {
            if c.quantization > 0.0 {
                *m = c.quantization * (*m / c.quantization).round();
            }
        }
        let ok = valid
            && !dropped
            && self.fault != SensorFault::Dropout
            && measured.iter().all(|m| m.is_finite());

        let delivered = self.delay.push(Sample {
            values: measured,
            valid: ok,
            time_s,
        });
        let delay_s = self.delay.buffer.len() as f64 * self.period_s;
        let out = &mut self.output;
        out.fresh = true;
        out.sample_time_s = time_s;
        match delivered {
            Some(s) => {
                out.truth_time_s = s.time_s;
                out.valid = s.valid;
                if s.valid {
                    out.value = s.values;
                }
            }
            None => {
                out.truth_time_s = time_s - delay_s;
                out.valid = false;
            }
        }
        true
    }
}

/// Wraps an angle into `(−π, π]`.
fn wrap_pi(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

fn reading<T, const N: usize>(r: &Reading<[f64; N]>, f: impl Fn(&[f64; N]) -> T) -> Reading<T> {
    Reading {
        value: f(&r.value),
        valid: r.valid,
        fresh: r.fresh,
        sample_time_s: r.sample_time_s,
        truth_time_s: r.truth_time_s,
    }
}

fn channels3(
    variance: &[f64; 3],
    bias: &[f64; 3],
    walk: &[f64; 3],
    quantization: f64,
) -> [ChannelModel; 3] {
    std::array::from_fn(|i| ChannelModel {
        noise_std: variance[i].sqrt(),
        bias: bias[i],
        drift_rate_per_s: 0.0,
        random_walk_per_sqrt_s: walk[i],
        quantization,
    })
}

fn concat<const A: usize, const B: usize, const C: usize>(
    a: [ChannelModel; A],
    b: [ChannelModel; B],
) -> [ChannelModel; C] {
    std::array::from_fn(|i| if i < A { a[i] } else { b[i - A] })
}

// ---------------------------------------------------------------------------------------
// The suite
// ---------------------------------------------------------------------------------------

/// IMU, pitot, barometer, α vane and GPS, each at its own rate (module header).
#[derive(Clone, Debug)]
pub struct SensorSuite {
    imu: Sensor<9>,
    pitot: Sensor<1>,
    barometer: Sensor<1>,
    alpha_vane: Sensor<1>,
    gps: Sensor<6>,
    alpha_min_airspeed_mps: f64,
    frame: SensorFrame,
}

impl SensorSuite {
    /// A suite of the sensors in `config`, with its noise from the scenario `seed`.
    /// The configuration is validated first (errors name the key; the file is given as
    /// `<sensors>`: validate with [`SensorSuiteConfig::validate`] for a file's own name).
    pub fn new(config: &SensorSuiteConfig, seed: u64) -> Result<Self> {
        config.validate(Path::new("<sensors>"))?;
        let i = &config.imu;
        let imu_channels: [ChannelModel; 9] = concat::<6, 3, 9>(
            concat::<3, 3, 6>(
                channels3(
                    &i.gyro_noise_variance_rad2ps2,
                    &i.gyro_bias_radps,
                    &i.gyro_random_walk_radps_per_sqrt_s,
                    i.gyro_quantization_radps,
                ),
                channels3(
                    &i.accel_noise_variance_m2ps4,
                    &i.accel_bias_mps2,
                    &i.accel_random_walk_mps2_per_sqrt_s,
                    i.accel_quantization_mps2,
                ),
            ),
            channels3(
                &i.attitude_noise_variance_rad2,
                &i.attitude_bias_rad,
                &i.attitude_random_walk_rad_per_sqrt_s,
                i.attitude_quantization_rad,
            ),
        );
        let p = &config.pitot;
        let b = &config.barometer;
        let a = &config.alpha_vane;
        let g = &config.gps;
        let gps_channels: [ChannelModel; 6] = concat::<3, 3, 6>(
            channels3(
                &g.position_noise_variance_m2,
                &g.position_bias_m,
                &g.position_random_walk_m_per_sqrt_s,
                g.position_quantization_m,
            ),
            channels3(
                &g.velocity_noise_variance_m2ps2,
                &g.velocity_bias_mps,
                &g.velocity_random_walk_mps_per_sqrt_s,
                g.velocity_quantization_mps,
            ),
        );
        let scalar = |variance: f64, bias: f64, walk: f64, quantization: f64| ChannelModel {
            noise_std: variance.sqrt(),
            bias,
            drift_rate_per_s: 0.0,
            random_walk_per_sqrt_s: walk,
            quantization,
        };
        let mut baro_channel = scalar(
            b.noise_variance_m2,
            b.bias_m,
            b.random_walk_m_per_sqrt_s,
            b.quantization_m,
        );
        baro_channel.drift_rate_per_s = b.drift_rate_mps;
        let mut suite = Self {
            imu: Sensor::new(
                i.rate_hz,
                i.delay_samples,
                i.dropout_probability,
                imu_channels,
                seed,
                0,
            ),
            pitot: Sensor::new(
                p.rate_hz,
                p.delay_samples,
                p.dropout_probability,
                [scalar(
                    p.noise_variance_m2ps2,
                    p.bias_mps,
                    p.random_walk_mps_per_sqrt_s,
                    p.quantization_mps,
                )],
                seed,
                1,
            ),
            barometer: Sensor::new(
                b.rate_hz,
                b.delay_samples,
                b.dropout_probability,
                [baro_channel],
                seed,
                2,
            ),
            alpha_vane: Sensor::new(
                a.rate_hz,
                a.delay_samples,
                a.dropout_probability,
                [scalar(
                    a.noise_variance_rad2,
                    a.bias_rad,
                    a.random_walk_rad_per_sqrt_s,
                    a.quantization_rad,
                )],
                seed,
                3,
            ),
            gps: Sensor::new(
                g.rate_hz,
                g.delay_samples,
                g.dropout_probability,
                gps_channels,
                seed,
                4,
            ),
            alpha_min_airspeed_mps: a.min_airspeed_mps,
            frame: SensorFrame::default(),
        };
        suite.frame = suite.compose(f64::NAN);
        Ok(suite)
    }

    /// Whether any sensor would take a sample at `time_s` \[s\] (so that the caller can
    /// skip computing the truth when none would).
    pub fn any_due(&self, time_s: f64) -> bool {
        time_s.is_finite()
            && (self.imu.due(time_s)
                || self.pitot.due(time_s)
                || self.barometer.due(time_s)
                || self.alpha_vane.due(time_s)
                || self.gps.due(time_s))
    }

    /// Samples every sensor that is due at `time_s` \[s\] from `truth`; returns the frame
    /// when at least one delivered a reading (its `fresh` flag set), `None` otherwise.
    /// Call at least as often as the fastest sensor: a sensor samples at most once per
    /// call (the next grid point after `time_s` is then its next sample). Times that do
    /// not increase are ignored.
    pub fn sample(&mut self, time_s: f64, truth: &TruthSample) -> Option<SensorFrame> {
        let e = truth.q_nb.to_euler();
        let w = &truth.omega_b_radps;
        let f = &truth.specific_force_b_mps2;
        let imu_truth = [
            w.x,
            w.y,
            w.z,
            f.x,
            f.y,
            f.z,
            e.roll_rad,
            e.pitch_rad,
            e.yaw_rad,
        ];
        let (p, v) = (&truth.pos_ned_m, &truth.v_ned_mps);
        let gps_truth = [p.x, p.y, p.z, v.x, v.y, v.z];
        let vane_aligned = truth.airspeed_mps >= self.alpha_min_airspeed_mps;

        let mut any = false;
        any |= self.imu.sample(time_s, &imu_truth, true);
        any |= self.pitot.sample(time_s, &[truth.airspeed_mps], true);
        any |= self.barometer.sample(time_s, &[truth.altitude_m], true);
        any |= self
            .alpha_vane
            .sample(time_s, &[truth.alpha_rad], vane_aligned);
        any |= self.gps.sample(time_s, &gps_truth, true);
        if !any {
            return None;
        }
        self.frame = self.compose(time_s);
        Some(self.frame)
    }

    /// The frame of the sensors' current outputs at `time_s`.
    fn compose(&self, time_s: f64) -> SensorFrame {
        SensorFrame {
            time_s,
            imu: reading(&self.imu.output, |c| ImuReading {
                omega_b_radps: Vector3::new(c[0], c[1], c[2]),
                specific_force_b_mps2: Vector3::new(c[3], c[4], c[5]),
                euler: EulerAngles {
                    roll_rad: wrap_pi(c[6]),
                    pitch_rad: c[7],
                    yaw_rad: wrap_pi(c[8]),
                },
            }),
            airspeed_mps: reading(&self.pitot.output, |c| c[0]),
            baro_altitude_m: reading(&self.barometer.output, |c| c[0]),
            alpha_rad: reading(&self.alpha_vane.output, |c| c[0]),
            gps: reading(&self.gps.output, |c| GpsReading {
                pos_ned_m: Vector3::new(c[0], c[1], c[2]),
                v_ned_mps: Vector3::new(c[3], c[4], c[5]),
            }),
        }
    }

    /// The latest frame (before the first [`Self::sample`]: all readings invalid, times
    /// `NaN`).
    pub fn latest(&self) -> &SensorFrame {
        &self.frame
    }

    /// Sets a sensor's health: [`SensorFault::Stuck`] freezes it at its last measurement,
    /// [`SensorFault::Dropout`] makes its readings invalid, [`SensorFault::None`] restores
    /// it. Faults act at the measurement, before the transport delay.
    pub fn set_fault(&mut self, sensor: SensorId, fault: SensorFault) {
        match sensor {
            SensorId::Imu => self.imu.fault = fault,
            SensorId::Pitot => self.pitot.fault = fault,
            SensorId::Barometer => self.barometer.fault = fault,
            SensorId::AlphaVane => self.alpha_vane.fault = fault,
            SensorId::Gps => self.gps.fault = fault,
        }
    }

    /// Adds the bias fault `offset` (in the channel's unit) to one channel, replacing any
    /// earlier one; `0` removes it.
    pub fn set_bias_fault(&mut self, channel: Channel, offset: f64) {
        let (sensor, i) = channel.location();
        match sensor {
            SensorId::Imu => self.imu.bias_fault[i] = offset,
            SensorId::Pitot => self.pitot.bias_fault[i] = offset,
            SensorId::Barometer => self.barometer.bias_fault[i] = offset,
            SensorId::AlphaVane => self.alpha_vane.bias_fault[i] = offset,
            SensorId::Gps => self.gps.bias_fault[i] = offset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A configuration with every noise source off.
    fn quiet() -> SensorSuiteConfig {
        let mut c = SensorSuiteConfig::default();
        c.imu.gyro_noise_variance_rad2ps2 = [0.0; 3];
        c.imu.accel_noise_variance_m2ps4 = [0.0; 3];
        c.imu.attitude_noise_variance_rad2 = [0.0; 3];
        c.pitot.noise_variance_m2ps2 = 0.0;
        c.barometer.noise_variance_m2 = 0.0;
        c.barometer.random_walk_m_per_sqrt_s = 0.0;
        c.alpha_vane.noise_variance_rad2 = 0.0;
        c.gps.position_noise_variance_m2 = [0.0; 3];
        c.gps.velocity_noise_variance_m2ps2 = [0.0; 3];
        c
    }

    fn truth() -> TruthSample {
        TruthSample {
            omega_b_radps: Vector3::new(0.1, -0.2, 0.05),
            specific_force_b_mps2: Vector3::new(0.3, 0.1, -9.81),
            q_nb: Quaternion::from_euler(&EulerAngles {
                roll_rad: 0.1,
                pitch_rad: 0.05,
                yaw_rad: 1.2,
            }),
            airspeed_mps: 30.0,
            altitude_m: 120.0,
            alpha_rad: 0.06,
            pos_ned_m: Vector3::new(100.0, -50.0, -120.0),
            v_ned_mps: Vector3::new(29.0, 1.0, -0.5),
        }
    }

    /// Errors (measured − true) of every IMU, pitot and barometer channel over `n` samples
    /// at 100 Hz, as running sums of the error and its square.
    fn error_moments(config: &SensorSuiteConfig, seed: u64, n: usize) -> Vec<(f64, f64)> {
        let mut suite = SensorSuite::new(config, seed).unwrap();
        let t = truth();
        let e = t.q_nb.to_euler();
        let exact = [
            t.omega_b_radps.x,
            t.omega_b_radps.y,
            t.omega_b_radps.z,
            t.specific_force_b_mps2.x,
            t.specific_force_b_mps2.y,
            t.specific_force_b_mps2.z,
            e.roll_rad,
            e.pitch_rad,
            e.yaw_rad,
            t.airspeed_mps,
            t.altitude_m,
            t.alpha_rad,
        ];
        let mut sums = vec![(0.0, 0.0); exact.len()];
        for k in 0..n {
            let f = suite.sample(k as f64 * 0.01, &t).unwrap();
            assert!(f.imu.fresh && f.imu.valid && f.airspeed_mps.valid);
            let i = &f.imu.value;
            let got = [
                i.omega_b_radps.x,
                i.omega_b_radps.y,
                i.omega_b_radps.z,
                i.specific_force_b_mps2.x,
                i.specific_force_b_mps2.y,
                i.specific_force_b_mps2.z,
                i.euler.roll_rad,
                i.euler.pitch_rad,
                i.euler.yaw_rad,
                f.airspeed_mps.value,
                f.baro_altitude_m.value,
                f.alpha_rad.value,
            ];
            for (s, (g, x)) in sums.iter_mut().zip(got.iter().zip(exact.iter())) {
                let d = g - x;
                s.0 += d;
                s.1 += d * d;
            }
        }
        sums
    }

    #[test]
    fn defaults_are_the_methods_figures() {
        let c = SensorSuiteConfig::default();
        assert_eq!(
            c.imu.attitude_noise_variance_rad2[..2],
            [2.013e-6, 9.682e-6]
        );
        assert_eq!(
            c.imu.gyro_noise_variance_rad2ps2,
            [1.164e-6, 0.683e-6, 0.973e-6]
        );
        assert_eq!(
            c.imu.accel_noise_variance_m2ps4,
            [99.2e-6, 124.3e-6, 196.0e-6]
        );
        assert_eq!(c.pitot.noise_variance_m2ps2, 33.2612);
        assert_eq!(c.barometer.noise_variance_m2, 1.2015);
        assert_eq!(c.barometer.random_walk_m_per_sqrt_s, 0.002);
        assert!((c.alpha_vane.noise_variance_rad2.sqrt() - 0.004).abs() < 1e-15);
        assert_eq!(c.alpha_vane.min_airspeed_mps, 11.0);
        assert_eq!(c.imu.rate_hz, 100.0);
        c.validate(Path::new("defaults")).unwrap();
    }

    #[test]
    fn noise_variances_match_the_configuration() {
        // 100 000 samples: the relative standard error of a variance is √(2/n) = 0.45 %,
        // so 5 % is eleven of them. The barometer's random walk is off here (its own test).
        let mut c = SensorSuiteConfig::default();
        c.barometer.random_walk_m_per_sqrt_s = 0.0;
        let n = 100_000;
        let sums = error_moments(&c, 42, n);
        let i = &c.imu;
        let expected = [
            i.gyro_noise_variance_rad2ps2[0],
            i.gyro_noise_variance_rad2ps2[1],
            i.gyro_noise_variance_rad2ps2[2],
            i.accel_noise_variance_m2ps4[0],
            i.accel_noise_variance_m2ps4[1],
            i.accel_noise_variance_m2ps4[2],
            i.attitude_noise_variance_rad2[0],
            i.attitude_noise_variance_rad2[1],
            i.attitude_noise_variance_rad2[2],
            c.pitot.noise_variance_m2ps2,
            c.barometer.noise_variance_m2,
            c.alpha_vane.noise_variance_rad2,
        ];
        let mut report = String::new();
        for (k, ((s1, s2), want)) in sums.iter().zip(expected.iter()).enumerate() {
            let mean = s1 / n as f64;
            let var = s2 / n as f64 - mean * mean;
            let ratio = var / want;
            report += &format!(" {ratio:.4}");
            assert!(
                (ratio - 1.0).abs() < 0.05,
                "channel {k}: variance ratio {ratio}"
            );
            // Zero-mean noise: within 5 standard errors.
            assert!(
                mean.abs() < 5.0 * (want / n as f64).sqrt(),
                "channel {k}: mean {mean}"
            );
        }
        println!("variance / configured:{report}");
    }

    #[test]
    fn a_bias_shows_as_the_mean_error() {
        let mut c = SensorSuiteConfig::default();
        c.barometer.random_walk_m_per_sqrt_s = 0.0;
        c.barometer.bias_m = 3.0;
        c.pitot.bias_mps = -1.5;
        c.imu.gyro_bias_radps = [0.01, -0.02, 0.0];
        let n = 100_000;
        let sums = error_moments(&c, 7, n);
        let mean = |k: usize| sums[k].0 / n as f64;
        // Standard errors: barometer 1.10/√n = 3.5 mm, pitot 18 mm, gyro 3.4 µrad/s.
        assert!((mean(10) - 3.0).abs() < 0.02, "barometer {}", mean(10));
        assert!((mean(9) + 1.5).abs() < 0.1, "pitot {}", mean(9));
        assert!((mean(0) - 0.01).abs() < 2e-5 && (mean(1) + 0.02).abs() < 2e-5);
        println!(
            "bias means: barometer {:.4} m, pitot {:.4} m/s, gyro x {:.6} rad/s",
            mean(10),
            mean(9),
            mean(0)
        );
    }

    #[test]
    fn quantization_step_is_honoured() {
        let mut c = SensorSuiteConfig::default();
        c.barometer.quantization_m = 0.25;
        c.pitot.noise_variance_m2ps2 = 0.0;
        c.pitot.quantization_mps = 0.5;
        let mut suite = SensorSuite::new(&c, 1).unwrap();
        let mut t = truth();
        let mut seen = std::collections::BTreeSet::new();
        for k in 0..2000 {
            t.airspeed_mps = 20.0 + 0.001 * k as f64; // 20.000 … 21.999
            let f = suite.sample(k as f64 * 0.01, &t).unwrap();
            let baro = f.baro_altitude_m.value / 0.25;
            assert_eq!(baro, baro.round(), "barometer {}", f.baro_altitude_m.value);
            // Noise-free pitot: exactly the nearest multiple of 0.5.
            let want = 0.5 * (t.airspeed_mps / 0.5).round();
            assert_eq!(f.airspeed_mps.value, want);
            seen.insert((f.airspeed_mps.value * 2.0) as i64);
        }
        assert_eq!(
            seen.into_iter().collect::<Vec<_>>(),
            vec![40, 41, 42, 43, 44]
        );
    }

    #[test]
    fn a_delay_of_k_samples_shifts_the_signal_by_exactly_k() {
        let k = 3;
        let mut delayed_config = SensorSuiteConfig::default();
        delayed_config.pitot.delay_samples = k;
        delayed_config.gps.delay_samples = k;
        let mut direct = SensorSuite::new(&SensorSuiteConfig::default(), 11).unwrap();
        let mut delayed = SensorSuite::new(&delayed_config, 11).unwrap();
        let mut t = truth();
        let mut a = Vec::new();
        let mut b = Vec::new();
        let mut gps_a = Vec::new();
        let mut gps_b = Vec::new();
        for n in 0..500 {
            let time = n as f64 * 0.01;
            t.airspeed_mps = 20.0 + 3.0 * (0.7 * time).sin();
            t.pos_ned_m.x = 25.0 * time;
            let fa = direct.sample(time, &t).unwrap();
            let fb = delayed.sample(time, &t).unwrap();
            a.push(fa.airspeed_mps);
            b.push(fb.airspeed_mps);
            if fa.gps.fresh {
                gps_a.push(fa.gps);
                gps_b.push(fb.gps);
            }
        }
        for r in &b[..k] {
            assert!(!r.valid && r.fresh);
        }
        for n in k..a.len() {
            assert!(b[n].valid);
            assert_eq!(b[n].value.to_bits(), a[n - k].value.to_bits(), "sample {n}");
            assert_eq!(b[n].truth_time_s, a[n - k].sample_time_s);
            assert!((b[n].sample_time_s - b[n].truth_time_s - 0.03).abs() < 1e-12);
        }
        assert_eq!(gps_a.len(), 50);
        for n in k..gps_a.len() {
            assert_eq!(gps_b[n].value, gps_a[n - k].value, "GPS sample {n}");
        }
    }

    #[test]
    fn barometer_drift_grows_like_a_random_walk() {
        // 2000 independent barometers (seeds) with the drift alone, sampled at 10 Hz:
        // the ensemble variance at t must be q² t with q = 2 mm/√s. Relative standard
        // error √(2/2000) = 3.2 %; tolerance 12 %.
        let mut c = quiet();
        c.barometer.random_walk_m_per_sqrt_s = 0.002;
        for s in [
            &mut c.imu.rate_hz,
            &mut c.pitot.rate_hz,
            &mut c.alpha_vane.rate_hz,
        ] {
            *s = 10.0;
        }
        c.barometer.rate_hz = 10.0;
        let checkpoints = [100usize, 400, 1000]; // samples: 10 s, 40 s, 100 s
        let runs = 2000;
        let mut sum2 = [0.0; 3];
        let mut sum1 = [0.0; 3];
        let t = truth();
        for seed in 0..runs {
            let mut suite = SensorSuite::new(&c, seed).unwrap();
            for n in 0..=1000 {
                let f = suite.sample(n as f64 * 0.1, &t).unwrap();
                if let Some(j) = checkpoints.iter().position(|&m| m == n) {
                    let d = f.baro_altitude_m.value - t.altitude_m;
                    sum1[j] += d;
                    sum2[j] += d * d;
                }
            }
        }
        let mut ratios = [0.0; 3];
        for (j, &m) in checkpoints.iter().enumerate() {
            let time = m as f64 * 0.1;
            let mean = sum1[j] / runs as f64;
            let var = sum2[j] / runs as f64 - mean * mean;
            ratios[j] = var / (0.002 * 0.002 * time);
            assert!(
                (ratios[j] - 1.0).abs() < 0.12,
                "t = {time} s: Var/q²t = {}",
                ratios[j]
            );
        }
        println!("barometer drift Var/(q² t) at 10, 40, 100 s: {ratios:.4?}");
    }

    #[test]
    fn alpha_vane_is_invalid_below_its_threshold_speed() {
        let mut suite = SensorSuite::new(&SensorSuiteConfig::default(), 3).unwrap();
        let mut t = truth();
        for (n, (v, valid)) in [
            (5.0, false),
            (10.99, false),
            (11.0, true),
            (30.0, true),
            (0.0, false),
        ]
        .iter()
        .enumerate()
        {
            t.airspeed_mps = *v;
            let f = suite.sample(n as f64 * 0.01, &t).unwrap();
            assert!(f.alpha_rad.fresh);
            assert_eq!(f.alpha_rad.valid, *valid, "V = {v}");
            assert!(f.airspeed_mps.valid);
        }
        // An invalid reading keeps the last valid value.
        let f = suite.latest();
        assert!(!f.alpha_rad.valid && (f.alpha_rad.value - 0.06).abs() < 0.03);
    }

    #[test]
    fn same_seed_same_readings_different_seed_different_readings() {
        let c = SensorSuiteConfig::default();
        let run = |seed: u64| {
            let mut suite = SensorSuite::new(&c, seed).unwrap();
            (0..300)
                .map(|n| suite.sample(n as f64 * 0.01, &truth()).unwrap())
                .collect::<Vec<_>>()
        };
        let (a, b, d) = (run(5), run(5), run(6));
        assert_eq!(a, b);
        let differ = a
            .iter()
            .zip(d.iter())
            .filter(|(x, y)| x.airspeed_mps.value != y.airspeed_mps.value)
            .count();
        assert_eq!(differ, 300);
        assert_ne!(a[10].imu.value, d[10].imu.value);
        assert_ne!(a[10].gps.value, d[10].gps.value);
    }

    #[test]
    fn sensors_keep_their_own_rates() {
        let mut suite = SensorSuite::new(&SensorSuiteConfig::default(), 9).unwrap();
        let before = suite.latest();
        assert!(!before.imu.valid && !before.gps.valid && before.imu.sample_time_s.is_nan());
        let (mut frames, mut imu, mut gps) = (0, 0, 0);
        // 200 Hz calls for one second: the 100 Hz sensors update every other call.
        for n in 0..200 {
            if let Some(f) = suite.sample(n as f64 * 0.005, &truth()) {
                frames += 1;
                imu += f.imu.fresh as usize;
                gps += f.gps.fresh as usize;
                assert!((f.imu.sample_time_s - f.time_s).abs() < 1e-12 || !f.imu.fresh);
            }
        }
        assert_eq!((frames, imu, gps), (100, 100, 10));
        // Repeated or earlier times are ignored.
        assert!(suite.sample(0.5, &truth()).is_none());
    }

    #[test]
    fn fault_hooks_stick_drop_and_bias() {
        let mut suite = SensorSuite::new(&quiet(), 4).unwrap();
        let mut t = truth();
        let mut n = 0;
        let mut step = |suite: &mut SensorSuite, t: &TruthSample| {
            n += 1;
            suite.sample(n as f64 * 0.01, t).unwrap()
        };
        step(&mut suite, &t);
        suite.set_fault(SensorId::Pitot, SensorFault::Stuck);
        t.airspeed_mps = 40.0;
        for _ in 0..10 {
            let f = step(&mut suite, &t);
            assert_eq!(f.airspeed_mps.value, 30.0);
            assert!(f.airspeed_mps.valid);
        }
        suite.set_fault(SensorId::Pitot, SensorFault::None);
        assert_eq!(step(&mut suite, &t).airspeed_mps.value, 40.0);

        suite.set_fault(SensorId::Gps, SensorFault::Dropout);
        let mut fresh = 0;
        for _ in 0..30 {
            let f = step(&mut suite, &t);
            if f.gps.fresh {
                fresh += 1;
                assert!(!f.gps.valid);
            }
        }
        assert_eq!(fresh, 3);
        assert!(!suite.latest().gps.valid);
        suite.set_fault(SensorId::Gps, SensorFault::None);

        suite.set_bias_fault(Channel::RateZ, 0.02);
        suite.set_bias_fault(Channel::BaroAltitude, -4.0);
        let f = step(&mut suite, &t);
        assert!((f.imu.value.omega_b_radps.z - (t.omega_b_radps.z + 0.02)).abs() < 1e-15);
        assert!((f.baro_altitude_m.value - (t.altitude_m - 4.0)).abs() < 1e-12);
        assert!((f.imu.value.omega_b_radps.x - t.omega_b_radps.x).abs() < 1e-15);
        suite.set_bias_fault(Channel::RateZ, 0.0);
        let f = step(&mut suite, &t);
        assert_eq!(f.imu.value.omega_b_radps.z, t.omega_b_radps.z);
    }

    #[test]
    fn random_dropouts_follow_their_probability_and_leave_the_noise_alone() {
        let mut c = SensorSuiteConfig::default();
        c.pitot.dropout_probability = 0.2;
        let mut with = SensorSuite::new(&c, 8).unwrap();
        let mut without = SensorSuite::new(&SensorSuiteConfig::default(), 8).unwrap();
        let mut dropped = 0;
        let n = 20_000;
        let mut t = truth();
        for k in 0..n {
            t.airspeed_mps = 30.0 + (k % 7) as f64;
            let a = with.sample(k as f64 * 0.01, &t).unwrap();
            let b = without.sample(k as f64 * 0.01, &t).unwrap();
            if a.airspeed_mps.valid {
                assert_eq!(a.airspeed_mps.value, b.airspeed_mps.value);
            } else {
                dropped += 1;
            }
            assert_eq!(a.imu, b.imu);
        }
        // Binomial standard error √(0.16/n) = 0.28 %.
        let rate = dropped as f64 / n as f64;
        assert!((rate - 0.2).abs() < 0.015, "dropout rate {rate}");
    }

    #[test]
    fn euler_angles_wrap_and_the_config_reads_from_toml() {
        let mut c = quiet();
        c.imu.attitude_bias_rad = [0.0, 0.0, 0.5];
        let mut suite = SensorSuite::new(&c, 2).unwrap();
        let mut t = truth();
        t.q_nb = Quaternion::from_euler(&EulerAngles {
            roll_rad: 0.0,
            pitch_rad: 0.0,
            yaw_rad: 3.0,
        });
        let f = suite.sample(0.0, &t).unwrap();
        assert!((f.imu.value.euler.yaw_rad - (3.5 - 2.0 * PI)).abs() < 1e-12);

        let text = r#"
            [pitot]
            noise_variance_m2ps2 = 0.48
            delay_samples = 2
            [barometer]
            drift_rate_mps = 0.002
        "#;
        let parsed: SensorSuiteConfig =
            crate::config_file::parse_toml(Path::new("case.toml"), text).unwrap();
        assert_eq!(parsed.pitot.noise_variance_m2ps2, 0.48);
        assert_eq!(parsed.pitot.delay_samples, 2);
        assert_eq!(parsed.pitot.rate_hz, 100.0);
        assert_eq!(parsed.barometer.drift_rate_mps, 0.002);
        assert_eq!(parsed.imu, ImuConfig::default());

        let unknown = "[pitot]\nnoise_std_mps = 1.0\n";
        let err =
            crate::config_file::parse_toml::<SensorSuiteConfig>(Path::new("case.toml"), unknown)
                .unwrap_err();
        assert!(err.to_string().contains("noise_std_mps"), "{err}");

        let mut bad = SensorSuiteConfig::default();
        bad.gps.rate_hz = 0.0;
        let err = bad.validate(Path::new("case.toml")).unwrap_err();
        assert!(err.to_string().contains("gps.rate_hz"), "{err}");
        let mut bad = SensorSuiteConfig::default();
        bad.imu.accel_noise_variance_m2ps4[1] = -1.0;
        let err = SensorSuite::new(&bad, 0).unwrap_err();
        assert!(
            err.to_string().contains("imu.accel_noise_variance_m2ps4"),
            "{err}"
        );
    }

    #[test]
    fn a_deterministic_barometer_ramp_adds_rate_times_time() {
        let mut c = quiet();
        c.barometer.drift_rate_mps = 0.002;
        let mut suite = SensorSuite::new(&c, 0).unwrap();
        let mut last = None;
        for n in 0..=1000 {
            last = suite.sample(n as f64 * 0.01, &truth());
        }
        let f = last.unwrap();
        assert!((f.baro_altitude_m.value - (120.0 + 0.002 * 10.0)).abs() < 1e-9);
    }
}
