//! Where the controller's bytes go, in `f32` (the onboard build): `size_of` of the
//! fault-aware controller and its parts, printed with `--nocapture`, and the bound the
//! firmware's RAM aim rests on (`docs/embedding.md`, "Memory").

use core::mem::size_of;

use super::isolation::{Isolation, Slow};
use super::window::{RAW_LEN, RawSample, ResidualSample, Ring};
use super::{Monitor, StrutFdi};
use crate::consts::{EVENT_LOG_CAPACITY, FDI_MAX_WINDOW, MAX_STRUTS};
use crate::{BaselineController, CmgFdi, EventLog, FaultAwareController, FaultAwareParams, GyroFdi, ReconfigTable};

extern crate std;
use std::println;

#[test]
fn controller_parts_in_f32() {
    type T = f32;
    let total = size_of::<FaultAwareController<T>>();
    let parts = [
        ("BaselineController (estimator, steering, law)", size_of::<BaselineController<T>>()),
        ("StrutFdi (strut monitor)", size_of::<StrutFdi<T>>()),
        ("  per strut: Monitor", size_of::<Monitor<T>>()),
        ("    raw samples: Ring<RawSample; RAW_LEN>", size_of::<Ring<RawSample<T>, RAW_LEN>>()),
        ("    residuals: Ring<ResidualSample; FDI_MAX_WINDOW>", size_of::<Ring<ResidualSample<T>, FDI_MAX_WINDOW>>()),
        ("    one ResidualSample", size_of::<ResidualSample<T>>()),
        ("    Isolation", size_of::<Isolation<T>>()),
        ("    Option<Slow>", size_of::<Option<Slow<T>>>()),
        ("GyroFdi (attitude sensors' monitor)", size_of::<GyroFdi<T>>()),
        ("CmgFdi (CMG monitor)", size_of::<CmgFdi<T>>()),
        ("EventLog (EVENT_LOG_CAPACITY entries)", size_of::<EventLog<T, EVENT_LOG_CAPACITY>>()),
        ("ReconfigTable", size_of::<ReconfigTable<T>>()),
    ];
    println!("FaultAwareController<f32>: {total} B");
    for (name, bytes) in parts {
        println!("  {name:52} {bytes:6} B");
    }
    println!("FaultAwareParams<f32> (the constructor's argument): {} B", size_of::<FaultAwareParams<T>>());
    // The per-strut monitors are the bulk: what a change of the histories costs.
    assert!(size_of::<StrutFdi<T>>() >= MAX_STRUTS * size_of::<Monitor<T>>());
    // The firmware keeps the controller on its stack with the step's and the
    // constructor's frames (8.5 KB between them with the services of `modes` and
    // `commands` and the strut sensors' isolation, measured by firmware/run: 23 936 B
    // high water with a 15 408 B controller): 15.75 KiB here (the host's layout is
    // 240 B larger than the target's) keeps static RAM plus stack under the 24 KiB aim.
    // Measured 15 408 B on the target (firmware/run prints it), 15 648 B on a 64-bit host.
    assert!(total <= 15 * 1024 + 768, "FaultAwareController<f32> is {total} B, over the 15.75 KiB the firmware's RAM aim allows");
}
