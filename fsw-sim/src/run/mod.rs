//! The closed-loop simulation of one scenario: plant (bus, up platform, struts), CMG
//! cluster, sensors, figures of merit and outputs on one side, the flight software on
//! the other, behind [`FswLink`] ("given the sensor frame of tick k, the command of
//! tick k"). [`run`] calls the controller directly ([`InProcess`]); the software in
//! the loop (`crate::sil`) runs the same [`run_with`] through shared memory.
//!
//! Timing: the plant advances by the scenario's step `h` (RK4, the CMG gimbals in the
//! same stages, the rotor imbalance evaluated at every stage time). Every
//! `k = 1 / (fdi_rate h)` plant steps is a base tick of the flight software: the
//! sensors sample the plant, the flight software steps once and its gimbal-rate
//! command is held until the next tick (zero-order hold). The figures of merit are
//! sampled at the base tick; the time series is written at the output rate.
//!
//! Before the loop, [`prepare`] checks the step against the dynamics and computes the
//! mechanisms of the scenario's fractures: the loop takes a [`Prepared`] scenario and
//! calls no analysis while it runs.

pub mod fault_metrics;
pub mod metrics;
pub mod prepare;
pub mod summary;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use nalgebra::{UnitQuaternion, Vector3};
use vip_fsw::SensorFrame;
use vip_model::cmg::{CmgCluster, CmgState};
use vip_model::dynamics::Evaluation;
use vip_model::sensors::{Measurements, SensorSuite};
use vip_model::{Inputs, Plant, PlantState};

use crate::link::{FswLink, InProcess};
use crate::run::metrics::Metrics;
pub use crate::run::prepare::Prepared;
use summary::{FailureRecord, Summary, lost_axes_note, verdict};

/// The time-series columns, in order (strut and gimbal columns expanded).
pub fn columns(n_struts: usize) -> Vec<String> {
    let mut c: Vec<String> = ["time_s", "att_err_x_deg", "att_err_y_deg", "att_err_z_deg", "rate_x_rad_s", "rate_y_rad_s", "rate_z_rad_s"]
        .iter()
        .chain(["up_dx_m", "up_dy_m", "up_dz_m", "up_rx_rad", "up_ry_rad", "up_rz_rad"].iter())
        .map(|s| s.to_string())
        .collect();
    for i in 1..=n_struts {
        c.push(format!("strut{i}_length_m"));
        c.push(format!("strut{i}_force_n"));
    }
    for j in 1..=vip_model::consts::NUM_CMGS {
        c.push(format!("gimbal{j}_angle_rad"));
        c.push(format!("gimbal{j}_rate_rad_s"));
    }
    for s in ["bus_torque_x_nm", "bus_torque_y_nm", "bus_torque_z_nm", "bus_force_x_n", "bus_force_y_n", "bus_force_z_n"] {
        c.push(s.to_string());
    }
    c.push("rotor_band_torque_rms_nm".into());
    c.push("rate_jitter_rad_s".into());
    c
}

