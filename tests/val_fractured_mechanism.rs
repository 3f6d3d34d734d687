//! What stops the mechanism decides what a fractured strut does to the attitude loop.
//!
//! With one of six struts fractured, the up platform has a mechanism: a motion along
//! which the other five struts keep their lengths (a one-degree-of-freedom mechanism
//! at finite motion too), so only the broken strut's own length changes. The baseline
//! controller keeps commanding CMG torque along it. With the broken strut's travel
//! stops at the configured stroke (1 cm) the platform runs onto them and drives the bus
//! through the contact: the slew still settles, later than nominal. With the stops
//! moved out to 25 cm (nearly the strut's whole length: in effect no stops) the
//! platform swings tens of degrees relative to the bus, the CMG torque no longer acts
//! where the controller assumes, and the attitude is not stabilised: the paper's
//! "the satellite attitude loses stabilization". The 10 cm case is printed for the
//! record (see `docs/results.md`).

use fsw_sim::input::scenario::load_scenario;
use fsw_sim::run::{self, Prepared, summary};
use vip_tests::workspace_root;

fn run(stroke_strut1_m: Option<f64>) -> summary::Summary {
    let mut scn = load_scenario(&workspace_root().join("scenarios/fractured-strut-1-slew.toml")).unwrap();
    if let Some(stroke) = stroke_strut1_m {
        scn.config.struts[0].params.stroke_limit_m = stroke;
    }
    scn.config.validate().unwrap();
    let s = run::run(&Prepared::new(scn.clone()).unwrap(), None, |_| {}).unwrap().summary;
    println!(
        "stroke of strut 1 {:?}: stable {}, settling {:?} s, pointing max over the last 20 % {:.4} deg",
        stroke_strut1_m, s.figures.stable, s.figures.settling_time_s, s.figures.pointing_error_max_deg
    );
    s
}

#[test]
fn val_fractured_strut_stops_decide_stability() {
    let nominal = load_scenario(&workspace_root().join("scenarios/nominal-slew.toml")).unwrap();
    let nominal = run::run(&Prepared::new(nominal.clone()).unwrap(), None, |_| {}).unwrap().summary;
    let with_stops = run(None);
    assert!(with_stops.figures.stable, "with its travel stops the fractured platform still settles");
    let (t_f, t_n) = (with_stops.figures.settling_time_s.unwrap(), nominal.figures.settling_time_s.unwrap());
    println!("settling: fractured {t_f:.2} s, nominal {t_n:.2} s");
    assert!(t_f > t_n, "the fracture costs settling time");
    let _record = run(Some(0.1));
    let without = run(Some(0.25));
    assert!(!without.figures.stable, "without stops the attitude is not stabilised");
    assert!(without.figures.pointing_error_max_deg > 0.1);
}
