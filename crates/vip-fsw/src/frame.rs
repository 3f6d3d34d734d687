//! What crosses the boundary between the flight software and the world: one
//! [`SensorFrame`] in, one [`ActuatorCommand`] out, per base tick.
//!
//! Plain data (`#[repr(C)]`, `Copy`, fixed size, no pointers), so the same types go
//! through a function call, a shared-memory link or a hardware driver. Arrays rather
//! than nalgebra types: the layout is that of the wire. Frames: `bus` (the bus body
//! frame), `up` (the up platform system), `inertial`. Quaternions are `[w, x, y, z]`.
//! The `*_fresh` flags say a sensor produced a new sample this tick; a stale field
//! holds whatever the link last wrote and is not used.

use nalgebra::RealField;

use crate::consts::{MAX_STRUTS, NUM_CMGS};

/// The sensor readings of one base tick.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct SensorFrame<T> {
    /// Base-tick counter, starting at 0, one per base period (`1 / base_rate_hz`).
    pub tick: u64,
    /// Time of the samples, s (telemetry; scheduling uses `tick`).
    pub time_s: T,
    /// Star tracker: bus attitude `q_inertial_from_bus` (maps bus-frame vectors to the
    /// inertial frame), `[w, x, y, z]`.
    pub star_q_inertial_from_bus: [T; 4],
    /// A new star-tracker sample this tick.
    pub star_fresh: bool,
    /// Bus gyro: bus angular rate, bus frame, rad/s.
    pub omega_bus_rad_s: [T; 3],
    /// A new bus-gyro sample this tick.
    pub bus_gyro_fresh: bool,
    /// Up-platform gyro: up platform rate, up frame, rad/s.
    pub omega_up_rad_s: [T; 3],
    /// A new up-gyro sample this tick.
    pub up_gyro_fresh: bool,
    /// Strut length encoders, m (first `n_struts` slots used).
    pub strut_length_m: [T; MAX_STRUTS],
    /// Strut load cells, axial force, N (first `n_struts` slots used).
    pub strut_force_n: [T; MAX_STRUTS],
    /// Number of struts in use, 6 to [`MAX_STRUTS`].
    pub n_struts: u8,
    /// New strut samples this tick.
    pub struts_fresh: bool,
    /// Gimbal angle encoders, rad.
    pub gimbal_angle_rad: [T; NUM_CMGS],
    /// Gimbal rate sensors, rad/s.
    pub gimbal_rate_rad_s: [T; NUM_CMGS],
}

impl<T: RealField + Copy> Default for SensorFrame<T> {
    /// Tick 0, identity attitude, everything else zero, nothing fresh.
    fn default() -> Self {
        let z = T::zero();
        Self {
            tick: 0,
            time_s: z,
            star_q_inertial_from_bus: [T::one(), z, z, z],
            star_fresh: false,
            omega_bus_rad_s: [z; 3],
            bus_gyro_fresh: false,
            omega_up_rad_s: [z; 3],
            up_gyro_fresh: false,
            strut_length_m: [z; MAX_STRUTS],
            strut_force_n: [z; MAX_STRUTS],
            n_struts: 0,
            struts_fresh: false,
            gimbal_angle_rad: [z; NUM_CMGS],
            gimbal_rate_rad_s: [z; NUM_CMGS],
        }
    }
}

/// Mode of the controller, reported with every command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(u8)]
pub enum Mode {
    /// No attitude estimate yet (waiting for a valid star-tracker sample): gimbals
    /// commanded to rest, no torque.
    #[default]
    Standby = 0,
    /// Baseline (fault-unaware) attitude hold: PD on the quaternion error, CMG
    /// steering by the singularity-robust inverse, strut forces zero.
    Baseline = 1,
    /// Fault-aware controller, every strut healthy: the baseline law, the strut
    /// monitor running (and its dither, if enabled).
    Nominal = 2,
    /// Fault-aware controller after a confirmed strut failure: the law reconfigured for
    /// the failure set (see the telemetry for what is lost).
    Degraded = 3,
    /// Safe mode ([`modes`](crate::modes)): no attitude hold, the bus rate damped with
    /// what is left (the degraded law's projections and mechanism hold kept), the CMG
    /// momentum kept inside its envelope; left only by command.
    Safe = 4,
}

impl Mode {
    /// Its name (a static string: `standby`, `baseline`, `nominal`, `degraded`, `safe`).
    pub fn name(self) -> &'static str {
        match self {
            Mode::Standby => "standby",
            Mode::Baseline => "baseline",
            Mode::Nominal => "nominal",
            Mode::Degraded => "degraded",
            Mode::Safe => "safe",
        }
    }

    /// The mode of a wire code (`mode as u8`), if there is one. The codes never change:
    /// a new mode takes a new code.
    pub fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Mode::Standby),
            1 => Some(Mode::Baseline),
            2 => Some(Mode::Nominal),
            3 => Some(Mode::Degraded),
            4 => Some(Mode::Safe),
            _ => None,
        }
    }
}

/// The commands of one base tick.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C)]
pub struct ActuatorCommand<T> {
    /// Tick of the frame this command answers.
    pub tick: u64,
    /// Gimbal rate commands to the gimbal servos, rad/s, within the rate limit.
    pub gimbal_rate_cmd_rad_s: [T; NUM_CMGS],
    /// Strut actuator force commands, N (first `n_struts` slots used).
    pub strut_force_cmd_n: [T; MAX_STRUTS],
    /// Controller mode.
    pub mode: Mode,
    /// Torque the attitude law asked of the CMGs, up frame, N m (telemetry).
    pub torque_cmd_up_nm: [T; 3],
    /// Singularity measure of the cluster, `det(A A^T)` (dimensionless; 0 at a singularity).
    pub singularity_measure: T,
}

impl<T: RealField + Copy> Default for ActuatorCommand<T> {
    /// Tick 0, everything at rest, [`Mode::Standby`].
    fn default() -> Self {
        Self::at_rest(0, Mode::Standby)
    }
}

impl<T: RealField + Copy> ActuatorCommand<T> {
    /// The safe command: gimbals at rest, strut forces zero, no torque asked.
    pub fn at_rest(tick: u64, mode: Mode) -> Self {
        let z = T::zero();
        Self {
            tick,
            gimbal_rate_cmd_rad_s: [z; NUM_CMGS],
            strut_force_cmd_n: [z; MAX_STRUTS],
            mode,
            torque_cmd_up_nm: [z; 3],
            singularity_measure: z,
        }
    }

    /// True if every number in the command is finite.
    pub fn is_finite(&self) -> bool {
        self.gimbal_rate_cmd_rad_s
            .iter()
            .chain(self.strut_force_cmd_n.iter())
            .chain(self.torque_cmd_up_nm.iter())
            .chain(core::iter::once(&self.singularity_measure))
            .all(|x| x.is_finite())
    }
}
