//! Regression tests of the run report and the run comparison (`fsw_sim::output::report`,
//! `fsw_sim::output::compare`), on synthetic run directories written here (a decaying
//! sinusoid, 6 struts, and a typed summary).

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use fsw_sim::output::compare::{self, COMPARE_FIGURES};
use fsw_sim::output::figures::Overlay;
use fsw_sim::output::report::{self, REPORT_FIGURES};
use fsw_sim::output::timeseries::{Timeseries, columns};
use fsw_sim::run::fault_metrics::{Contacts, FaultFigures};
use fsw_sim::run::metrics::Figures;
use fsw_sim::run::summary::{FailureRecord, Summary};

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// A fresh, unique directory under the system temp dir (removed by `Drop` unless a test failed).
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!("vip-report-{}-{nanos}-{tag}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        // VIP_REPORT_KEEP=1 keeps the outputs for a look at the figures.
        if std::env::var_os("VIP_REPORT_KEEP").is_some() {
            eprintln!("kept {}", self.0.display());
        } else if !std::thread::panicking() {
            let _ = fs::remove_dir_all(&self.0);
        }
    }
}

/// The header of `timeseries.csv` with `struts` struts.
fn header(struts: usize) -> Vec<String> {
    columns(struts).iter().map(|c| c.name()).collect()
}

/// A decaying-sinusoid run: `rows` samples at 100 Hz; `decay` sets the envelope time constant.
fn timeseries_csv(rows: usize, decay_s: f64, fractured: Option<usize>) -> String {
    let names = header(6);
    let mut csv = names.join(",");
    csv.push('\n');
    for k in 0..rows {
        let t = k as f64 * 0.01;
        let env = (-t / decay_s).exp();
        let w = 2.0 * std::f64::consts::PI * 0.2;
        let mut row = vec![t];
        // attitude error (deg) and its rate (rad/s)
        row.extend([5.0 * env * (w * t).cos(), -3.0 * env * (w * t + 0.7).cos(), 1.0 * env * (w * t + 1.4).cos()]);
        row.extend([-5.0f64.to_radians() * env * w * (w * t).sin(), 3.0f64.to_radians() * env * w * (w * t + 0.7).sin(), 0.01 * env]);
        // upper platform pose
        row.extend([1e-6 * (t * 3.0).sin(), 2e-6, 0.0, 1e-5 * env, 0.0, -1e-5 * env]);
        for i in 1..=6 {
            let phase = i as f64;
            let force =
                if fractured == Some(i) && t > 10.0 { 0.0 } else { 2.0 * env * (w * t + phase).sin() + 0.1 * (628.0 * t + phase).sin() };
            row.extend([0.35 + 1e-6 * force, force]);
        }
        for j in 1..=4 {
            row.extend([0.1 * j as f64 * env, -0.01 * env]);
        }
        let tq = [0.2 * env * (w * t).sin() + 1e-3, 0.1 * env, 0.05 * (628.0 * t).sin()];
        row.extend(tq);
        row.extend([0.0, 0.0, 0.0]);
        let band = if t < 0.5 { f64::NAN } else { 0.035 + 0.01 * env };
        row.extend([band, 1e-5 * env + 1e-7]);
        assert_eq!(row.len(), names.len());
        let _ = writeln!(csv, "{}", row.iter().map(|v| format!("{v}")).collect::<Vec<_>>().join(","));
    }
    csv
}

/// A summary of a stable run of `scenario` with its pointing error RMS `rms` (deg).
fn summary(scenario: &str, fractured: Option<u8>, rms: f64) -> Summary {
    Summary {
        scenario: scenario.to_string(),
        config: "config/vip-reference.toml".to_string(),
        n_struts: 6,
        strut_model: "linear-spring-damper".to_string(),
        controller: "pd-steering".to_string(),
        seed: 42,
        failures: fractured
            .map(|strut| FailureRecord { strut, kind: "fractured".to_string(), at: 10.0, fraction: None, ramp_s: None })
            .into_iter()
            .collect(),
        sensor_faults: Vec::new(),
        cmg_failures: Vec::new(),
        figures: Figures {
            stable: true,
            settling_time_s: Some(31.25),
            pointing_error_rms_deg: rms,
            pointing_error_max_deg: 5.0,
            rate_jitter_rms_rad_s: 1.234e-5,
            rotor_band_torque_rms_nm: 0.0351,
            max_bus_disturbance_torque_nm: 0.2513,
            final_attitude_error_deg: 0.001,
            max_platform_rotation_deg: 0.02,
        },
        sim_time_s: 60.0,
        wall_time_s: 1.5,
        speed_x_real_time: 40.0,
        complete: true,
        error: None,
        verdict: "Settles in 31 s with the struts as given.".to_string(),
        faults: FaultFigures {
            detections: Vec::new(),
            false_alarms: Vec::new(),
            end_stop_contacts: Contacts { count: 2, total_time_s: 0.25, after_detection: 0 },
            lost_axes: Vec::new(),
            sensor_detections: Vec::new(),
            cmg_detections: Vec::new(),
            unit_false_alarms: Vec::new(),
            controllable_pointing_error_rms_deg: rms,
            controllable_pointing_error_max_deg: 5.0,
            lost_axis_error_max_deg: 0.0,
            lost_axis_error_end_deg: 0.0,
        },
        realtime: None,
        target: None,
        environment: None,
        contacts: None,
        mode_history: Vec::new(),
        commands: None,
        events_reported: 0,
        events_lost: 0,
    }
}

