//! Regression test of the firmware's parameter table (`firmware/src/params.rs`): the
//! committed file must be what `fsw-sim param-table` writes now for the reference
//! configuration (a stale table fails here), and the values it builds must equal the
//! host's `fault_aware_params::<f32>` bit for bit.
//!
//! Regenerate after a change of the configuration or of the parameter derivation:
//! `cargo run --release -p fsw-sim -- param-table config/vip-reference.toml --dither 0.5 --out firmware/src/params.rs`

use std::path::Path;

use fsw_sim::fsw::fault_params::fault_aware_params;
use fsw_sim::fsw::param_table::{TableSource, config_hash, param_table};
use fsw_sim::input::config::parse_config;

/// The committed firmware table, compiled into this test.
#[path = "../firmware/src/params.rs"]
mod firmware_params;

const CONFIG: &str = "config/vip-reference.toml";
const OUT: &str = "firmware/src/params.rs";
const DITHER_N: f64 = fsw_sim::input::scenario::DEFAULT_DITHER_N;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn config_text() -> String {
    std::fs::read_to_string(root().join(CONFIG)).expect("reference configuration")
}

fn generated() -> String {
    let text = config_text();
    param_table(&TableSource { config_name: CONFIG, config_text: &text, dither_amplitude_n: DITHER_N, out_name: Some(OUT) })
        .expect("generator")
}

#[test]
fn committed_firmware_table_is_current() {
    let committed = std::fs::read_to_string(root().join(OUT)).expect("firmware/src/params.rs");
    let now = generated();
    if committed != now {
        let line = committed.lines().zip(now.lines()).position(|(a, b)| a != b).map_or(0, |i| i + 1);
        panic!(
            "{OUT} is stale (first difference at line {line}); regenerate it with\n  \
             cargo run --release -p fsw-sim -- param-table {CONFIG} --dither {DITHER_N:?} --out {OUT}"
        );
    }
}

#[test]
fn header_names_the_configuration_and_its_hash() {
    let text = config_text();
    let now = generated();
    let hash = format!("{:#018x}", config_hash(&text));
    let header: Vec<&str> = now.lines().take_while(|l| l.starts_with("//!")).collect();
    assert!(header.iter().any(|l| l.contains(CONFIG) && l.contains(&hash)), "{header:#?}");
    // A different file gives a different hash.
    assert_ne!(config_hash(&text), config_hash(&format!("{text}\n")));
}

#[test]
fn firmware_table_equals_host_parameters_bit_for_bit() {
    let cfg = parse_config(&config_text(), CONFIG).expect("reference configuration");
    let host = fault_aware_params::<f32>(&cfg, DITHER_N).expect("fault-aware parameters");
    let onboard = firmware_params::params();
    assert_eq!(onboard, host);
    // `==` takes 0.0 for -0.0; `{:?}` prints every f32 as its shortest round-trip
    // decimal (and the sign of zero), so equal text is equal bits.
    assert_eq!(format!("{onboard:?}"), format!("{host:?}"));
    assert!(vip_fsw::FaultAwareController::<f32, 32>::new(&onboard).is_ok());
}

#[test]
fn dither_off_and_bad_input_are_handled() {
    let text = config_text();
    let off = param_table(&TableSource { config_name: CONFIG, config_text: &text, dither_amplitude_n: 0.0, out_name: None }).unwrap();
    assert!(off.contains("dither: false,"));
    assert!(!off.contains("--out"));
    let bad = param_table(&TableSource { config_name: CONFIG, config_text: &text, dither_amplitude_n: -1.0, out_name: None });
    assert!(bad.is_err());
    let broken = param_table(&TableSource { config_name: "x.toml", config_text: "[bus\n", dither_amplitude_n: 0.5, out_name: None });
    assert!(broken.unwrap_err().to_string().contains("x.toml"));
}
