//! Validation of the fractured strut: a captive one (`fractured-captive`) carries no
//! force inside its stroke and its travel stops end the platform's mechanism drift; the
//! paper's (`fractured`, eq. 2) carries nothing at all and nothing of it ends the drift.

use nalgebra::Vector3;
use vip_model::{Failure, FailureKind, Inputs, Plant, StrutModel};
use vip_tests::reference;

const H: f64 = 0.0005;

/// A steady torque on the up platform (reacted on the bus) drives the five-strut
/// platform along its mechanism. The captive fractured strut's length leaves its natural
/// value by the stroke and no further than the stop's static penetration allows
/// (`|F| / k_stop` for the force the stop must carry, here below 1 mm); the drift
/// ends there instead of growing without bound.
#[test]
fn val_fracture_drift_ends_at_the_stops() {
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        let cfg = reference();
        let stroke = cfg.struts[0].params.stroke_limit_m;
        let mut plant = Plant::new(&cfg, model, H);
        plant.schedule(Failure::new(1, FailureKind::FracturedCaptive, 0.0)).unwrap();
        let torque = Vector3::new(2.0, -1.0, 3.0);
        let inputs = Inputs { torque_up_nm: torque, torque_bus_nm: -torque, ..Inputs::default() };
        let l0 = plant.model().struts[0].natural_length_m;
        let mut worst = 0.0f64;
        let mut reached = false;
        let mut max_stop = 0.0f64;
        for _ in 0..(20.0 / H) as usize {
            plant.step(H, &inputs).unwrap();
            let e = plant.evaluate(&inputs).unwrap();
            let x = (e.struts[0].length_m - l0).abs();
            worst = worst.max(x);
            reached |= x > stroke;
            max_stop = max_stop.max(e.struts[0].end_stop_force_n.abs());
            // Inside the stroke a fractured strut carries nothing.
            if x < stroke {
                assert_eq!(e.struts[0].force_n, 0.0);
            }
        }
        println!("{model:?}: max |l - l0| = {worst:.5} m (stroke {stroke} m), max stop force {max_stop:.1} N");
        assert!(reached, "{model:?}: the torque should drive the mechanism onto the stop");
        assert!(worst < stroke + 1e-3, "{model:?}: drift {worst} m went through the stop");
        assert!(max_stop > 0.0);
    }
}

/// The same torque with the paper's fracture: strut 1 carries no force at any length,
/// and its length runs past the stroke (where a captive strut's stop would have held it)
/// by more than the stop's static penetration could explain: at least twice the stroke
/// within the same 20 s.
#[test]
fn val_paper_fracture_drift_is_not_stopped() {
    for model in [StrutModel::Massless, StrutModel::TwoPiece] {
        let cfg = reference();
        let stroke = cfg.struts[0].params.stroke_limit_m;
        let mut plant = Plant::new(&cfg, model, H);
        plant.schedule(Failure::new(1, FailureKind::Fractured, 0.0)).unwrap();
        let torque = Vector3::new(2.0, -1.0, 3.0);
        let inputs = Inputs { torque_up_nm: torque, torque_bus_nm: -torque, ..Inputs::default() };
        let l0 = plant.model().struts[0].natural_length_m;
        let mut worst = 0.0f64;
        for _ in 0..(20.0 / H) as usize {
            plant.step(H, &inputs).unwrap();
            let e = plant.evaluate(&inputs).unwrap();
            worst = worst.max((e.struts[0].length_m - l0).abs());
            assert_eq!((e.struts[0].force_n, e.struts[0].end_stop_force_n), (0.0, 0.0));
        }
        println!("{model:?}: max |l - l0| = {worst:.4} m (stroke {stroke} m)");
        assert!(worst > 2.0 * stroke, "{model:?}: drift {worst} m");
    }
}