fn make_run(parent: &Path, name: &str, scenario: &str, fractured: Option<u8>, rms: f64) -> PathBuf {
    let dir = parent.join(name);
    fs::create_dir_all(&dir).unwrap();
    let csv = timeseries_csv(6000, if fractured.is_some() { 25.0 } else { 8.0 }, fractured.map(usize::from));
    fs::write(dir.join("timeseries.csv"), csv).unwrap();
    summary(scenario, fractured, rms).write(&dir).unwrap();
    dir
}

fn check_png(path: &Path) {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(bytes.starts_with(&PNG_SIGNATURE), "{} is not a PNG", path.display());
    assert!(bytes.len() > 10_000, "{} is only {} bytes", path.display(), bytes.len());
}

fn check_svg(path: &Path, title: &str) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.contains("<svg"), "{} is not an SVG", path.display());
    // SVG text is XML-escaped.
    let escaped = title.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    assert!(text.contains(&escaped), "{} lacks its title {title:?}", path.display());
}

#[test]
fn report_of_one_run() {
    let tmp = TempDir::new("one");
    let dir = make_run(&tmp.0, "run", "nominal-slew", None, 0.0123);
    report::write_report(&dir).unwrap();

    let titles = [
        "Attitude error: nominal-slew",
        "Bus body rate: nominal-slew",
        "Disturbance torque on the bus: nominal-slew",
        "Strut forces: nominal-slew",
    ];
    for (stem, title) in REPORT_FIGURES.iter().zip(titles) {
        check_png(&dir.join(format!("{stem}.png")));
        check_svg(&dir.join(format!("{stem}.svg")), title);
    }
    let md = fs::read_to_string(dir.join("report.md")).unwrap();
    for stem in REPORT_FIGURES {
        assert!(
            md.contains(&format!("]({stem}.png)")) && md.contains("![") && md.contains(&format!("({stem}.svg)")),
            "report.md lacks {stem}:\n{md}"
        );
    }
    for needle in [
        "nominal-slew",
        "Settles in 31 s with the struts as given.",
        "linear-spring-damper",
        "pd-steering",
        "| 42 |",
        "| settling time | 31.25 | s |",
        "| pointing error RMS | 0.0123 | deg |",
        "| pointing error max | 5 | deg |",
        "| rate jitter RMS (> 1 Hz) | 1.234e-5 | rad/s |",
        "| rotor-band torque RMS (80-120 Hz) | 0.0351 | N·m |",
        "| max bus disturbance torque | 0.2513 | N·m |",
        "| stable | yes |",
        "| controllable-axes pointing error RMS | 0.0123 | deg |",
        "| end-stop contacts | 2 |  |",
        "| time in end-stop contact | 0.25 | s |",
        "| complete | yes |  |",
        "| configuration | config/vip-reference.toml |  |",
        "End-stop contacts: 2 (0.25 s in contact; 0 after the last detection).",
        "6000 rows, 6 struts",
        "None (nominal struts).",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
}

#[test]
fn comparison_of_two_runs() {
    let tmp = TempDir::new("two");
    let a = make_run(&tmp.0, "a", "nominal-slew", None, 0.0123);
    let b = make_run(&tmp.0, "b", "strut3-fractured", Some(3), 0.0456);
    let out = tmp.0.join("cmp");
    let dirs = [a, b];
    compare::compare(&dirs, &out).unwrap();

    for (stem, overlay) in COMPARE_FIGURES.iter().zip(Overlay::ALL) {
        check_png(&out.join(format!("{stem}.png")));
        let svg = out.join(format!("{stem}.svg"));
        check_svg(&svg, overlay.title());
        let text = fs::read_to_string(&svg).unwrap();
        assert!(text.contains("nominal-slew") && text.contains("strut3-fractured"), "{} lacks a legend entry", svg.display());
    }
    let table = compare::compare_table(&dirs).unwrap();
    assert!(table.starts_with("| | nominal-slew | strut3-fractured |"), "{table}");
    for needle in [
        "| pointing error RMS [deg] | 0.0123 | 0.0456 |",
        "| failures | none | strut 3 fractured at 10 s |",
        "| seed | 42 | 42 |",
        "| wall-clock speed [x real time] | 40 | 40 |",
    ] {
        assert!(table.contains(needle), "table lacks {needle:?}:\n{table}");
    }
    let md = fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains(&table), "compare.md lacks the table:\n{md}");
    for stem in COMPARE_FIGURES {
        assert!(md.contains(&format!("]({stem}.png)")), "compare.md lacks {stem}:\n{md}");
    }
    assert!(md.contains("Settles in 31 s"), "{md}");
}

