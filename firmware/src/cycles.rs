//! Instruction counting with SysTick (QEMU's `-icount shift=0`
//! retires one instruction per nanosecond of virtual time, and `mps2-an386`'s SysTick
//! runs on the 25 MHz core clock of that virtual time: one SysTick count is 40
//! instructions). The 24-bit down-counter wraps after 671 M instructions, far above one
//! step. Resolution: 40 instructions per reading.

use cortex_m::peripheral::SYST;
use cortex_m::peripheral::syst::SystClkSource;

/// Instructions per SysTick count under `-icount shift=0` on `mps2-an386`.
pub const INSTRUCTIONS_PER_COUNT: u32 = 40;
const MASK: u32 = 0x00FF_FFFF;

/// SysTick free-running from the core clock.
pub struct Clock {
    _syst: SYST,
}

impl Clock {
    /// Starts SysTick: core clock, full 24-bit reload, no interrupt.
    pub fn start(mut syst: SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(MASK);
        syst.clear_current();
        syst.enable_counter();
        Self { _syst: syst }
    }

    /// The counter now (counts down).
    #[inline(always)]
    pub fn now(&self) -> u32 {
        SYST::get_current()
    }

    /// Instructions between two readings `start` and `end` (in that order).
    pub fn instructions(start: u32, end: u32) -> u32 {
        (start.wrapping_sub(end) & MASK) * INSTRUCTIONS_PER_COUNT
    }
}
