//! The scenario reader (`fsw_sim::input::scenario`) and the check of the step against
//! the dynamics before a run (`fsw_sim::run::prepare`): every shipped scenario loads,
//! and every kind of bad scenario is refused, on the path `fsw-sim run` takes
//! (`prepare::load`), with a message naming the file, the key, the value and the reason. Each bad file is `scenarios/nominal.toml` with one
//! textual change, written to its own temporary directory next to a copy of the
//! reference configuration; its `config` key points to the workspace's configuration
//! by absolute path (unless the test is about `config`).

use std::path::{Path, PathBuf};

use fsw_sim::analysis::step_limits::{StepLimit, StepLimits};
use fsw_sim::input::scenario::{ControllerKind, ScenarioError, load_scenario, parse_scenario};
use fsw_sim::run::prepare;
use vip_model::{FailureKind, StrutModel};
use vip_tests::workspace_root;

const NOMINAL_CONFIG_LINE: &str = "config = \"../config/vip-reference.toml\"\n";

fn scenario_path(name: &str) -> PathBuf {
    workspace_root().join("scenarios").join(name)
}

fn reference_config() -> PathBuf {
    workspace_root().join("config").join("vip-reference.toml")
}

/// `scenarios/nominal.toml` as shipped.
fn nominal_text() -> String {
    let path = scenario_path("nominal.toml");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `text` with the one occurrence of `from` replaced by `to` (fails if `from` does
/// not occur exactly once, so that no test silently checks the nominal file).
fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}` must occur exactly once in the text");
    text.replacen(from, to, 1)
}

/// The nominal scenario with its `config` key pointing to the workspace's
/// reference configuration by absolute path.
fn nominal() -> String {
    let abs = reference_config();
    replace_once(&nominal_text(), NOMINAL_CONFIG_LINE, &format!("config = '{}'\n", abs.display()))
}

/// A fresh temporary directory for test `name`, holding a copy of the reference
/// configuration (`vip-reference.toml`).
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vip-scenario-rejections-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let copy = dir.join("vip-reference.toml");
    std::fs::copy(reference_config(), &copy).unwrap_or_else(|e| panic!("{}: {e}", copy.display()));
    dir
}

/// Writes `text` as `<name>.toml` in the test's own temporary directory.
fn write_scenario(name: &str, text: &str) -> PathBuf {
    let path = temp_dir(name).join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    path
}

/// The error of a scenario text that must be refused (read from a file and prepared
/// for a run).
fn rejected(name: &str, text: &str) -> (PathBuf, ScenarioError) {
    let path = write_scenario(name, text);
    match prepare::load(&path) {
        Ok(_) => panic!("the scenario was accepted:\n{text}"),
        Err(e) => (path, e),
    }
}

/// The message of a text that must be refused; checks it names the file and
/// contains every one of `parts`.
fn message(name: &str, text: &str, parts: &[&str]) -> String {
    let (path, e) = rejected(name, text);
    let m = e.to_string();
    println!("{m}\n");
    assert!(m.contains(&path.display().to_string()), "the message does not name the file:\n{m}");
    for p in parts {
        assert!(m.contains(p), "the message lacks `{p}`:\n{m}");
    }
    m
}

/// The nominal scenario with failures appended.
fn with_failures(failures: &[(&str, &str, &str)]) -> String {
    let mut text = nominal();
    for (strut, kind, at) in failures {
        text.push_str(&format!("\n[[failures]]\nstrut = {strut}\nkind = {kind}\nat = {at}\n"));
    }
    text
}

// ---------------------------------------------------------------------------
// What is accepted
// ---------------------------------------------------------------------------

#[test]
fn every_shipped_scenario_loads() {
    let names = ["nominal", "fractured-strut-1", "stuck-strut-1", "slew", "octostrut-fractured-strut-1", "rigid-mount"];
    for name in names {
        let path = scenario_path(&format!("{name}.toml"));
        let s = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.name, name);
        assert_eq!(s.path, path);
        assert_eq!(s.step_s, 0.0005, "{name}");
        assert_eq!(s.strut_model, StrutModel::Massless, "{name}");
        assert_eq!(s.controller, ControllerKind::Baseline, "{name}");
        assert_eq!(s.seed, 1, "{name}");
        assert_eq!(s.output_rate_hz, 100.0, "{name}");
        assert!(s.disturbances.imbalance && s.disturbances.sensor_noise, "{name}");
        assert_eq!(s.initial.rate_deg_s, [0.0; 3], "{name}");
        assert_eq!(s.steps_per_fsw_tick(), 2, "{name}");
        assert_eq!(s.steps_per_output(), 20, "{name}");
        assert!(s.config_path.ends_with(if name.starts_with("octostrut") { "vip-octostrut.toml" } else { "vip-reference.toml" }));
    }

    let nominal = load_scenario(&scenario_path("nominal.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(nominal.duration_s, 120.0);
    assert_eq!(nominal.n_steps(), 240_000);
    assert_eq!(nominal.initial.attitude_error_deg, [0.5; 3]);
    assert!(nominal.failures.is_empty() && nominal.slew.is_none());
    assert_eq!(nominal.config.n_struts(), 6);

    for (name, kind) in [("fractured-strut-1", FailureKind::Fractured), ("stuck-strut-1", FailureKind::Stuck)] {
        let s = load_scenario(&scenario_path(&format!("{name}.toml"))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.failures.len(), 1);
        assert_eq!((s.failures[0].strut, s.failures[0].kind, s.failures[0].at_s), (1, kind, 20.0));
        assert_eq!(s.duration_s, 120.0);
        assert_eq!(s.failure_schedule().iter().count(), 1);
    }

    let slew = load_scenario(&scenario_path("slew.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(slew.duration_s, 60.0);
    assert_eq!(slew.initial.attitude_error_deg, [0.0; 3]);
    let sl = slew.slew.unwrap_or_else(|| panic!("slew.toml has a slew"));
    assert_eq!((sl.target_deg, sl.at_s), ([0.0, 0.0, 2.0], 5.0));
    assert!(slew.failures.is_empty());

    let octo = load_scenario(&scenario_path("octostrut-fractured-strut-1.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(octo.config.n_struts(), 8);
    assert_eq!((octo.failures[0].strut, octo.failures[0].kind, octo.failures[0].at_s), (1, FailureKind::Fractured, 20.0));

    let rigid = load_scenario(&scenario_path("rigid-mount.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(rigid.duration_s, 60.0);
    assert_eq!(rigid.failures.len(), 6);
    for (i, f) in rigid.failures.iter().enumerate() {
        assert_eq!((usize::from(f.strut), f.kind, f.at_s), (i + 1, FailureKind::Stuck, 0.0));
    }
}

/// Every file in `scenarios/` loads on the path `fsw-sim run` takes (`prepare::load`:
/// the reader, the step limits, the mechanisms) and runs its first 2 s; the issue 11
/// scenarios say what they should.
#[test]
fn every_shipped_scenario_loads_and_runs() {
    let mut names: Vec<_> = std::fs::read_dir(workspace_root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 20, "{names:?}");
    for path in &names {
        let prepared = prepare::load(path).unwrap_or_else(|e| panic!("{e}"));
        let mut scn = prepared.into_scenario();
        scn.duration_s = 2.0;
        let s = fsw_sim::run::run(&fsw_sim::run::Prepared::new(scn).unwrap(), None, |_| {}).unwrap().summary;
        assert!(s.complete && s.figures.pointing_error_rms_deg.is_finite(), "{}: {:?}", path.display(), s.error);
    }
    let kind = |name: &str| load_scenario(&scenario_path(name)).unwrap_or_else(|e| panic!("{e}")).failures;
    assert_eq!(kind("fractured-eq2-hold.toml")[0].kind, FailureKind::Fractured);
    assert_eq!(kind("fractured-captive-hold.toml")[0].kind, FailureKind::FracturedCaptive);
    assert_eq!(kind("fractured-captive-strut-1.toml")[0].kind, FailureKind::FracturedCaptive);
    let d = kind("stiffness-loss-strut-1.toml")[0];
    assert_eq!((d.strut, d.kind, d.at_s, d.fraction, d.ramp_s), (1, FailureKind::StiffnessLoss, 20.0, Some(0.5), Some(10.0)));
}

#[test]
fn config_is_resolved_against_the_scenario_file() {
    // The nominal text with its relative `config` pointing to the copy next to it.
    let text = replace_once(&nominal_text(), NOMINAL_CONFIG_LINE, "config = \"vip-reference.toml\"\n");
    let path = write_scenario("relative_config", &text);
    let s = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.config_path, path.parent().unwrap_or_else(|| Path::new("")).join("vip-reference.toml"));
    assert_eq!(s.name, "relative_config");

    // parse_scenario resolves against the path it is given, without reading it.
    let s = parse_scenario(&nominal_text(), &scenario_path("nominal.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.config_path.starts_with(workspace_root().join("scenarios")));
    assert_eq!(s.config.n_struts(), 6);
}

#[test]
fn optional_keys_and_the_two_piece_model() {
    // No output_rate: 100 Hz.
    let text = replace_once(&nominal(), "output_rate = 100.0\n", "");
    let s = load_scenario(&write_scenario("default_output_rate", &text)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.output_rate_hz, 100.0);

    // The two-piece model at the reference step.
    let text = replace_once(&nominal(), "strut_model = \"massless\"", "strut_model = \"two-piece\"");
    let s = load_scenario(&write_scenario("two_piece", &text)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.strut_model, StrutModel::TwoPiece);

    // A failure exactly at the end of the run is within it.
    let text = with_failures(&[("2", "\"stuck\"", "120.0")]);
    let s = load_scenario(&write_scenario("failure_at_end", &text)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.failures.len(), 1);
}

#[test]
fn step_limits_of_the_reference() {
    let cfg = vip_tests::reference();
    let limits = StepLimits::of(&cfg, StrutModel::Massless).unwrap_or_else(|e| panic!("{e}"));
    let (binding, h_max) = limits.max_step();
    assert_eq!(binding, StepLimit::EndStop);
    assert!((h_max - 0.0005).abs() < 1e-12, "{h_max}");
    let steps = limits.steps();
    assert!((steps[2].1 - 0.002).abs() < 1e-12);
    assert!((steps[3].1 - 1.0 / (10.0 * 6010.0 / 60.0)).abs() < 1e-12);
    assert!(steps[0].1 > 0.0005, "flexible modes: {}", steps[0].1);
}

// ---------------------------------------------------------------------------
// Schema: syntax, unknown, missing, wrongly typed keys
// ---------------------------------------------------------------------------

#[test]
fn not_toml() {
    let text = replace_once(&nominal(), "duration = 120.0\n", "duration = 120.0 s\n");
    let (_, e) = rejected("not_toml", &text);
    assert!(matches!(e, ScenarioError::Syntax(_)), "{e}");
    message("not_toml", &text, &["duration", "120.0 s", "line 6"]);
}

#[test]
fn unknown_key() {
    let text = format!("colour = \"blue\"\n{}", nominal());
    let (_, e) = rejected("unknown_key_top", &text);
    assert!(matches!(e, ScenarioError::Schema(_)), "{e}");
    assert_eq!(e.key().as_deref(), Some("colour"));
    message("unknown_key_top", &text, &["colour = \"blue\"", "unknown field `colour`", "line 1, column 1"]);

    let text = replace_once(&nominal(), "imbalance = true\n", "imbalance = true\nwind = true\n");
    message("unknown_key_table", &text, &["disturbances.wind = true", "unknown field `wind`"]);

    let text = with_failures(&[("1", "\"fractured\"", "20.0\nseverity = 0.5")]);
    message("unknown_key_failure", &text, &["failures[0].severity = 0.5", "unknown field `severity`"]);
}

#[test]
fn missing_key() {
    let text = replace_once(&nominal(), "duration = 120.0\n", "");
    let (_, e) = rejected("missing_duration", &text);
    assert!(matches!(e, ScenarioError::Schema(_)), "{e}");
    assert_eq!(e.key().as_deref(), Some("duration"));
    message("missing_duration", &text, &["duration = <missing>", "missing field `duration`"]);

    let text = replace_once(&nominal(), "rate_deg_s = [0.0, 0.0, 0.0]\n", "");
    message("missing_rate", &text, &["initial.rate_deg_s = <missing>", "missing field `rate_deg_s`"]);

    let start = nominal().find("[disturbances]").unwrap_or_else(|| panic!("nominal.toml has [disturbances]"));
    let text = nominal()[..start].to_owned();
    message("missing_table", &text, &["disturbances = <missing>", "missing field `disturbances`"]);

    let text = format!("{}\n[[failures]]\nstrut = 1\nkind = \"stuck\"\n", nominal());
    message("missing_failure_time", &text, &["failures[0].at = <missing>", "missing field `at`"]);
}

#[test]
fn wrong_type() {
    let text = replace_once(&nominal(), "seed = 1\n", "seed = -1\n");
    message("negative_seed", &text, &["seed = -1", "u64"]);

    let text = replace_once(&nominal(), "imbalance = true\n", "imbalance = \"yes\"\n");
    message("string_bool", &text, &["disturbances.imbalance = \"yes\"", "expected a boolean"]);

    let text = replace_once(&nominal(), "attitude_error_deg = [0.5, 0.5, 0.5]", "attitude_error_deg = [0.5, 0.5]");
    message("short_vector", &text, &["initial.attitude_error_deg = [0.5, 0.5]", "invalid length 2"]);
}

// ---------------------------------------------------------------------------
// Values
// ---------------------------------------------------------------------------

#[test]
fn not_finite() {
    let text = replace_once(&nominal(), "duration = 120.0\n", "duration = nan\n");
    let (_, e) = rejected("nan_duration", &text);
    assert!(matches!(e, ScenarioError::Invalid(_)), "{e}");
    assert_eq!(e.key().as_deref(), Some("duration"));
    message("nan_duration", &text, &["line 6, column 12", "duration = nan", "finite"]);

    let text = replace_once(&nominal(), "attitude_error_deg = [0.5, 0.5, 0.5]", "attitude_error_deg = [0.5, inf, 0.5]");
    message("inf_attitude", &text, &["initial.attitude_error_deg[1] = inf", "finite"]);

    let text = replace_once(&nominal(), "step = 0.0005\n", "step = -inf\n");
    message("inf_step", &text, &["step = -inf", "finite"]);

    let text = with_failures(&[("1", "\"stuck\"", "nan")]);
    message("nan_failure_time", &text, &["failures[0].at = nan", "finite"]);
}

#[test]
fn duration_not_positive() {
    for (name, v) in [("zero_duration", "0.0"), ("negative_duration", "-5.0")] {
        let text = replace_once(&nominal(), "duration = 120.0\n", &format!("duration = {v}\n"));
        message(name, &text, &[&format!("duration = {v}"), "must be positive"]);
    }
}

#[test]
fn step_not_positive() {
    for (name, v) in [("zero_step", "0.0"), ("negative_step", "-0.0005")] {
        let text = replace_once(&nominal(), "step = 0.0005\n", &format!("step = {v}\n"));
        message(name, &text, &[&format!("step = {v}"), "must be positive"]);
    }
}

#[test]
fn unknown_strut() {
    let text = with_failures(&[("0", "\"fractured\"", "20.0")]);
    message("strut_zero", &text, &["failures[0].strut = 0", "strut 0 does not exist", "struts 1 to 6"]);

    let text = with_failures(&[("7", "\"fractured\"", "20.0")]);
    message("strut_seven", &text, &["failures[0].strut = 7", "strut 7 does not exist", "struts 1 to 6"]);

    let text = with_failures(&[("300", "\"stuck\"", "20.0")]);
    message("strut_300", &text, &["failures[0].strut = 300", "does not exist"]);

    // Strut 7 exists on the eight-strut platform, strut 9 does not.
    let octo = workspace_root().join("config").join("vip-octostrut.toml");
    let base = replace_once(&nominal(), &reference_config().display().to_string(), &octo.display().to_string());
    let text = format!("{base}\n[[failures]]\nstrut = 7\nkind = \"stuck\"\nat = 1.0\n");
    load_scenario(&write_scenario("octo_strut_seven", &text)).unwrap_or_else(|e| panic!("{e}"));
    let text = format!("{base}\n[[failures]]\nstrut = 9\nkind = \"stuck\"\nat = 1.0\n");
    message("octo_strut_nine", &text, &["failures[0].strut = 9", "struts 1 to 8"]);
}

#[test]
fn unknown_failure_kind() {
    let text = with_failures(&[("1", "\"broken\"", "20.0")]);
    message(
        "unknown_kind",
        &text,
        &[
            "failures[0].kind = \"broken\"",
            "unknown failure kind",
            "fractured, fractured-captive, stuck, actuator-lost, stiffness-loss or damping-loss",
        ],
    );
}

/// The nominal scenario with one failure of strut 1 at 20 s and the extra lines `extra`.
fn with_failure_lines(kind: &str, extra: &str) -> String {
    format!("{}\n[[failures]]\nstrut = 1\nkind = \"{kind}\"\nat = 20.0\n{extra}", nominal())
}

/// `line L, column C` (1-based) of the value of `key` in the last `[[failures]]` table
/// of `text`, as the messages write it.
fn value_place(text: &str, key: &str) -> String {
    let last = text.rfind("[[failures]]").unwrap_or(0);
    let at = last + text[last..].find(&format!("{key} = ")).unwrap_or_else(|| panic!("no {key}")) + key.len() + 3;
    let line = text[..at].matches('\n').count() + 1;
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    format!("line {line}, column {column}")
}

#[test]
fn degradation_fraction_and_ramp() {
    // Accepted: both degradations with a fraction, with and without a ramp.
    for (kind, extra) in [("stiffness-loss", "fraction = 0.5\nramp_s = 10.0\n"), ("damping-loss", "fraction = 1.0\n")] {
        let s = load_scenario(&write_scenario(&format!("ok_{kind}"), &with_failure_lines(kind, extra))).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.failures[0].kind, FailureKind::parse(kind).unwrap());
        assert!(s.failures[0].fraction.is_some());
    }
    for (name, kind, extra, parts) in [
        ("no_fraction", "stiffness-loss", "ramp_s = 2.0\n", vec!["failures[0].fraction = (absent)", "stiffness-loss needs a fraction"]),
        ("zero_fraction", "damping-loss", "fraction = 0.0\n", vec!["failures[0].fraction = 0.0", "0 < fraction <= 1"]),
        ("big_fraction", "stiffness-loss", "fraction = 1.5\n", vec!["failures[0].fraction = 1.5", "0 < fraction <= 1"]),
        ("nan_fraction", "stiffness-loss", "fraction = nan\n", vec!["failures[0].fraction = nan", "finite"]),
        ("negative_ramp", "damping-loss", "fraction = 0.5\nramp_s = -1.0\n", vec!["failures[0].ramp_s = -1.0", "finite and not negative"]),
        ("inf_ramp", "damping-loss", "fraction = 0.5\nramp_s = inf\n", vec!["failures[0].ramp_s = inf", "finite"]),
        ("stuck_fraction", "stuck", "fraction = 0.5\n", vec!["failures[0].fraction = 0.5", "stuck takes no fraction"]),
        ("fractured_ramp", "fractured", "ramp_s = 3.0\n", vec!["failures[0].ramp_s = 3.0", "fractured takes no ramp_s"]),
        ("lost_fraction", "actuator-lost", "fraction = 0.2\n", vec!["failures[0].fraction = 0.2", "actuator-lost takes no fraction"]),
        ("fraction_text", "stiffness-loss", "fraction = \"half\"\n", vec!["fraction", "invalid type"]),
    ] {
        let text = with_failure_lines(kind, extra);
        let m = message(name, &text, &parts);
        // A key in the file is placed by its line and column.
        let key = if parts[0].contains("ramp_s") { "ramp_s" } else { "fraction" };
        if !parts[0].contains("(absent)") && name != "fraction_text" {
            let at = value_place(&text, key);
            assert!(m.contains(&at), "{name}: not at {at}:\n{m}");
        }
    }
}

#[test]
fn negative_failure_time() {
    let text = with_failures(&[("1", "\"fractured\"", "-1.0")]);
    message("negative_failure_time", &text, &["failures[0].at = -1.0", "not negative"]);
}

#[test]
fn failure_beyond_the_duration() {
    let text = with_failures(&[("1", "\"fractured\"", "20.0"), ("2", "\"stuck\"", "130.0")]);
    message("failure_beyond", &text, &["failures[1].at = 130.0", "beyond the end of the run", "duration = 120 s"]);
}

#[test]
fn duplicate_failure() {
    let text = with_failures(&[("1", "\"fractured\"", "20.0"), ("1", "\"fractured\"", "30.0")]);
    message("twice_fractured", &text, &["failures[1].strut = 1", "already fails (fractured)", "fails at most once", "failures[0]"]);

    let text = with_failures(&[("2", "\"stuck\"", "10.0"), ("3", "\"stuck\"", "10.0"), ("2", "\"fractured\"", "20.0")]);
    message("stuck_and_fractured", &text, &["failures[2].strut = 2", "already fails (stuck)", "cannot be both fractured and stuck"]);
}

#[test]
fn unknown_strut_model() {
    let text = replace_once(&nominal(), "strut_model = \"massless\"", "strut_model = \"rigid\"");
    let (_, e) = rejected("unknown_strut_model", &text);
    assert_eq!(e.key().as_deref(), Some("strut_model"));
    message("unknown_strut_model", &text, &["strut_model = \"rigid\"", "unknown strut model", "\"massless\" or \"two-piece\""]);
}

#[test]
fn unknown_controller() {
    let text = replace_once(&nominal(), "controller = \"baseline\"", "controller = \"pid\"");
    message("unknown_controller", &text, &["controller = \"pid\"", "unknown controller", "\"baseline\" or \"fault-aware\""]);
}

#[test]
fn fault_aware_controller_and_its_settings() {
    let fa = replace_once(&nominal(), "controller = \"baseline\"", "controller = \"fault-aware\"");
    let path = write_scenario("fault_aware_ok", &format!("{fa}\n[fault_aware]\ndither = 0.1\n"));
    let scn = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scn.controller.name(), "fault-aware");
    assert_eq!(scn.fault_aware.dither_n, 0.1);
    let default = load_scenario(&write_scenario("fault_aware_default", &fa)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(default.fault_aware.dither_n, fsw_sim::input::scenario::DEFAULT_DITHER_N);

    let text = format!("{}\n[fault_aware]\ndither = 0.1\n", nominal());
    message("fault_aware_on_baseline", &text, &["fault_aware.dither = 0.1", "applies to controller = \"fault-aware\" only"]);
    let text = format!("{fa}\n[fault_aware]\ndither = -0.5\n");
    message("negative_dither", &text, &["fault_aware.dither = -0.5", "must not be negative"]);
    let text = format!("{fa}\n[fault_aware]\ndither = 5000.0\n");
    message("dither_above_limit", &text, &["fault_aware.dither = 5000.0", "exceeds strut 1's actuator force limit"]);
    let text = format!("{fa}\n[fault_aware]\ndither = 0.1\nrate = 3\n");
    message("unknown_fault_aware_key", &text, &["rate"]);
}

#[test]
fn output_rate_not_dividing_the_step_rate() {
    let text = replace_once(&nominal(), "output_rate = 100.0\n", "output_rate = 300.0\n");
    message("output_rate_300", &text, &["output_rate = 300.0", "must divide the step rate", "2000 Hz"]);

    let text = replace_once(&nominal(), "output_rate = 100.0\n", "output_rate = 4000.0\n");
    message("output_rate_fast", &text, &["output_rate = 4000.0", "must divide the step rate"]);

    let text = replace_once(&nominal(), "output_rate = 100.0\n", "output_rate = 0.0\n");
    message("output_rate_zero", &text, &["output_rate = 0.0", "must be positive"]);

    // Another step: 1 / 0.0002 s = 5000 Hz, which 3000 Hz does not divide.
    let text = replace_once(&nominal(), "step = 0.0005\n", "step = 0.0002\n");
    let text = replace_once(&text, "output_rate = 100.0\n", "output_rate = 3000.0\n");
    message("output_rate_3000", &text, &["output_rate = 3000.0", "5000 Hz"]);
}

#[test]
fn slew_outside_the_run() {
    for (name, at) in [("slew_negative", "-1.0"), ("slew_at_end", "120.0"), ("slew_after_end", "200.0")] {
        let text = format!("{}\n[slew]\ntarget_deg = [0.0, 0.0, 5.0]\nat = {at}\n", nominal());
        message(name, &text, &[&format!("slew.at = {at}"), "0 <= at < duration = 120 s"]);
    }
    let text = format!("{}\n[slew]\ntarget_deg = [0.0, 0.0, 5.0]\nat = 10.0\n", nominal());
    let s = load_scenario(&write_scenario("slew_inside", &text)).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.slew.map(|s| s.at_s), Some(10.0));
}

#[test]
fn step_not_dividing_the_fsw_tick() {
    let text = replace_once(&nominal(), "step = 0.0005\n", "step = 0.0004\n");
    message(
        "step_0_0004",
        &text,
        &["step = 0.0004", "must divide the flight software's base tick", "fdi_rate_hz", "0.001 s", "every k plant steps"],
    );
}

#[test]
fn step_larger_than_the_dynamics_allow() {
    // The reader accepts it (it divides the 1 ms tick); the check before the run does not.
    let text = replace_once(&nominal(), "step = 0.0005\n", "step = 0.001\n");
    load_scenario(&write_scenario("step_0_001_read", &text)).unwrap_or_else(|e| panic!("{e}"));
    let (_, e) = rejected("step_0_001", &text);
    assert_eq!(e.key().as_deref(), Some("step"));
    message(
        "step_0_001",
        &text,
        &[
            "line 7, column 8: step = 0.001",
            "step larger than the fastest dynamics allow",
            "h_max = 0.000500 s",
            "the end-stop contact limit binds",
            "w_stop = 1000.000 rad/s",
        ],
    );

    // With soft end stops (a modified copy of the configuration) the rotor band binds.
    let dir = temp_dir("soft_end_stops");
    let config = std::fs::read_to_string(reference_config()).unwrap_or_else(|e| panic!("{e}"));
    let config = replace_once(&config, "stroke_limit = 0.01        # m", "end_stop_stiffness = 1.0e5\nstroke_limit = 0.01        # m");
    std::fs::write(dir.join("soft.toml"), config).unwrap_or_else(|e| panic!("{e}"));
    let text = replace_once(&nominal_text(), NOMINAL_CONFIG_LINE, "config = \"soft.toml\"\n");
    let text = replace_once(&text, "step = 0.0005\n", "step = 0.001\n");
    let path = dir.join("soft_end_stops.toml");
    std::fs::write(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let m = match prepare::load(&path) {
        Ok(_) => panic!("the scenario was accepted"),
        Err(e) => e.to_string(),
    };
    println!("{m}\n");
    for p in ["step = 0.001", "h_max = 0.000998 s", "the rotor band limit binds", "f_rotor_max = 100.167 Hz"] {
        assert!(m.contains(p), "the message lacks `{p}`:\n{m}");
    }

    // A step both too large and not dividing the tick is refused by the reader, for the tick.
    let text = replace_once(&nominal(), "step = 0.0005\n", "step = 0.002\n");
    message("step_0_002", &text, &["step = 0.002", "must divide the flight software's base tick"]);
}

#[test]
fn config_errors_are_wrapped() {
    // A configuration that does not exist.
    let text = replace_once(&nominal_text(), NOMINAL_CONFIG_LINE, "config = \"no-such-config.toml\"\n");
    let (_, e) = rejected("missing_config", &text);
    assert!(matches!(e, ScenarioError::Config(_)), "{e}");
    assert_eq!(e.key().as_deref(), Some("config"));
    message(
        "missing_config",
        &text,
        &["line 5, column 10: config = \"no-such-config.toml\": ", "no-such-config.toml: cannot read the configuration file"],
    );

    // A configuration the configuration reader refuses: its message, inside.
    let dir = temp_dir("bad_config");
    let config = std::fs::read_to_string(reference_config()).unwrap_or_else(|e| panic!("{e}"));
    let config = replace_once(&config, "mass = 60.0\n", "mass = -60.0\n");
    std::fs::write(dir.join("bad.toml"), config).unwrap_or_else(|e| panic!("{e}"));
    let text = replace_once(&nominal_text(), NOMINAL_CONFIG_LINE, "config = \"bad.toml\"\n");
    let path = dir.join("bad_config.toml");
    std::fs::write(&path, &text).unwrap_or_else(|e| panic!("{e}"));
    let m = match load_scenario(&path) {
        Ok(_) => panic!("the scenario was accepted"),
        Err(e) => e.to_string(),
    };
    println!("{m}\n");
    let config_message = match fsw_sim::input::config::load_config(&dir.join("bad.toml")) {
        Ok(_) => panic!("the configuration was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(m.contains(&format!("config = \"bad.toml\": {config_message}")), "{m}");
    assert!(m.contains("up_platform.mass"), "{m}");
}

#[test]
fn scenario_file_that_cannot_be_read() {
    let path = temp_dir("unreadable").join("absent.toml");
    match load_scenario(&path) {
        Ok(_) => panic!("an absent file was accepted"),
        Err(e) => {
            let m = e.to_string();
            assert!(m.contains("absent.toml: cannot read the scenario file"), "{m}");
        }
    }
}

// ---------------------------------------------------------------------------
// [environment]
// ---------------------------------------------------------------------------

/// The nominal scenario with an `[environment]` table of `body` appended, and the line
/// of the table's first key.
fn with_environment(body: &str) -> (String, usize) {
    let text = nominal();
    let line = text.lines().count() + 3;
    (format!("{text}\n[environment]\n{body}"), line)
}

#[test]
fn environment_is_read() {
    let (text, _) = with_environment(
        "orbit_altitude_km = 500.0\norbit_phase_deg = 90.0\nexternal_torque_nm = [1e-5, 0.0, 0.0]\n\
         periodic_torque_nm = [0.0, 2e-5, 0.0]\nperiodic_torque_period_s = 600.0\nperiodic_torque_phase_deg = 180.0\n",
    );
    let s = load_scenario(&write_scenario("environment_full", &text)).unwrap_or_else(|e| panic!("{e}"));
    let e = s.environment.unwrap_or_else(|| panic!("no environment"));
    assert_eq!(e.orbit_altitude_km, Some(500.0));
    let orbit = e.model.orbit.unwrap_or_else(|| panic!("no orbit"));
    // Kepler: 2 pi sqrt(a^3 / mu), a = 6878.137 km.
    assert!((orbit.period_s() - 5676.978).abs() < 1e-3, "{}", orbit.period_s());
    assert!((orbit.phase_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert_eq!(e.model.torque_bus_nm, nalgebra::Vector3::new(1e-5, 0.0, 0.0));
    let p = e.model.periodic_torque_bus.unwrap_or_else(|| panic!("no periodic torque"));
    assert_eq!((p.period_s, p.amplitude_nm.y), (600.0, 2e-5));
    assert!((p.phase_rad - std::f64::consts::PI).abs() < 1e-15);

    let (text, _) = with_environment("orbit_rate_rad_s = 0.0011\n");
    let s = load_scenario(&write_scenario("environment_rate", &text)).unwrap_or_else(|e| panic!("{e}"));
    let e = s.environment.unwrap_or_else(|| panic!("no environment"));
    assert_eq!((e.orbit_altitude_km, e.model.orbit.map(|o| (o.rate_rad_s, o.phase_rad))), (None, Some((0.0011, 0.0))));
    assert!(e.model.periodic_torque_bus.is_none() && e.model.torque_bus_nm == nalgebra::Vector3::zeros());

    // Absent: no environment (every shipped scenario but the orbit one).
    assert!(load_scenario(&scenario_path("nominal.toml")).unwrap_or_else(|e| panic!("{e}")).environment.is_none());
    let orbit = load_scenario(&scenario_path("fractured-strut-1-orbit-fault-aware.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(orbit.environment.is_some_and(|e| e.model.orbit.is_some()));
}

#[test]
fn environment_rejections() {
    let cases: [(&str, &str, &[&str]); 9] = [
        ("env_both_orbits", "orbit_altitude_km = 500.0\norbit_rate_rad_s = 0.001\n", &["environment.orbit_rate_rad_s = 0.001", "not both"]),
        ("env_altitude_zero", "orbit_altitude_km = 0.0\n", &["environment.orbit_altitude_km = 0.0", "must be positive (km)"]),
        ("env_rate_negative", "orbit_rate_rad_s = -0.001\n", &["environment.orbit_rate_rad_s = -0.001", "must be positive (rad/s)"]),
        ("env_phase_alone", "orbit_phase_deg = 10.0\n", &["environment.orbit_phase_deg = 10.0", "needs an orbit"]),
        ("env_altitude_nan", "orbit_altitude_km = nan\n", &["environment.orbit_altitude_km = nan", "finite"]),
        ("env_torque_inf", "external_torque_nm = [0.0, inf, 0.0]\n", &["environment.external_torque_nm[1] = inf", "finite"]),
        ("env_periodic_no_period", "periodic_torque_nm = [1e-5, 0.0, 0.0]\n", &["environment.periodic_torque_nm", "needs its period"]),
        ("env_period_no_amplitude", "periodic_torque_period_s = 100.0\n", &["environment.periodic_torque_period_s = 100.0", "amplitude"]),
        (
            "env_period_zero",
            "periodic_torque_nm = [1e-5, 0.0, 0.0]\nperiodic_torque_period_s = 0.0\n",
            &["environment.periodic_torque_period_s = 0.0", "must be positive (s)"],
        ),
    ];
    for (name, body, parts) in cases {
        let (text, line) = with_environment(body);
        let m = message(name, &text, parts);
        // The refused key's own line in the table.
        let key = parts[0].trim_start_matches("environment.").split([' ', '[']).next().unwrap_or("");
        let at = line + body.lines().position(|l| l.starts_with(key)).unwrap_or(0);
        assert!(m.contains(&format!("line {at}, column")), "{m}");
    }
    // The line and column of the refused key.
    let (text, line) = with_environment("orbit_altitude_km = -5.0\n");
    message("env_altitude_line", &text, &[&format!("line {line}, column 21"), "environment.orbit_altitude_km = -5.0"]);
    // Unknown keys are refused, as everywhere.
    let (text, _) = with_environment("orbit_altitude = 500.0\n");
    message("env_unknown_key", &text, &["orbit_altitude"]);
    let (text, _) = with_environment("periodic_torque_phase_deg = 5.0\n");
    message("env_phase_without_torque", &text, &["environment.periodic_torque_phase_deg = 5.0", "needs a periodic torque"]);
}

// ---------------------------------------------------------------------------
// [[sensor_faults]]
// ---------------------------------------------------------------------------

/// The nominal scenario with one `[[sensor_faults]]` entry of the given lines.
fn with_sensor_fault(lines: &str) -> String {
    format!("{}\n[[sensor_faults]]\n{lines}\n", nominal())
}

#[test]
fn sensor_faults_are_read() {
    let text = format!(
        "{}\n[[sensor_faults]]\nsensor = \"load-cell-3\"\nkind = \"bias\"\nat = 5.0\nvalue = 0.5\n\n[[sensor_faults]]\nsensor = \"star-tracker\"\nkind = \"dropout\"\nat = 2.0\nduration_s = 1.5\n",
        nominal()
    );
    let path = write_scenario("sensor-faults-read", &text);
    let s = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    use vip_model::sensors::{SensorFault, SensorFaultKind, SensorId};
    assert_eq!(
        s.sensor_faults,
        [
            SensorFault { sensor: SensorId::LoadCell(2), kind: SensorFaultKind::Bias, at_s: 5.0, value: 0.5, duration_s: 0.0 },
            SensorFault { sensor: SensorId::StarTracker, kind: SensorFaultKind::Dropout, at_s: 2.0, value: 0.0, duration_s: 1.5 },
        ]
    );
}

#[test]
fn bad_sensor_faults() {
    let cases: [(&str, &[&str]); 10] = [
        ("sensor = \"gyro\"\nkind = \"dead\"\nat = 1.0", &["sensor_faults[0].sensor = \"gyro\"", "unknown sensor", "bus-gyro"]),
        ("sensor = \"load-cell-7\"\nkind = \"dead\"\nat = 1.0", &["sensor_faults[0].sensor = \"load-cell-7\"", "struts 1 to 6"]),
        ("sensor = \"gimbal-rate-5\"\nkind = \"dead\"\nat = 1.0", &["sensor_faults[0].sensor = \"gimbal-rate-5\"", "CMGs 1 to 4"]),
        (
            "sensor = \"bus-gyro\"\nkind = \"broken\"\nat = 1.0",
            &["sensor_faults[0].kind = \"broken\"", "unknown sensor fault kind", "spikes"],
        ),
        ("sensor = \"bus-gyro\"\nkind = \"dead\"\nat = 500.0", &["sensor_faults[0].at = 500", "0 <= at <= duration"]),
        ("sensor = \"bus-gyro\"\nkind = \"bias\"\nat = 1.0", &["sensor_faults[0].value", "needs its value"]),
        ("sensor = \"bus-gyro\"\nkind = \"frozen\"\nat = 1.0\nvalue = 2.0", &["sensor_faults[0].value = 2", "takes no value"]),
        ("sensor = \"up-gyro\"\nkind = \"noisy\"\nat = 1.0\nvalue = -2.0", &["sensor_faults[0].value = -2", "must not be negative"]),
        ("sensor = \"length-2\"\nkind = \"dropout\"\nat = 1.0", &["sensor_faults[0].duration_s", "needs its duration_s"]),
        ("sensor = \"length-2\"\nkind = \"dropout\"\nat = 1.0\nduration_s = 0.0", &["sensor_faults[0].duration_s = 0", "positive"]),
    ];
    for (i, (lines, parts)) in cases.iter().enumerate() {
        message(&format!("bad-sensor-fault-{i}"), &with_sensor_fault(lines), parts);
    }
}

// ---------------------------------------------------------------------------
// [[cmg_failures]]
// ---------------------------------------------------------------------------

#[test]
fn cmg_failures_are_read() {
    let text = format!(
        "{}\n[[cmg_failures]]\ncmg = 2\nkind = \"gimbal-stuck\"\nat = 5.0\n\n[[cmg_failures]]\ncmg = 3\nkind = \"gimbal-rate-bias\"\nat = 2.0\nvalue = -0.02\n\n[[cmg_failures]]\ncmg = 4\nkind = \"rotor-stop\"\nat = 1.0\n",
        nominal()
    );
    let path = write_scenario("cmg-failures-read", &text);
    let s = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    use vip_model::cmg_failure::{CmgFailure, CmgFailureKind, DEFAULT_ROTOR_STOP_TIME_CONSTANT_S};
    assert_eq!(
        s.cmg_failures,
        [
            CmgFailure { cmg: 1, kind: CmgFailureKind::GimbalStuck, at_s: 5.0 },
            CmgFailure { cmg: 2, kind: CmgFailureKind::GimbalRateBias { bias_rad_s: -0.02 }, at_s: 2.0 },
            CmgFailure { cmg: 3, kind: CmgFailureKind::RotorStop { time_constant_s: DEFAULT_ROTOR_STOP_TIME_CONSTANT_S }, at_s: 1.0 },
        ]
    );
}

#[test]
fn bad_cmg_failures() {
    let cases: [(&str, &[&str]); 9] = [
        ("cmg = 0\nkind = \"gimbal-stuck\"\nat = 1.0", &["cmg_failures[0].cmg = 0", "ids are 1 to 4"]),
        ("cmg = 5\nkind = \"gimbal-stuck\"\nat = 1.0", &["cmg_failures[0].cmg = 5", "ids are 1 to 4"]),
        ("cmg = 1\nkind = \"seized\"\nat = 1.0", &["cmg_failures[0].kind = \"seized\"", "unknown CMG failure kind", "rotor-stop"]),
        ("cmg = 1\nkind = \"gimbal-stuck\"\nat = 500.0", &["cmg_failures[0].at = 500", "0 <= at <= duration"]),
        ("cmg = 1\nkind = \"gimbal-stuck\"\nat = 1.0\nvalue = 0.1", &["cmg_failures[0].value = 0.1", "takes no value"]),
        ("cmg = 1\nkind = \"gimbal-rate-bias\"\nat = 1.0", &["cmg_failures[0].value", "needs its bias"]),
        ("cmg = 1\nkind = \"gimbal-rate-bias\"\nat = 1.0\nvalue = 2.0", &["cmg_failures[0].value = 2", "rate limit of 1.5"]),
        ("cmg = 1\nkind = \"rotor-stop\"\nat = 1.0\nvalue = -3.0", &["cmg_failures[0].value = -3", "positive"]),
        ("cmg = 1\nkind = \"rotor-stop\"\nat = 1.0\nspeed = 3.0", &["speed"]),
    ];
    for (i, (lines, parts)) in cases.iter().enumerate() {
        message(&format!("bad-cmg-failure-{i}"), &format!("{}\n[[cmg_failures]]\n{lines}\n", nominal()), parts);
    }
    let twice = format!(
        "{}\n[[cmg_failures]]\ncmg = 2\nkind = \"gimbal-stuck\"\nat = 1.0\n\n[[cmg_failures]]\ncmg = 2\nkind = \"rotor-stop\"\nat = 3.0\n",
        nominal()
    );
    message("bad-cmg-failure-twice", &twice, &["cmg_failures[1].cmg = 2", "already has a failure"]);
}

/// The nominal scenario with the fault-aware controller and `[[commands]]` entries.
fn with_commands(entries: &[&str]) -> String {
    let mut text = replace_once(&nominal(), "controller = \"baseline\"", "controller = \"fault-aware\"");
    for e in entries {
        text.push_str(&format!("\n[[commands]]\n{e}\n"));
    }
    text
}

#[test]
fn commands_are_read() {
    use fsw_sim::input::scenario::{ScenarioCommand, TableValues};
    use vip_model::sensors::SensorId;
    let text = with_commands(&[
        "at = 30.0\ncommand = \"fdi-reset\"\nstrut = 3",
        "at = 31.0\ncommand = \"fdi-inhibit\"\nstrut = 2\ninhibit = true",
        "at = 32.0\ncommand = \"sensor-reset\"\nsensor = \"load-cell-4\"",
        "at = 33.0\ncommand = \"sensor-inhibit\"\nsensor = \"star-tracker\"\ninhibit = false",
        "at = 34.0\ncommand = \"mode\"\nmode = \"safe\"",
        "at = 35.0\ncommand = \"mode\"\nmode = \"degraded\"",
        "at = 36.0\ncommand = \"dither\"\non = false",
        "at = 37.0\ncommand = \"target\"\ntarget_deg = [1.0, 0.0, -2.0]",
        "at = 38.0\ncommand = \"table-load\"\nid = 4\nkp = [100.0, 200.0, 300.0]\nlost_axis_limit_deg = 2.0\ncrc = 12345",
    ]);
    let path = write_scenario("commands-read", &text);
    let s = load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    let got: Vec<_> = s.commands.iter().map(|c| (c.at_s, c.command)).collect();
    assert_eq!(
        got,
        [
            (30.0, ScenarioCommand::FdiReset { strut: 3 }),
            (31.0, ScenarioCommand::FdiInhibit { strut: 2, inhibit: true }),
            (32.0, ScenarioCommand::SensorReset { sensor: SensorId::LoadCell(3) }),
            (33.0, ScenarioCommand::SensorInhibit { sensor: SensorId::StarTracker, inhibit: false }),
            (34.0, ScenarioCommand::Safe),
            (35.0, ScenarioCommand::ExitSafe { to_degraded: true }),
            (36.0, ScenarioCommand::Dither { on: false }),
            (37.0, ScenarioCommand::Target { target_deg: [1.0, 0.0, -2.0] }),
            (
                38.0,
                ScenarioCommand::TableLoad(TableValues {
                    id: 4,
                    kp_nm: Some([100.0, 200.0, 300.0]),
                    lost_axis_limit_deg: Some(2.0),
                    crc: Some(12345),
                    ..TableValues::default()
                })
            ),
        ]
    );
}

#[test]
fn bad_commands() {
    let cases: [(&str, &[&str]); 14] = [
        ("at = 1.0\ncommand = \"reboot\"", &["commands[0].command = \"reboot\"", "unknown command", "table-load"]),
        ("at = 500.0\ncommand = \"mode\"\nmode = \"safe\"", &["commands[0].at = 500", "0 <= at <= duration"]),
        ("at = 1.0\ncommand = \"fdi-reset\"", &["commands[0].command", "needs `strut`"]),
        ("at = 1.0\ncommand = \"fdi-reset\"\nstrut = 7", &["commands[0].strut = 7", "struts 1 to 6"]),
        ("at = 1.0\ncommand = \"fdi-reset\"\nstrut = 1\non = true", &["commands[0].on = true", "takes no `on`", "it takes: strut"]),
        ("at = 1.0\ncommand = \"fdi-inhibit\"\nstrut = 1", &["needs `inhibit`"]),
        (
            "at = 1.0\ncommand = \"sensor-reset\"\nsensor = \"gimbal-rate-1\"",
            &["commands[0].sensor = \"gimbal-rate-1\"", "resets or inhibits no such sensor"],
        ),
        (
            "at = 1.0\ncommand = \"sensor-inhibit\"\nsensor = \"load-cell-1\"\ninhibit = true",
            &["commands[0].sensor", "bus-gyro, up-gyro, star-tracker"],
        ),
        ("at = 1.0\ncommand = \"sensor-reset\"\nsensor = \"thermometer\"", &["commands[0].sensor = \"thermometer\"", "unknown sensor"]),
        ("at = 1.0\ncommand = \"mode\"\nmode = \"standby\"", &["commands[0].mode = \"standby\"", "safe, nominal or degraded"]),
        ("at = 1.0\ncommand = \"target\"\ntarget_deg = [1.0, nan, 0.0]", &["commands[0].target_deg", "finite"]),
        ("at = 1.0\ncommand = \"table-load\"\nid = 0", &["commands[0].id = 0", "0 is the boot table"]),
        ("at = 1.0\ncommand = \"table-load\"\nid = 2\nkd = [1.0, -1.0, 1.0]", &["commands[0].kd", "greater than zero"]),
        ("at = 1.0\ncommand = \"table-load\"\nid = 2\ncrc = 5000000000", &["commands[0].crc = 5000000000", "0 to 2^32 - 1"]),
    ];
    for (i, (lines, parts)) in cases.iter().enumerate() {
        message(&format!("bad-command-{i}"), &with_commands(&[lines]), parts);
    }
    // Commands need the fault-aware controller.
    let baseline = format!("{}\n[[commands]]\nat = 1.0\ncommand = \"dither\"\non = false\n", nominal());
    message("bad-command-baseline", &baseline, &["commands[0].command", "fault-aware"]);
}