#[test]
fn malformed_csv_names_file_line_and_column() {
    let tmp = TempDir::new("bad");
    let dir = make_run(&tmp.0, "run", "bad", None, 0.1);
    let csv_path = dir.join("timeseries.csv");
    let good = fs::read_to_string(&csv_path).unwrap();
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();

    // Line 7 (the header is line 1) loses its last two values.
    let mut short = lines.clone();
    let cut: Vec<&str> = short[6].split(',').collect();
    short[6] = cut[..cut.len() - 2].join(",");
    fs::write(&csv_path, short.join("\n")).unwrap();
    let err = format!("{:#}", report::write_report(&dir).unwrap_err());
    assert!(err.contains("timeseries.csv") && err.contains("line 7"), "{err}");
    assert!(err.contains("rotor_band_torque_rms_nm"), "the first missing column is named: {err}");

    // Line 12 has a value that is not a number in the `rate_y_rad_s` column (column 6).
    let mut fields: Vec<String> = lines[11].split(',').map(str::to_string).collect();
    fields[5] = "1.0.0".into();
    lines[11] = fields.join(",");
    fs::write(&csv_path, lines.join("\n")).unwrap();
    let err = format!("{:#}", report::write_report(&dir).unwrap_err());
    assert!(err.contains("line 12, column 6 `rate_y_rad_s`") && err.contains("1.0.0"), "{err}");
    let err = format!("{:#}", Timeseries::read_csv(&csv_path).unwrap_err());
    assert!(err.contains("timeseries.csv: line 12"), "{err}");
}

#[test]
fn missing_files_are_named() {
    let tmp = TempDir::new("missing");
    let dir = make_run(&tmp.0, "run", "x", None, 0.1);
    fs::remove_file(dir.join("summary.json")).unwrap();
    let err = format!("{:#}", report::write_report(&dir).unwrap_err());
    assert!(err.contains("summary.json") && err.contains(&dir.display().to_string()), "{err}");
    let ok = make_run(&tmp.0, "ok", "y", None, 0.1);
    let nowhere = tmp.0.join("nowhere");
    let err = format!("{:#}", compare::compare_table(&[ok, nowhere.clone()]).unwrap_err());
    assert!(err.contains(&nowhere.display().to_string()), "{err}");
    assert!(compare::compare(&[], &tmp.0.join("out")).is_err());
    // A summary.json that is not one of this program's is named, not guessed at.
    fs::write(dir.join("summary.json"), r#"{"scenario": "x", "failures": []}"#).unwrap();
    let err = format!("{:#}", report::write_report(&dir).unwrap_err());
    assert!(err.contains("summary.json") && err.contains("missing field"), "{err}");
}

#[test]
fn degenerate_runs_still_get_a_report() {
    let tmp = TempDir::new("flat");
    let dir = tmp.0.join("run");
    fs::create_dir_all(&dir).unwrap();
    let names = header(8);
    // Constant attitude error and rates, zero torque, rotor band all NaN, 8 struts.
    let mut csv = format!("{}\n", names.join(","));
    for k in 0..50 {
        let row: Vec<String> = names
            .iter()
            .map(|n| match n.as_str() {
                "time_s" => format!("{}", f64::from(k) * 0.1),
                "rotor_band_torque_rms_nm" => "NaN".into(),
                n if n.starts_with("att_err") => "0.5".into(),
                n if n.ends_with("_force_n") && n.starts_with("strut") => "12".into(),
                _ => "0".into(),
            })
            .collect();
        let _ = writeln!(csv, "{}", row.join(","));
    }
    fs::write(dir.join("timeseries.csv"), &csv).unwrap();
    // Not stable, never settled, the pointing error not finite (written as null, read as NaN).
    let mut s = summary("flat", None, f64::NAN);
    s.figures.stable = false;
    s.figures.settling_time_s = None;
    s.n_struts = 8;
    s.write(&dir).unwrap();
    report::write_report(&dir).unwrap();
    let md = fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("| settling time | not settled | s |") && md.contains("| stable | no |"), "{md}");
    assert!(md.contains("| pointing error RMS | NaN | deg |"), "{md}");
    assert!(md.contains("not drawn") && !md.contains("](disturbance.png)"), "{md}");
    assert!(md.contains("50 rows, 8 struts"), "{md}");
    for stem in ["attitude", "rate", "struts"] {
        check_png(&dir.join(format!("{stem}.png")));
    }
    let svg = fs::read_to_string(dir.join("struts.svg")).unwrap();
    assert!(svg.contains("strut 8"), "all 8 struts in the legend");

    // A header and no rows is an error naming the file.
    fs::write(dir.join("timeseries.csv"), format!("{}\n", names.join(","))).unwrap();
    let err = format!("{:#}", report::write_report(&dir).unwrap_err());
    assert!(err.contains("timeseries.csv") && err.contains("no data rows"), "{err}");
}
