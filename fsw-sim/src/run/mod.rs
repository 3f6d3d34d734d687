//! The closed loop of one scenario: plant (bus, up platform, struts), CMG cluster,
//! sensors and figures of merit on one side, the flight software on the other, behind
//! [`FswLink`] ("given the sensor frame of tick k, the command of tick k"). [`run`]
//! calls the controller in-process ([`InProcess`]); the software in the loop
//! (`crate::link::iceoryx`) runs the same [`run_with`] through shared memory.
//!
//! ```text
//!   mod.rs          run / run_with: set-up, the loop (Loop::tick, Loop::step), the Summary
//!   prepare.rs      before the loop: the step against the dynamics, the fractures' mechanisms
//!   metrics.rs      figures of merit, filtered online at the base tick
//!   fault_metrics   detections, false alarms, end-stop contacts, lost axes
//!   contacts        joint-limit and clearance contacts (configurations that have them)
//!   commands.rs     the scenario's [[commands]] as the flight software's, sent at their ticks
//!   summary.rs      summary.json (Summary, read and written by serde) and the verdict
//! ```
//!
//! Timing: the plant advances by the scenario's step `h` (RK4, the CMG gimbals in the
//! same stages, the rotor imbalance and the scenario's environment, `vip_model::environment`,
//! evaluated at every stage's time and state). Every
//! `k = 1 / (fdi_rate h)` plant steps is a base tick of the flight software: the
//! sensors sample the plant, the flight software steps once and its gimbal-rate
//! command is held until the next tick (zero-order hold). The figures of merit are
//! sampled at the base tick; a [`Row`] goes to the caller's [`RowSink`] at the output
//! rate (capped at the base tick rate). The loop writes no files: `output` (above this layer)
//! holds the sink that writes `timeseries.csv`, and [`Summary::write`] the summary.
//!
//! Before the loop, [`prepare`] checks the step against the dynamics and computes the
//! mechanisms of the scenario's fractures: the loop takes a [`Prepared`] scenario and
//! calls no analysis while it runs.

pub mod commands;
pub mod contacts;
pub mod fault_metrics;
pub mod metrics;
pub mod prepare;
pub mod summary;

use std::ops::ControlFlow;
use std::time::Instant;

use anyhow::Context;
use nalgebra::{UnitQuaternion, Vector3};
use vip_fsw::SensorFrame;
use vip_model::cmg::{CmgCluster, CmgState, RotorPhasors};
use vip_model::cmg_failure::CmgFailures;
use vip_model::consts::{MAX_STRUTS, NUM_CMGS};
use vip_model::dynamics::Evaluation;
use vip_model::environment::{Bodies, Environment};
use vip_model::sensors::{Measurements, SensorSuite};
use vip_model::state::PlantRate;
use vip_model::{Inputs, Plant, PlantState, StepError};

use crate::input::scenario::Scenario;
use crate::link::{FswLink, InProcess};
use fault_metrics::FaultTracker;
use metrics::{Metrics, Rms};
pub use prepare::Prepared;
use summary::{CommandRecord, FailureRecord, ModeRecord, Summary, lost_axes_note, verdict};

/// What the run records at an output tick: one row of the time series. Plain numbers,
/// copied, so that handing one to a [`RowSink`] allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Nominal time of the tick, s.
    pub time_s: f64,
    /// Attitude error: rotation vector of the rotation from the target to the bus, deg.
    pub att_err_deg: [f64; 3],
    /// True bus angular rate, bus frame, rad/s.
    pub rate_rad_s: [f64; 3],
    /// Up-platform position minus its reference position, bus frame, m.
    pub up_offset_m: [f64; 3],
    /// Up-platform attitude relative to the bus, rotation vector, rad.
    pub up_rotation_rad: [f64; 3],
    /// Number of struts: the meaningful first entries of the strut arrays.
    pub n_struts: usize,
    /// Strut lengths, m, by strut index.
    pub strut_length_m: [f64; MAX_STRUTS],
    /// Strut axial forces (tension positive), N, by strut index.
    pub strut_force_n: [f64; MAX_STRUTS],
    /// Gimbal angles, rad, by CMG index.
    pub gimbal_angle_rad: [f64; NUM_CMGS],
    /// Gimbal rates, rad/s, by CMG index.
    pub gimbal_rate_rad_s: [f64; NUM_CMGS],
    /// Torque the struts apply to the bus about its centre of mass, bus frame, N m.
    pub bus_torque_nm: [f64; 3],
    /// Force the struts apply to the bus, bus frame, N.
    pub bus_force_n: [f64; 3],
    /// RMS of the 80-120 Hz bus torque norm over the base ticks since the last row, N m.
    pub rotor_band_torque_rms_nm: f64,
    /// Norm of the > 1 Hz high-passed bus rate at this tick, rad/s.
    pub rate_jitter_rad_s: f64,
}

