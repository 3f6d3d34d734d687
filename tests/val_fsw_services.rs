//! The flight-software services of the fault-aware controller (`vip_fsw::modes`,
//! `vip_fsw::commands`, `vip_fsw::events`) in the closed loop and on its own:
//!
//! - every safe condition provokes safe mode (commanded; FDI inconclusive; estimator
//!   stale; CMG capability lost; lost-axis drift in the slew-time fracture), and only a
//!   command leaves it;
//! - commands are accepted, refused with their reason, and run at their tick;
//! - a parameter table with a bad CRC is refused, a good one activated at the next tick;
//! - an FDI reset clears a false latch (a load cell reading what a fracture reads, for
//!   half a second, injected into the frames) and gives back the healthy law.
//!
//! The closed loop runs through `run::run_with` with a link that hosts the controller
//! directly and records its telemetry every tick.

use fsw_sim::fsw::fault_params::fault_aware_params;
use fsw_sim::input::scenario::{ControllerKind, Scenario, ScenarioCommand, ScheduledCommand, TableValues, load_scenario};
use fsw_sim::link::FswLink;
use fsw_sim::run::{self, Prepared, Row, RowSink, summary::Summary};
use nalgebra::{UnitQuaternion, Vector3};
use vip_fsw::commands::{Command, Reject, crc32_words};
use vip_fsw::{ActuatorCommand, CommandCounters, FaultAwareController, FaultKind, Mode, SafeCause, SensorFrame};
use vip_tests::workspace_root;

fn scenario(name: &str) -> Scenario {
    let mut s = load_scenario(&workspace_root().join("scenarios").join(name)).unwrap_or_else(|e| panic!("{e}"));
    s.controller = ControllerKind::FaultAware;
    s
}

/// What the link saw at one tick.
#[derive(Debug, Clone, Copy)]
struct Seen {
    tick: u64,
    mode: Mode,
    cause: Option<SafeCause>,
    confirmed_1: Option<FaultKind>,
    lost_axes: u8,
    table_id: u32,
    kp_x: f64,
    strut_1_cmd_n: f64,
}

/// The fault-aware controller hosted directly, its telemetry recorded every tick; strut
/// 1's load cell replaced over `[corrupt_from, corrupt_to)` ticks by what a fractured
/// strut's reads (its noise around zero).
struct Link {
    fsw: FaultAwareController<f64>,
    target: UnitQuaternion<f64>,
    corrupt: Option<(u64, u64)>,
    seen: Vec<Seen>,
    noise: u64,
}

impl Link {
    fn new(scn: &Scenario) -> Self {
        let p = fault_aware_params::<f64>(&scn.config, scn.fault_aware.dither_n).unwrap();
        Self { fsw: FaultAwareController::new(&p).unwrap(), target: UnitQuaternion::identity(), corrupt: None, seen: Vec::new(), noise: 1 }
    }

    fn at(&self, tick: u64) -> Seen {
        *self.seen.iter().find(|s| s.tick == tick).unwrap_or_else(|| panic!("tick {tick} not seen"))
    }
}