/// The sensor frame the flight software receives.
pub fn sensor_frame(m: &Measurements) -> SensorFrame<f64> {
    let q = m.star_tracker.value;
    let mut frame = SensorFrame::<f64> {
        tick: m.tick,
        time_s: m.t_s,
        star_q_inertial_from_bus: [q.w, q.i, q.j, q.k],
        star_fresh: m.star_tracker.fresh,
        omega_bus_rad_s: m.bus_gyro_rad_s.value.into(),
        bus_gyro_fresh: m.bus_gyro_rad_s.fresh,
        omega_up_rad_s: m.up_gyro_rad_s.value.into(),
        up_gyro_fresh: m.up_gyro_rad_s.fresh,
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
}

/// Runs the scenario of `prepared` in one process. With `out`, writes `timeseries.csv`
/// and `summary.json` there (the caller adds plots and the report). `progress` is
/// called with the fraction done.
pub fn run(prepared: &Prepared, out: Option<&Path>, progress: impl FnMut(f64)) -> anyhow::Result<RunResult> {
    run_with(prepared, out, &mut InProcess::new(prepared.scenario())?, progress)
}

/// Runs the scenario of `prepared` with the flight software behind `fsw`: the plant
/// side of [`run`].
pub fn run_with(
    prepared: &Prepared,
    out: Option<&Path>,
    fsw: &mut dyn FswLink,
    mut progress: impl FnMut(f64),
) -> anyhow::Result<RunResult> {
    let scn = prepared.scenario();
    let cfg = &scn.config;
    let h = scn.step_s;
    let started = Instant::now();
    let mut plant = Plant::new(cfg, scn.strut_model, h);
    for f in &scn.failures {
        plant.schedule(*f).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    plant.set_state(initial_state(plant.state(), scn.initial.attitude_error_deg, scn.initial.rate_deg_s));
    let cluster = CmgCluster::new(&cfg.cmg, scn.disturbances.imbalance);
    let mut gimbals = CmgState::default();
    let mut sensors =
        SensorSuite::new(&cfg.sensors, scn.seed, scn.disturbances.sensor_noise).map_err(|e| anyhow::anyhow!("sensors: {e}"))?;
    let base_hz = cfg.controller.fdi_rate_hz;
    let per_tick = scn.steps_per_fsw_tick();
    // Rows are written at base ticks: the output rate is capped at the monitor rate.
    let ticks_per_row = (scn.steps_per_output() / per_tick).max(1);
    let n_steps = scn.n_steps();
    let n_struts = cfg.n_struts();
    let slew_q = scn.slew.map(|s| UnitQuaternion::from_scaled_axis(Vector3::from(s.target_deg).map(f64::to_radians)));
    let reference_error = scn
        .initial
        .attitude_error_deg
        .iter()
        .map(|x| x * x)
        .sum::<f64>()
        .sqrt()
        .max(scn.slew.map_or(0.0, |s| Vector3::from(s.target_deg).norm()));

    let mut csv = match out {
        Some(dir) => {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            let path = dir.join("timeseries.csv");
            let mut w = BufWriter::new(File::create(&path).with_context(|| format!("creating {}", path.display()))?);
            writeln!(w, "{}", columns(n_struts).join(","))?;
            Some(w)
        }
        None => None,
    };
    let mut metrics = Metrics::new(scn.duration_s, base_hz);
    let mut target = UnitQuaternion::identity();
    let mut rate_cmd = [0.0; 4];
    // Strut actuator forces, held like the gimbal rates (the fault-aware monitor's dither).
    let mut strut_cmd = [0.0; vip_model::consts::MAX_STRUTS];
    let mut faults = crate::run::fault_metrics::FaultTracker::new(&scn.failures, prepared.mechanisms(), scn.duration_s, 1.0 / base_hz);
    let mut band_sq = 0.0;
    let mut band_n = 0u32;
    let (half_turn, full_turn) = (cluster.rotor_turn(0.5 * h), cluster.rotor_turn(h));
    let mut error: Option<String> = None;
    let mut t_reached = 0.0;
    let mut row = String::new();
    for i in 0..=n_steps {
        // The nominal instant of this step (the plant's own clock sums the steps and
        // drifts from it by rounding, 4e-10 s over 120 s).
        let t = i as f64 * h;
        t_reached = t;
        if i.is_multiple_of(per_tick) {
            let tick = i / per_tick;
            if let (Some(s), Some(q)) = (scn.slew, slew_q)
                && t + 1e-9 >= s.at_s
                && target != q
            {
                target = q;
            }
            let mut inputs = cmg_loads(&cluster, t, plant.state(), &gimbals);
            inputs.strut_actuator_n = strut_cmd;
            let eval = match plant.evaluate(&inputs) {
                Ok(e) => e,
                Err(e) => {
                    error = Some(e.to_string());
                    break;
                }
            };
            let m = sensors.sample(tick, t, plant.state(), &eval, &gimbals);
            let cmd = match fsw.exchange(&sensor_frame(m), &target) {
                Ok(c) => c,
                Err(e) => {
                    error = Some(format!("flight-software link: {e:#}"));
                    break;
                }
            };
            rate_cmd = cmd.gimbal_rate_cmd_rad_s;
            strut_cmd = cmd.strut_force_cmd_n;
            if let Some(tm) = fsw.telemetry() {
                faults.telemetry(t, tm);
            }
            let s = plant.state();
            let err_deg = (target.inverse() * s.bus.unit_attitude()).scaled_axis().map(f64::to_degrees);
            faults.plant(t, &eval, &err_deg);
            let filtered = metrics.push(t, &err_deg, &s.bus.omega_rad_s, &eval.bus_torque_nm);
            band_sq += filtered.rotor_band_torque_nm.powi(2);
            band_n += 1;
            if tick.is_multiple_of(ticks_per_row)
                && let Some(w) = csv.as_mut()
            {
                let rms = (band_sq / f64::from(band_n.max(1))).sqrt();
                (band_sq, band_n) = (0.0, 0);
                format_row(&mut row, t, &err_deg, s, &plant, &eval, &gimbals, rms, filtered.rate_jitter_rad_s);
                w.write_all(row.as_bytes())?;
            }
            if tick.is_multiple_of(1000) {
                progress(i as f64 / n_steps as f64);
            }
        }
        if i == n_steps {
            break;
        }
        let cmd = rate_cmd;
        // The rotor phases at the RK4 stage times t, t + h/2, t + h, from one set of
        // phasors turned on; any other time (a step split at a failure onset) directly.
        let t0 = plant.time_s();
        let p0 = cluster.rotor_phasors(t0);
        let turn = |p: &[(f64, f64); 4], r: &[(f64, f64); 4]| {
            core::array::from_fn(|j| (p[j].0 * r[j].0 - p[j].1 * r[j].1, p[j].1 * r[j].0 + p[j].0 * r[j].1))
        };
        let stages = [p0, turn(&p0, &half_turn), turn(&p0, &full_turn)];
        let stepped = plant.step_coupled(h, &mut gimbals, |t, x, g| {
            let k = (t - t0) / h;
            let phasors = match k {
                _ if k.abs() < 1e-9 => stages[0],
                _ if (k - 0.5).abs() < 1e-9 => stages[1],
                _ if (k - 1.0).abs() < 1e-9 => stages[2],
                _ => cluster.rotor_phasors(t),
            };
            let (force_up_n, torque_up_nm) = cluster.loads_up(&phasors, g, &x.up.omega_rad_s);
            (Inputs { force_up_n, torque_up_nm, strut_actuator_n: strut_cmd, ..Inputs::default() }, cluster.rate(g, &cmd))
        });
        if let Err(e) = stepped {
            error = Some(e.to_string());
            break;
        }
    }
    progress(1.0);
    if let Some(w) = csv.as_mut() {
        w.flush()?;
    }
    let figures = metrics.finish(reference_error);
    let faults = faults.finish();
    let wall = started.elapsed().as_secs_f64();
    let sim_time = t_reached;
    let summary = Summary {
        scenario: scn.name.clone(),
        config: scn.config_path.display().to_string(),
        n_struts,
        strut_model: scn.strut_model.name(),
        controller: scn.controller.name(),
        seed: scn.seed,
        failures: scn.failures.iter().map(|f| FailureRecord { strut: f.strut, kind: f.kind.name(), at: f.at_s }).collect(),
        verdict: verdict(&figures, error.as_deref(), &scn.failures) + &lost_axes_note(&faults),
        figures,
        sim_time_s: sim_time,
        wall_time_s: wall,
        speed_x_real_time: sim_time / wall.max(1e-9),
        complete: error.is_none(),
        error,
        faults,
        realtime: fsw.realtime_summary(),
    };
    if let Some(dir) = out {
        let path = dir.join("summary.json");
        let mut f = BufWriter::new(File::create(&path).with_context(|| format!("creating {}", path.display()))?);
        serde_json::to_writer_pretty(&mut f, &summary)?;
        writeln!(f)?;
        f.flush()?;
    }
    Ok(RunResult { summary })
}

/// Loads on the up platform: CMG reaction torque plus rotor imbalance.
fn cmg_loads(cluster: &CmgCluster, t: f64, x: &PlantState, g: &CmgState) -> Inputs {
    let (force_up_n, torque_up_nm) = cluster.loads_up(&cluster.rotor_phasors(t), g, &x.up.omega_rad_s);
    Inputs { force_up_n, torque_up_nm, ..Inputs::default() }
}

#[allow(clippy::too_many_arguments)]
fn format_row(
    row: &mut String,
    t: f64,
    err_deg: &Vector3<f64>,
    s: &PlantState,
    plant: &Plant,
    eval: &Evaluation,
    g: &CmgState,
    band_rms: f64,
    jitter: f64,
) {
    use std::fmt::Write as _;
    row.clear();
    let rel_pos = s.up_position_in_bus_m() - plant.model().up_position_bus_m;
    let rel_rot = s.up_attitude_in_bus().scaled_axis();
    // Shortest round-trip form, with an exponent where it is shorter ("1e-19", not
    // nineteen zeros); NaN and infinities as Rust parses them back.
    let mut buf = ryu::Buffer::new();
    let mut push = |x: f64| {
        if x.is_finite() {
            row.push_str(buf.format_finite(x));
        } else {
            let _ = write!(row, "{x}");
        }
        row.push(',');
    };
    push(t);
    err_deg.iter().for_each(|x| push(*x));
    s.bus.omega_rad_s.iter().for_each(|x| push(*x));
    rel_pos.iter().chain(rel_rot.iter()).for_each(|x| push(*x));
    for o in eval.struts.iter().take(eval.n_struts) {
        push(o.length_m);
        push(o.force_n);
    }
    for j in 0..vip_model::consts::NUM_CMGS {
        push(g.gimbal_angle_rad[j]);
        push(g.gimbal_rate_rad_s[j]);
    }
    eval.bus_torque_nm.iter().chain(eval.bus_force_n.iter()).for_each(|x| push(*x));
    push(band_rms);
    push(jitter);
    row.pop();
    row.push('\n');
}