/// Where the rows of a run go (`output::timeseries::TimeseriesWriter`, a layer above, writes
/// `timeseries.csv`; a `Vec<Row>` keeps them in memory). An error ends the run with it.
pub trait RowSink {
    /// Before the first tick, after the set-up: the number of struts of every row.
    fn begin(&mut self, n_struts: usize) -> anyhow::Result<()>;
    /// One row, in time order.
    fn row(&mut self, row: &Row) -> anyhow::Result<()>;
    /// After the last tick (also of a run that stopped early).
    fn end(&mut self) -> anyhow::Result<()>;
}

impl RowSink for Vec<Row> {
    fn begin(&mut self, _n_struts: usize) -> anyhow::Result<()> {
        Ok(())
    }

    fn row(&mut self, row: &Row) -> anyhow::Result<()> {
        self.push(*row);
        Ok(())
    }

    fn end(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// The sensor frame the flight software receives.
pub fn sensor_frame(m: &Measurements) -> SensorFrame<f64> {
    let q = m.star_tracker.value;
    let mut frame = SensorFrame::<f64> {
        tick: m.tick,
        time_s: m.t_s,
        star_q_inertial_from_bus: [q.w, q.i, q.j, q.k],
        // A sample the sensor did not deliver (blinded, dropout) is not fresh.
        star_fresh: m.star_tracker.fresh && m.star_tracker.valid,
        omega_bus_rad_s: m.bus_gyro_rad_s.value.into(),
        bus_gyro_fresh: m.bus_gyro_rad_s.fresh && m.bus_gyro_rad_s.valid,
        omega_up_rad_s: m.up_gyro_rad_s.value.into(),
        up_gyro_fresh: m.up_gyro_rad_s.fresh && m.up_gyro_rad_s.valid,
        n_struts: u8::try_from(m.n_struts).unwrap_or(u8::MAX),
        struts_fresh: m.strut_length_m.fresh,
        gimbal_angle_rad: m.gimbal_angle_rad.value,
        gimbal_rate_rad_s: m.gimbal_rate_rad_s.value,
        ..SensorFrame::default()
    };
    frame.strut_length_m = m.strut_length_m.value;
    frame.strut_force_n = m.strut_force_n.value;
    frame
}

/// The initial state: the bus turned by the initial error from the target (identity),
/// turning at the initial rate; the up platform rigidly with it at its reference pose.
pub fn initial_state(reference: &PlantState, error_deg: [f64; 3], rate_deg_s: [f64; 3]) -> PlantState {
    let q = UnitQuaternion::from_scaled_axis(Vector3::from(error_deg).map(f64::to_radians));
    let w_body = Vector3::from(rate_deg_s).map(f64::to_radians);
    let w_e = q * w_body;
    let mut s = *reference;
    s.bus.attitude = q.into_inner();
    s.bus.omega_rad_s = w_body;
    s.up.attitude = q.into_inner();
    s.up.omega_rad_s = w_body;
    s.up.position_m = q * reference.up.position_m;
    s.up.velocity_m_s = w_e.cross(&s.up.position_m);
    s
}

/// What a run produces in memory.
pub struct RunResult {
    /// The summary.
    pub summary: Summary,
    /// Every event the flight software reported, in the order its telemetry carried them.
    pub events: Vec<vip_msgs::EventEntry>,
}

/// Runs the scenario of `prepared` in one process, handing its rows to `rows` if given
/// (the caller writes the summary). `progress` is called with the fraction done.
pub fn run(prepared: &Prepared, rows: Option<&mut dyn RowSink>, progress: impl FnMut(f64)) -> anyhow::Result<RunResult> {
    run_with(prepared, rows, &mut InProcess::new(prepared.scenario())?, progress)
}

/// Runs the scenario of `prepared` with the flight software behind `fsw`: the plant
/// side of [`run`].
///
/// A plant or link failure in the loop stops the run and is reported in the summary
/// (`complete: false`, `error`), with the rows up to it; an error of `rows` or of the
/// set-up is returned.
pub fn run_with(
    prepared: &Prepared,
    mut rows: Option<&mut dyn RowSink>,
    fsw: &mut dyn FswLink,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<RunResult> {
    let scn = prepared.scenario();
    let started = Instant::now();
    let mut lp = Loop::new(prepared)?;
    if let Some(r) = rows.as_deref_mut() {
        r.begin(scn.config.n_struts())?;
    }
    let error = lp.run(fsw, rows.as_deref_mut(), &mut progress)?;
    progress(1.0);
    if let Some(r) = rows {
        r.end()?;
    }
    let events = std::mem::take(&mut lp.events);
    let mut summary = lp.finish(error, fsw, started);
    summary.events_reported = events.len();
    Ok(RunResult { summary, events })
}

/// The plant side of a run from its set-up to its summary: what the loop carries from
/// one step to the next.
struct Loop<'a> {
    scn: &'a Scenario,
    plant: Plant,
    cluster: CmgCluster,
    /// The scenario's CMG failures (stuck or biased gimbal servos, rotors spinning down).
    cmg_failures: CmgFailures,
    gimbals: CmgState,
    sensors: SensorSuite,
    metrics: Metrics,
    faults: FaultTracker,
    /// The flight software's events as its telemetry reported them (`events.csv`).
    events: Vec<vip_msgs::EventEntry>,
    /// Events the flight software could not fit into its telemetry.
    events_lost: u64,
    /// Joint-limit and clearance contacts.
    contacts: contacts::ContactTracker,
    /// Plant steps per base tick.
    per_tick: u64,
    /// Base ticks per row.
    ticks_per_row: u64,
    n_steps: u64,
    slew_q: Option<UnitQuaternion<f64>>,
    target: UnitQuaternion<f64>,
    /// Gimbal-rate command, rad/s, held between base ticks.
    rate_cmd: [f64; NUM_CMGS],
    /// Strut actuator forces, N, held like the gimbal rates (the fault-aware monitor's dither).
    strut_cmd: [f64; MAX_STRUTS],
    /// The rotor-band torque since the last row.
    band: Rms,
    /// Rotor phasor turns over h/2 and h.
    half_turn: RotorPhasors,
    full_turn: RotorPhasors,
    /// The rotor phasors at the plant's present time, turned on by `full_turn` each step
    /// and computed afresh every [`PHASOR_ANCHOR_STEPS`] steps (`phasor_age` counts).
    phasors: RotorPhasors,
    phasor_age: u32,
    /// The last tick's loads and plant rate at the present state: the next step's first
    /// RK4 stage when its loads are the same (the commands held).
    known: Option<(Inputs, PlantRate)>,
    /// Nominal time of the last step begun, s.
    t_reached: f64,
    /// The scenario's environment and the bodies it acts on, if it has one.
    env: Option<(Environment, Bodies)>,
    /// The scenario's commands with their times, s, and the next one to send.
    script: Vec<(f64, vip_fsw::Command)>,
    next_command: usize,
    /// The mode reported with each change of it: time, s, and mode.
    mode_history: Vec<(f64, vip_fsw::Mode)>,
}

impl<'a> Loop<'a> {
    fn new(prepared: &'a Prepared) -> anyhow::Result<Self> {
        let scn = prepared.scenario();
        let cfg = &scn.config;
        let h = scn.step_s;
        let mut plant = Plant::new(cfg, scn.strut_model, h);
        for f in &scn.failures {
            plant.schedule(*f)?;
        }
        plant.set_state(initial_state(plant.state(), scn.initial.attitude_error_deg, scn.initial.rate_deg_s));
        let cluster = CmgCluster::new(&cfg.cmg, scn.disturbances.imbalance);
        let mut cmg_failures = CmgFailures::new();
        for f in &scn.cmg_failures {
            // Checked by the scenario reader (CMG id, one failure per CMG, values).
            cmg_failures.schedule(*f).map_err(|e| anyhow::anyhow!("CMG failure on CMG {}: {e}", f.cmg + 1))?;
        }
        let mut sensors = SensorSuite::new(&cfg.sensors, scn.seed, scn.disturbances.sensor_noise).context("sensors")?;
        for f in &scn.sensor_faults {
            // Checked by the scenario reader against the same platform.
            sensors.schedule(*f, cfg.n_struts()).map_err(|e| anyhow::anyhow!("sensor fault on {}: {e}", f.sensor))?;
        }
        let base_hz = cfg.controller.fdi_rate_hz;
        let per_tick = scn.steps_per_fsw_tick();
        let contacts = contacts::ContactTracker::new(plant.model().contacts(), 1.0 / base_hz);
        let (half_turn, full_turn) = (cluster.rotor_turn(0.5 * h), cluster.rotor_turn(h));
        let cluster_phasors = cluster.rotor_phasors(plant.time_s());
        Ok(Self {
            scn,
            cluster,
            cmg_failures,
            gimbals: CmgState::default(),
            sensors,
            metrics: Metrics::new(scn.duration_s, base_hz),
            faults: FaultTracker::new(&scn.failures, prepared.mechanisms(), scn.duration_s, 1.0 / base_hz)
                .with_sensor_faults(scn.sensor_faults.iter().map(|f| (f.sensor.to_string(), f.at_s)).collect())
                .with_cmg_failures(scn.cmg_failures.iter().map(|f| (u8::try_from(f.cmg + 1).unwrap_or(u8::MAX), f.at_s)).collect()),
            events: Vec::new(),
            events_lost: 0,
            contacts,
            per_tick,
            // Rows are written at base ticks: the output rate is capped at the monitor rate.
            ticks_per_row: (scn.steps_per_output() / per_tick).max(1),
            n_steps: scn.n_steps(),
            slew_q: scn.slew.map(|s| UnitQuaternion::from_scaled_axis(Vector3::from(s.target_deg).map(f64::to_radians))),
            target: UnitQuaternion::identity(),
            rate_cmd: [0.0; NUM_CMGS],
            strut_cmd: [0.0; MAX_STRUTS],
            band: Rms::default(),
            half_turn,
            full_turn,
            known: None,
            phasors: cluster_phasors,
            phasor_age: 0,
            t_reached: 0.0,
            env: environment(scn, &plant),
            plant,
            script: commands::script(scn)?,
            next_command: 0,
            mode_history: Vec::new(),
        })
    }

    /// Steps to the end, or to the plant or link failure that stops the run (returned).
    fn run(
        &mut self,
        fsw: &mut dyn FswLink,
        mut rows: Option<&mut (dyn RowSink + '_)>,
        progress: &mut dyn FnMut(f64),
    ) -> anyhow::Result<Option<String>> {
        for i in 0..=self.n_steps {
            // The nominal instant of this step (the plant's own clock sums the steps and
            // drifts from it by rounding, 4e-10 s over 120 s).
            let t = i as f64 * self.scn.step_s;
            self.t_reached = t;
            if i.is_multiple_of(self.per_tick) {
                let tick = i / self.per_tick;
                if let ControlFlow::Break(e) = self.tick(tick, t, fsw, rows.as_deref_mut())? {
                    return Ok(Some(e));
                }
                if tick.is_multiple_of(1000) {
                    progress(i as f64 / self.n_steps as f64);
                }
            }
            if i == self.n_steps {
                break;
            }
            if let Err(e) = self.step() {
                return Ok(Some(e.to_string()));
            }
        }
        Ok(None)
    }

    /// Base tick `tick` at `t`: sensors, one exchange with the flight software, figures
    /// of merit, and the row if one is due.
    fn tick(
        &mut self,
        tick: u64,
        t: f64,
        fsw: &mut dyn FswLink,
        rows: Option<&mut (dyn RowSink + '_)>,
    ) -> anyhow::Result<ControlFlow<String>> {
        if let (Some(s), Some(q)) = (self.scn.slew, self.slew_q)
            && t + 1e-9 >= s.at_s
        {
            // Once: a target command after the slew stands.
            self.target = q;
            self.slew_q = None;
        }
        // The commands due, handed over before this tick's exchange to run at its step.
        while let Some((at, c)) = self.script.get(self.next_command).copied()
            && t + 1e-9 >= at
        {
            self.next_command += 1;
            let accepted = match fsw.submit(c.at(tick), tick) {
                Ok(r) => r.is_ok(),
                Err(e) => return Ok(ControlFlow::Break(format!("command {} at {at} s: {e:#}", c.opcode))),
            };
            if accepted && c.opcode == vip_fsw::Opcode::Target as u8 {
                // The figures follow the new target, as the flight software does.
                let [w, x, y, z] = c.target_wxyz().map(f64::from);
                self.target = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            }
        }
        // The loads at the plant's own clock, as the next step's first stage takes them.
        let tp = self.plant.time_s();
        // A gimbal stuck from the next step on reads still already (the step holds it).
        self.cmg_failures.hold_stuck(tp, &mut self.gimbals);
        let mut inputs = cmg_loads(&self.cluster, &self.cmg_failures, tp, &self.phasors, self.plant.state(), &self.gimbals, &self.rate_cmd);
        inputs.strut_actuator_n = self.strut_cmd;
        if let Some((env, bodies)) = &self.env {
            env.add_to(bodies, tp, self.plant.state(), &mut inputs);
        }
        let eval = match self.plant.evaluate(&inputs) {
            Ok(e) => e,
            Err(e) => return Ok(ControlFlow::Break(e.to_string())),
        };
        self.known = Some((inputs, eval.rate));
        let m = self.sensors.sample(tick, t, self.plant.state(), &eval, &self.gimbals);
        let cmd = match fsw.exchange(&sensor_frame(m), &self.target) {
            Ok(c) => c,
            Err(e) => return Ok(ControlFlow::Break(format!("flight-software link: {e:#}"))),
        };
        self.rate_cmd = cmd.gimbal_rate_cmd_rad_s;
        self.strut_cmd = cmd.strut_force_cmd_n;
        if self.mode_history.last().is_none_or(|(_, m)| *m != cmd.mode) {
            self.mode_history.push((t, cmd.mode));
        }
        if let Some(tm) = fsw.telemetry() {
            self.faults.telemetry(t, tm);
            self.events.extend_from_slice(tm.events());
            self.events_lost += u64::from(tm.events_lost);
        }
        let s = self.plant.state();
        let err_deg = (self.target.inverse() * s.bus.unit_attitude()).scaled_axis().map(f64::to_degrees);
        if fsw.wants_truth() {
            fsw.truth(&self.truth(tick, t, &err_deg, &eval));
        }
        self.faults.plant(t, &eval, &err_deg);
        self.contacts.plant(&eval);
        let filtered = self.metrics.push(t, &err_deg, &s.bus.omega_rad_s, &eval.bus_torque_nm);
        self.metrics.push_platform_rotation(s.up_attitude_in_bus().angle().to_degrees());
        self.band.push(filtered.rotor_band_torque_nm);
        if tick.is_multiple_of(self.ticks_per_row)
            && let Some(sink) = rows
        {
            let band_rms = std::mem::take(&mut self.band).value();
            sink.row(&self.row(t, &err_deg, &eval, band_rms, filtered.rate_jitter_rad_s))?;
        }
        Ok(ControlFlow::Continue(()))
    }

    fn row(&self, t: f64, err_deg: &Vector3<f64>, eval: &Evaluation, band_rms: f64, jitter: f64) -> Row {
        let s = self.plant.state();
        let rel_pos = s.up_position_in_bus_m() - self.plant.model().up_position_bus_m;
        let rel_rot = s.up_attitude_in_bus().scaled_axis();
        let mut row = Row {
            time_s: t,
            att_err_deg: (*err_deg).into(),
            rate_rad_s: s.bus.omega_rad_s.into(),
            up_offset_m: rel_pos.into(),
            up_rotation_rad: rel_rot.into(),
            n_struts: eval.n_struts,
            strut_length_m: [0.0; MAX_STRUTS],
            strut_force_n: [0.0; MAX_STRUTS],
            gimbal_angle_rad: self.gimbals.gimbal_angle_rad,
            gimbal_rate_rad_s: self.gimbals.gimbal_rate_rad_s,
            bus_torque_nm: eval.bus_torque_nm.into(),
            bus_force_n: eval.bus_force_n.into(),
            rotor_band_torque_rms_nm: band_rms,
            rate_jitter_rad_s: jitter,
        };
        for (k, o) in eval.struts.iter().take(eval.n_struts).enumerate() {
            row.strut_length_m[k] = o.length_m;
            row.strut_force_n[k] = o.force_n;
        }
        row
    }

    /// The plant's true state at base tick `tick` (the SIL link's telemetry tap).
    fn truth(&self, tick: u64, t: f64, err_deg: &Vector3<f64>, eval: &Evaluation) -> vip_msgs::TruthMsg {
        let s = self.plant.state();
        let q = s.bus.unit_attitude();
        let mut m = vip_msgs::TruthMsg {
            tick,
            time_s: t,
            q_inertial_from_bus: [q.w, q.i, q.j, q.k],
            omega_bus_rad_s: s.bus.omega_rad_s.into(),
            attitude_error_deg: (*err_deg).into(),
            up_offset_m: (s.up_position_in_bus_m() - self.plant.model().up_position_bus_m).into(),
            up_rotation_rad: s.up_attitude_in_bus().scaled_axis().into(),
            gimbal_angle_rad: self.gimbals.gimbal_angle_rad,
            gimbal_rate_rad_s: self.gimbals.gimbal_rate_rad_s,
            bus_torque_nm: eval.bus_torque_nm.into(),
            n_struts: u8::try_from(eval.n_struts).unwrap_or(u8::MAX),
            ..vip_msgs::TruthMsg::default()
        };
        for (k, o) in eval.struts.iter().take(eval.n_struts.min(vip_msgs::MAX_STRUTS)).enumerate() {
            m.strut_length_m[k] = o.length_m;
            m.strut_force_n[k] = o.force_n;
        }
        m
    }

    /// One plant step of `h` with the held commands.
    fn step(&mut self) -> Result<(), StepError> {
        let h = self.scn.step_s;
        let t0 = self.plant.time_s();
        let mut held = self.gimbals;
        self.cmg_failures.hold_stuck(t0, &mut held);
        if held != self.gimbals {
            // The tick's loads were of the gimbals before the onset.
            self.gimbals = held;
            self.known = None;
        }
        let (cluster, failures, cmd, strut_cmd, env) = (&self.cluster, &self.cmg_failures, self.rate_cmd, self.strut_cmd, &self.env);
        let h0 = cluster.rotor_momentum_nms();
        // The rotor phases at the RK4 stage times t, t + h/2, t + h, from the present
        // phasors turned on (a sincos per line per step saved, and the same phasors as the
        // tick's loads, so its evaluation can stand for the first stage).
        let p0 = self.phasors;
        let stages = [p0, p0.turned(&self.half_turn), p0.turned(&self.full_turn)];
        self.phasor_age += 1;
        // Re-anchored now and then, so the products' rounding (1e-16 per turn) never builds up.
        self.phasors = if self.phasor_age >= PHASOR_ANCHOR_STEPS {
            self.phasor_age = 0;
            cluster.rotor_phasors(t0 + h)
        } else {
            stages[2]
        };
        let known = self.known.take();
        self.plant.step_coupled_reusing(h, &mut self.gimbals, known.as_ref().map(|(i, r)| (i, r)), |t, x, g| {
            let phasors = cluster.stage_phasors(&stages, t0, h, t);
            // The servo's failures as at the step's start, the rotors' decay at the stage's time.
            let rate = failures.rate(cluster, t0, g, &cmd);
            let (force_up_n, torque_up_nm) = cluster.loads_up_rotors(&phasors, g, &rate.rate_rate, &x.up, &failures.rotors(h0, t));
            let mut inputs = Inputs { force_up_n, torque_up_nm, strut_actuator_n: strut_cmd, ..Inputs::default() };
            // The environment's loads from this stage's state and time.
            if let Some((env, bodies)) = env {
                env.add_to(bodies, t, x, &mut inputs);
            }
            (inputs, rate)
        })
    }

    /// The summary of the run, stopped by `error` or complete.
    fn finish(self, error: Option<String>, fsw: &dyn FswLink, started: Instant) -> Summary {
        let scn = self.scn;
        let figures = self.metrics.finish(reference_error_deg(scn));
        let faults = self.faults.finish();
        let wall = started.elapsed().as_secs_f64();
        let sim_time = self.t_reached;
        Summary {
            scenario: scn.name.clone(),
            config: scn.config_path.display().to_string(),
            n_struts: scn.config.n_struts(),
            strut_model: scn.strut_model.name().to_string(),
            controller: scn.controller.name().to_string(),
            seed: scn.seed,
            failures: scn.failures.iter().map(FailureRecord::of).collect(),
            sensor_faults: scn.sensor_faults.iter().map(summary::SensorFaultRecord::of).collect(),
            cmg_failures: scn.cmg_failures.iter().map(summary::CmgFailureRecord::of).collect(),
            verdict: verdict(&figures, error.as_deref(), &scn.failures) + &lost_axes_note(&faults),
            figures,
            sim_time_s: sim_time,
            wall_time_s: wall,
            speed_x_real_time: sim_time / wall.max(1e-9),
            complete: error.is_none(),
            error,
            faults,
            realtime: fsw.realtime_summary(),
            target: fsw.target_summary(),
            environment: scn.environment.as_ref().map(summary::EnvironmentRecord::of),
            contacts: self.contacts.finish(),
            mode_history: self.mode_history.iter().map(|(t, m)| ModeRecord { t_s: *t, mode: m.name().to_string() }).collect(),
            // Only with commands: a run without them reads the same over every link.
            commands: if scn.commands.is_empty() { None } else { fsw.command_counters().map(|c| CommandRecord::of(&c)) },
            events_reported: 0,
            events_lost: self.events_lost,
        }
    }
}

/// The error the stability bound is relative to: the larger of the initial error and
/// any slew angle, deg.
fn reference_error_deg(scn: &Scenario) -> f64 {
    scn.initial
        .attitude_error_deg
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt()
        .max(scn.slew.map_or(0.0, |s| Vector3::from(s.target_deg).norm()))
}

/// The scenario's environment, if it applies any load, with the plant's bodies.
fn environment(scn: &Scenario, plant: &Plant) -> Option<(Environment, Bodies)> {
    scn.environment.map(|e| e.model).filter(Environment::is_active).map(|e| (e, Bodies::of(plant.model())))
}

/// Steps between fresh computations of the rotor phasors (0.5 s at the 0.5 ms step).
const PHASOR_ANCHOR_STEPS: u32 = 1000;

/// Loads on the up platform at `t`: CMG reaction torque plus rotor imbalance, the
/// gimbals under the held rate command `cmd` and the CMG failures begun by `t`.
fn cmg_loads(
    cluster: &CmgCluster,
    failures: &CmgFailures,
    t: f64,
    phasors: &RotorPhasors,
    x: &PlantState,
    g: &CmgState,
    cmd: &[f64; NUM_CMGS],
) -> Inputs {
    let accel = failures.rate(cluster, t, g, cmd).rate_rate;
    let rotors = failures.rotors(cluster.rotor_momentum_nms(), t);
    let (force_up_n, torque_up_nm) = cluster.loads_up_rotors(phasors, g, &accel, &x.up, &rotors);
    Inputs { force_up_n, torque_up_nm, ..Inputs::default() }
}
