//! What stops the mechanism decides what a fractured strut does to the attitude loop.
//!
//! With one of six struts fractured, the up platform has a mechanism: a motion along
//! which the other five struts keep their lengths (a one-degree-of-freedom mechanism
//! at finite motion too), so only the broken strut's own length changes. The baseline
//! controller keeps commanding CMG torque along it. With a captive strut
//! (`fractured-captive`: its travel stops at the configured stroke, 1 cm) the platform
//! runs onto them and drives the bus through the contact: the slew still settles, later
//! than nominal. The captive strut with its stops moved out to 10 cm is printed for the
//! record (see `docs/results.md`). With the paper's fracture (`fractured`, eq. 2: no
//! stops at all, what `scenarios/fractured-strut-1-slew.toml` now holds) the platform
//! swings tens of degrees relative to the bus, the CMG torque no longer acts where the
//! controller assumes, and the attitude is not stabilised: the paper's "the satellite
//! attitude loses stabilization". Before issue 11 this case could only be shown by
//! widening the stroke to 25 cm.

use fsw_sim::input::scenario::load_scenario;
use fsw_sim::run::{self, Prepared, summary};
use vip_model::FailureKind;
use vip_tests::workspace_root;

fn run(kind: FailureKind, stroke_strut1_m: Option<f64>) -> summary::Summary {
    let mut scn = load_scenario(&workspace_root().join("scenarios/fractured-strut-1-slew.toml")).unwrap();
    assert_eq!(scn.failures[0].kind, FailureKind::Fractured);
    scn.failures[0].kind = kind;
    if let Some(stroke) = stroke_strut1_m {
        scn.config.struts[0].params.stroke_limit_m = stroke;
    }
    scn.config.validate().unwrap();
    let s = run::run(&Prepared::new(scn.clone()).unwrap(), None, |_| {}).unwrap().summary;
    println!(
        "{kind}, stroke of strut 1 {:?}: stable {}, settling {:?} s, pointing max over the last 20 % {:.4} deg",
        stroke_strut1_m, s.figures.stable, s.figures.settling_time_s, s.figures.pointing_error_max_deg
    );
    s
}

#[test]
fn val_fractured_strut_stops_decide_stability() {
    let nominal = load_scenario(&workspace_root().join("scenarios/nominal-slew.toml")).unwrap();
    let nominal = run::run(&Prepared::new(nominal.clone()).unwrap(), None, |_| {}).unwrap().summary;
    let with_stops = run(FailureKind::FracturedCaptive, None);
    assert!(with_stops.figures.stable, "with its travel stops the fractured platform still settles");
    let (t_f, t_n) = (with_stops.figures.settling_time_s.unwrap(), nominal.figures.settling_time_s.unwrap());
    println!("settling: fractured {t_f:.2} s, nominal {t_n:.2} s");
    assert!(t_f > t_n, "the fracture costs settling time");
    let _record = run(FailureKind::FracturedCaptive, Some(0.1));
    let without = run(FailureKind::Fractured, None);
    assert!(!without.figures.stable, "without stops the attitude is not stabilised");
    assert!(without.figures.pointing_error_max_deg > 0.1);
    println!("eq. 2: largest platform rotation relative to the bus {:.1} deg", without.figures.max_platform_rotation_deg);
    assert!(without.figures.max_platform_rotation_deg > 10.0, "tens of degrees");
}
