//! The panic handler of the no-panic proof (feature `panic-never`): it calls
//! `vip_firmware_panic_is_reachable`, which no object defines. With LTO every function
//! the program cannot reach is dropped before the link, so the link succeeds only if no
//! panic path (an index check, an `unwrap`, an assertion, an overflow check, in this
//! crate or in any dependency) survives optimisation; otherwise the linker names the
//! missing symbol. `firmware/no-panic` runs it, with a positive control
//! (`panic-control`) that must fail.

// Calling a foreign function is `unsafe`; this one is never defined, so the call is
// never executed: a build that contains it does not link.
#![allow(unsafe_code)]

use core::panic::PanicInfo;

unsafe extern "C" {
    /// Defined nowhere on purpose (see the module note).
    fn vip_firmware_panic_is_reachable() -> !;
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    // SAFETY: never runs; a binary in which this is reachable fails to link.
    unsafe { vip_firmware_panic_is_reachable() }
}

/// The positive control: an out-of-bounds check the optimiser cannot decide at build
/// time (the index comes from SysTick's current value), so its panic path stays.
#[cfg(feature = "panic-control")]
#[inline(never)]
pub fn control() -> u32 {
    let table = [1u32, 2, 3, 4];
    let i = cortex_m::peripheral::SYST::get_current() as usize;
    #[allow(clippy::indexing_slicing)]
    table[i]
}