impl FswLink for Link {
    fn exchange(&mut self, f: &SensorFrame<f64>, target: &UnitQuaternion<f64>) -> anyhow::Result<ActuatorCommand<f64>> {
        if *target != self.target {
            self.target = *target;
            self.fsw.set_target(*target);
        }
        let mut frame = *f;
        if let Some((a, b)) = self.corrupt
            && (a..b).contains(&f.tick)
        {
            // Uniform noise of the reference load cell's 0.01 N sigma (half-width sqrt(3) sigma).
            self.noise = self.noise.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (self.noise >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            frame.strut_force_n[0] = 2.0 * 3f64.sqrt() * 0.01 * u;
        }
        let cmd = self.fsw.step(&frame);
        let t = self.fsw.telemetry();
        self.seen.push(Seen {
            tick: f.tick,
            mode: t.mode,
            cause: t.safe_cause,
            confirmed_1: t.confirmed[0],
            lost_axes: t.n_lost_axes,
            table_id: t.table_id,
            kp_x: self.fsw.baseline().gains().kp_nm.x,
            strut_1_cmd_n: cmd.strut_force_cmd_n[0],
        });
        Ok(cmd)
    }

    fn submit(&mut self, cmd: Command, now_tick: u64) -> anyhow::Result<Result<(), Reject>> {
        Ok(self.fsw.submit(cmd, now_tick))
    }

    fn command_counters(&self) -> Option<CommandCounters> {
        Some(self.fsw.telemetry().commands)
    }
}

fn run(scn: &Scenario, link: &mut Link, rows: Option<&mut Vec<Row>>) -> Summary {
    let prepared = Prepared::new(scn.clone()).unwrap();
    run::run_with(&prepared, rows.map(|r| r as &mut dyn RowSink), link, |_| {}).unwrap().summary
}

/// The bus rate of the row at `t`, rad/s.
fn rate_at(rows: &[Row], t: f64) -> Vector3<f64> {
    rows.iter().find(|r| (r.time_s - t).abs() < 1e-9).map(|r| Vector3::from(r.rate_rad_s)).unwrap_or_else(|| panic!("no row at {t} s"))
}

fn cmd(at_s: f64, command: ScenarioCommand) -> ScheduledCommand {
    ScheduledCommand { at_s, command }
}

fn modes(s: &Summary) -> Vec<&str> {
    s.mode_history.iter().map(|m| m.mode.as_str()).collect()
}

/// Safe mode by command at 10 s, the rate damped in it, an exit to Degraded refused (no
/// failure), the exit to Nominal accepted at 20 s. In safe mode the law is rate damping
/// alone, `T = -K_d w`: per axis `J w' = -K_d w`, time constant `J / K_d = 1 / (2 zeta
/// w_n)` = 1.4 s, so ten seconds divide the rate by more than 1000; the bound below asks
/// for a factor 20 (the noise floor of the gyro-fed law, about 1e-6 rad/s, on top).
#[test]
fn val_safe_mode_by_command_damps_the_rate_and_is_left_by_command() {
    let mut scn = scenario("nominal.toml");
    scn.duration_s = 30.0;
    scn.initial.rate_deg_s = [0.02, -0.02, 0.01];
    scn.commands = vec![
        cmd(10.0, ScenarioCommand::Safe),
        cmd(15.0, ScenarioCommand::ExitSafe { to_degraded: true }),
        cmd(20.0, ScenarioCommand::ExitSafe { to_degraded: false }),
    ];
    let mut link = Link::new(&scn);
    let mut rows = Vec::new();
    let s = run(&scn, &mut link, Some(&mut rows));
    println!("mode history {:?}, commands {:?}", s.mode_history, s.commands);
    assert_eq!(modes(&s), ["standby", "nominal", "safe", "nominal"]);
    let at = |t: f64| s.mode_history.iter().find(|m| (m.t_s - t).abs() < 1e-9).map(|m| m.mode.clone());
    assert_eq!(at(10.0).as_deref(), Some("safe"));
    assert_eq!(at(20.0).as_deref(), Some("nominal"));
    assert_eq!(link.at(10_000).cause, Some(SafeCause::Commanded));
    let c = s.commands.clone().unwrap();
    assert_eq!((c.accepted, c.rejected, c.executed), (3, 1, 2));
    assert_eq!(c.last_reject.as_deref(), Some("bad-mode"));
    assert_eq!(c.last_rejected_command.as_deref(), Some("exit-safe"));
    let (w10, w19) = (rate_at(&rows, 10.0).norm(), rate_at(&rows, 19.9).norm());
    println!("bus rate at 10 s {w10:.3e} rad/s, at 19.9 s {w19:.3e} rad/s");
    assert!(w10 > 1e-5, "the bus still turned when safe mode began: {w10}");
    assert!(w19 < w10 / 20.0 + 1e-6, "safe mode damped the rate: {w10} -> {w19}");
    assert!(s.figures.stable && s.faults.false_alarms.is_empty(), "{}", s.verdict);
}

/// A parameter table with a wrong CRC is refused with its reason and changes nothing; a
/// good one (id 2, `kp` halved) committed at tick 6000 is active from tick 6001 on (the
/// next tick boundary), not at 6000.
#[test]
fn val_table_load_bad_crc_refused_good_one_at_the_next_tick() {
    let mut scn = scenario("nominal.toml");
    scn.duration_s = 8.0;
    let p = fault_aware_params::<f64>(&scn.config, scn.fault_aware.dither_n).unwrap();
    let kp = p.boot_table().kp_nm;
    let half = [0.5 * kp.x, 0.5 * kp.y, 0.5 * kp.z];
    let good = TableValues { id: 2, kp_nm: Some(half), ..TableValues::default() };
    let (words, crc) = fsw_sim::run::commands::table_words(&scn, &good).unwrap();
    assert_eq!(crc, crc32_words(&words));
    let bad = TableValues { id: 3, crc: Some(crc ^ 0x8000_0000), ..good };
    scn.commands = vec![cmd(5.0, ScenarioCommand::TableLoad(bad)), cmd(6.0, ScenarioCommand::TableLoad(good))];
    let mut link = Link::new(&scn);
    let s = run(&scn, &mut link, None);
    println!("commands {:?}", s.commands);
    // The bad load: begin and writes run, the commit is refused; the boot table stays.
    assert_eq!((link.at(5000).table_id, link.at(5999).table_id), (0, 0));
    assert_eq!(link.at(5999).kp_x, kp.x);
    // The good one: committed at 6000, active at 6001.
    assert_eq!((link.at(6000).table_id, link.at(6000).kp_x), (0, kp.x));
    assert_eq!(link.at(6001).table_id, 2);
    assert!((link.at(6001).kp_x - half[0]).abs() <= 1e-6 * half[0], "kp from the f32 table: {}", link.at(6001).kp_x);
    assert_eq!(link.fsw.telemetry().table_crc, crc);
    let c = s.commands.clone().unwrap();
    // 2 loads x (begin, 4 writes, commit): 12 accepted, 11 executed, the bad commit refused.
    assert_eq!((c.accepted, c.rejected, c.executed), (12, 1, 11));
    assert_eq!(c.last_reject.as_deref(), Some("table-crc"));
    assert_eq!(modes(&s), ["standby", "nominal"]);
}

/// Commands on their own: refusals with their reason (unknown opcode, a strut the
/// platform lacks, a tag in the past, a full queue), a time tag run at its tick and not
/// before, and the counters.
#[test]
fn val_commands_accept_refuse_and_run_at_their_tick() {
    let scn = scenario("nominal.toml");
    let mut link = Link::new(&scn);
    let f = &mut link.fsw;
    assert_eq!(f.submit(Command { opcode: 99, ..Command::default() }, 0), Err(Reject::UnknownOpcode));
    assert_eq!(f.submit(Command::fdi_reset(7), 0), Err(Reject::BadStrut));
    assert_eq!(f.submit(Command::dither(false).at(3), 10), Err(Reject::Expired));
    assert_eq!(f.submit(Command::dither(false).at(50), 0), Ok(()));
    let c = f.telemetry().commands;
    assert_eq!((c.accepted, c.rejected, c.executed, c.last_reject), (1, 3, 0, Reject::Expired.code()));
    let frame = |k: u64| SensorFrame::<f64> { tick: k, n_struts: 6, struts_fresh: true, ..SensorFrame::default() };
    let mut dither_at = Vec::new();
    for k in 0..60 {
        let cmd = f.step(&frame(k));
        dither_at.push(cmd.strut_force_cmd_n[0] != 0.0);
        assert_eq!(f.telemetry().commands.executed, u32::from(k >= 50), "tick {k}");
    }
    assert!(dither_at[..50].iter().all(|x| *x) && dither_at[50..].iter().all(|x| !*x), "the dither stopped at tick 50: {dither_at:?}");
    // A full queue.
    for k in 0..vip_fsw::consts::COMMAND_QUEUE_CAPACITY as u64 {
        f.submit(Command::dither(true).at(1000 + k), 60).unwrap();
    }
    assert_eq!(f.submit(Command::dither(true), 60), Err(Reject::QueueFull));
    assert_eq!(f.commands_queued(), vip_fsw::consts::COMMAND_QUEUE_CAPACITY);
}

/// The false latch and its reset: strut 1's load cell reads what a fracture's reads for
/// half a second from 10 s; the monitor confirms a fracture (Degraded, the lost axis, the
/// strut's dither off). An FDI reset at 20 s clears it: the failure set and the lost
/// axis are empty again, the mode Nominal, the dither back on strut 1, and the run ends
/// as the nominal one does: pointing over the last 20 % (48 to 60 s) within 10 % of the
/// run without the fault (same seed). The degraded law let the error about the lost
/// axis stand for 10 s; the healthy law takes it out with its 0.08 Hz, 0.7 damping
/// (envelope `exp(-zeta w_n t)`, 5e-5 of it left after the 28 s to the window).
#[test]
fn val_fdi_reset_clears_a_false_latch() {
    let mut scn = scenario("nominal.toml");
    scn.duration_s = 60.0;
    let nominal = run(&scn, &mut Link::new(&scn), None);
    scn.commands = vec![cmd(20.0, ScenarioCommand::FdiReset { strut: 1 })];
    let mut link = Link::new(&scn);
    link.corrupt = Some((10_000, 10_500));
    let s = run(&scn, &mut link, None);
    println!(
        "mode history {:?}; pointing {:.5} deg (nominal {:.5})",
        s.mode_history, s.figures.pointing_error_rms_deg, nominal.figures.pointing_error_rms_deg
    );
    let before = link.at(19_999);
    assert_eq!((before.mode, before.confirmed_1, before.lost_axes), (Mode::Degraded, Some(FaultKind::Fractured), 1));
    assert_eq!(before.strut_1_cmd_n, 0.0, "no dither on a strut taken for failed");
    let after = link.at(20_000);
    assert_eq!((after.mode, after.confirmed_1, after.lost_axes), (Mode::Nominal, None, 0));
    assert!(link.seen.iter().filter(|x| x.tick >= 20_000).all(|x| x.confirmed_1.is_none() && x.mode == Mode::Nominal));
    assert!(link.at(20_001).strut_1_cmd_n != 0.0, "the dither is back on strut 1");
    assert_eq!(modes(&s), ["standby", "nominal", "degraded", "nominal"]);
    let p = s.figures.pointing_error_rms_deg;
    let p0 = nominal.figures.pointing_error_rms_deg;
    assert!((p - p0).abs() <= 0.1 * p0, "pointing after the reset {p} deg against nominal {p0} deg");
    assert_eq!(s.commands.map(|c| (c.accepted, c.executed)), Some((1, 1)));
}

/// FDI inconclusive: with the suspect limit loaded down to 1 tick (a table at 1 s), a
/// real fracture at 10 s, whose detection keeps the strut suspect for the isolation's
/// samples (more than one tick), takes the controller to safe mode for that cause.
#[test]
fn val_a_strut_suspect_beyond_the_bound_enters_safe_mode() {
    let mut scn = scenario("fractured-strut-1.toml");
    scn.duration_s = 12.0;
    scn.failures[0].at_s = 10.0;
    let table = TableValues { id: 5, suspect_limit_ticks: Some(1), ..TableValues::default() };
    scn.commands = vec![cmd(1.0, ScenarioCommand::TableLoad(table))];
    let mut link = Link::new(&scn);
    let s = run(&scn, &mut link, None);
    println!("mode history {:?}", s.mode_history);
    assert_eq!(link.fsw.telemetry().table_id, 5);
    assert_eq!(link.fsw.telemetry().safe_cause, Some(SafeCause::FdiInconclusive));
    assert_eq!(modes(&s), ["standby", "nominal", "safe"]);
    let t_safe = s.mode_history[2].t_s;
    assert!((10.0..10.05).contains(&t_safe), "safe mode within the detection: {t_safe} s");
}

/// Estimator stale: the bus gyro drops out for 7 s from 10 s; the estimate is lost 40 ms
/// after the last sample (Standby), and 5 s later (the stale bound) the controller is
/// in safe mode; the gyro back, it stays there (exit only by command).
#[test]
fn val_a_stale_estimate_enters_safe_mode() {
    let text = std::fs::read_to_string(workspace_root().join("scenarios/nominal.toml")).unwrap()
        + "\n[[sensor_faults]]\nsensor = \"bus-gyro\"\nkind = \"dropout\"\nat = 10.0\nduration_s = 7.0\n";
    let text = text.replace("controller = \"baseline\"", "controller = \"fault-aware\"").replace("duration = 120.0", "duration = 25.0");
    let path = std::env::temp_dir().join(format!("vip-fsw-services-{}-stale.toml", std::process::id()));
    let text = text.replace("config = \"../config/", &format!("config = \"{}/config/", workspace_root().display()));
    std::fs::write(&path, text).unwrap();
    let scn = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut link = Link::new(&scn);
    let s = run(&scn, &mut link, None);
    println!("mode history {:?}", s.mode_history);
    assert_eq!(modes(&s), ["standby", "nominal", "standby", "safe"]);
    let t_safe = s.mode_history[3].t_s;
    assert!((15.0..15.2).contains(&t_safe), "safe 5 s after the estimate was lost: {t_safe} s");
    assert_eq!(link.fsw.telemetry().safe_cause, Some(SafeCause::EstimatorStale));
    assert_eq!(link.fsw.mode(), Mode::Safe);
}

/// CMG capability: two gimbals stuck at 5 s leave two CMGs; once the monitor has
/// isolated both, the controller is in safe mode for that cause.
#[test]
fn val_two_cmgs_lost_enter_safe_mode() {
    let mut scn = scenario("nominal-slew.toml");
    scn.duration_s = 40.0;
    use vip_model::cmg_failure::{CmgFailure, CmgFailureKind};
    scn.cmg_failures = vec![
        CmgFailure { cmg: 0, kind: CmgFailureKind::GimbalStuck, at_s: 5.0 },
        CmgFailure { cmg: 1, kind: CmgFailureKind::GimbalStuck, at_s: 5.0 },
    ];
    let mut link = Link::new(&scn);
    let s = run(&scn, &mut link, None);
    println!("mode history {:?}, CMG findings {:?}", s.mode_history, link.fsw.cmg_fdi().findings());
    assert_eq!(link.fsw.cmg_fdi().findings().iter().filter(|f| f.is_some()).count(), 2);
    assert_eq!(link.fsw.telemetry().safe_cause, Some(SafeCause::CmgCapability));
    assert_eq!(modes(&s), ["standby", "nominal", "safe"]);
}

/// The slew-time fracture (`fractured-strut-1-slew-fault-aware.toml`: strut 1 at 5 s,
/// in the initial transient; a 5.2 deg slew at 20 s): the lost axis drifts with the
/// momentum the bus had along it, past the 1 deg bound, and the controller enters safe
/// mode for that cause and stays there: no end-stop contact after the detection, the
/// mechanism held, and the bus rate about the controllable axes damped (the rate about
/// the lost axis cannot be: no torque reaches it).
#[test]
fn val_the_slew_time_fracture_ends_in_safe_mode() {
    let scn = scenario("fractured-strut-1-slew-fault-aware.toml");
    let mut link = Link::new(&scn);
    let mut rows = Vec::new();
    let s = run(&scn, &mut link, Some(&mut rows));
    println!("mode history {:?}; contacts {:?}", s.mode_history, s.faults.end_stop_contacts);
    assert_eq!(modes(&s), ["standby", "nominal", "degraded", "safe"]);
    assert_eq!(link.fsw.telemetry().safe_cause, Some(SafeCause::LostAxisDrift));
    assert_eq!(s.faults.end_stop_contacts.after_detection, 0);
    let u = link.fsw.telemetry().lost_axes[0];
    let w_end = Vector3::from(rows.last().unwrap().rate_rad_s);
    let along = u * u.dot(&w_end);
    let across = (w_end - along).norm();
    println!("end: bus rate about the lost axis {:.3e} rad/s, about the others {across:.3e} rad/s", along.norm());
    assert!(across < 1e-5, "controllable axes damped: {across} rad/s");
    assert!(link.fsw.telemetry().mechanisms_held >= 1);
}
