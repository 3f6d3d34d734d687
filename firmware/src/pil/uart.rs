//! UART0 of `mps2-an386` (an ARM CMSDK APB UART at `0x4000_4000`), polled: the board's
//! side of the processor-in-the-loop link. The only `unsafe` of the PIL firmware lives
//! here, in two one-line volatile accessors.
//!
//! Registers (CMSDK APB UART, as QEMU models it: `hw/char/cmsdk-apb-uart.c`):
//!
//! ```text
//!   +0x00 DATA     read: the received byte (clears RX full); write: send a byte
//!   +0x04 STATE    bit 0 TX buffer full, bit 1 RX buffer full (bits 2, 3 overruns, write 1 to clear)
//!   +0x08 CTRL     bit 0 TX enable, bit 1 RX enable, bit 3 RX interrupt enable
//!   +0x0C INTSTATUS bit 1 RX interrupt (write 1 to clear)
//!   +0x10 BAUDDIV  baud divider (QEMU wants at least 16; it does not pace bytes by it)
//! ```
//!
//! Its RX interrupt is IRQ 0 of the NVIC (`hw/arm/mps2.c`). The receiver waits for a byte
//! with `wfi`, the RX interrupt enabled in the UART and the NVIC but masked by PRIMASK:
//! a pending interrupt wakes `wfi` without being taken, so no handler is needed. Sleeping
//! rather than polling matters under QEMU: a polling core keeps the emulator's lock for a
//! whole slice of 65 536 instructions before the emulator delivers the next byte (one
//! byte per slice: about 200 us a byte here), a sleeping one hands it over at once. The
//! flight software's step runs between frames and the instruction count brackets the step
//! alone, so waiting costs nothing that is measured.

use core::sync::atomic::{AtomicBool, Ordering};

const BASE: usize = 0x4000_4000;
const DATA: usize = BASE;
const STATE: usize = BASE + 0x04;
const CTRL: usize = BASE + 0x08;
const INTSTATUS: usize = BASE + 0x0C;
const BAUDDIV: usize = BASE + 0x10;
/// NVIC interrupt set-enable and clear-pending registers of IRQs 0 to 31.
const NVIC_ISER0: usize = 0xE000_E100;
const NVIC_ICPR0: usize = 0xE000_E280;
/// UART0's RX interrupt, as an NVIC bit (IRQ 0).
const UART0_RX_IRQ_BIT: u32 = 1 << 0;

const STATE_TX_FULL: u32 = 1 << 0;
const STATE_RX_FULL: u32 = 1 << 1;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;
const CTRL_RX_INT_EN: u32 = 1 << 3;
const INT_RX: u32 = 1 << 1;
/// The smallest divider QEMU accepts (25 MHz / 16; the model does not pace by it).
const BAUD_DIVIDER: u32 = 16;

static TAKEN: AtomicBool = AtomicBool::new(false);

fn read(addr: usize) -> u32 {
    // SAFETY: `addr` is one of the register addresses above (UART0's, the NVIC's): a
    // 4-byte aligned, always mapped device register of this board; a volatile read has no
    // other effect than the device's (DATA: clears RX full), which only this module's
    // owner relies on.
    #[allow(unsafe_code)]
    unsafe {
        core::ptr::read_volatile(addr as *const u32)
    }
}

fn write(addr: usize, value: u32) {
    // SAFETY: as in `read`; the registers written (DATA, CTRL, INTSTATUS, BAUDDIV, the
    // NVIC's set-enable and clear-pending of IRQ 0 alone) take these values, and only the
    // single `Uart` (see `take`) writes them. Enabling IRQ 0 cannot run a handler:
    // `take` masks every interrupt with PRIMASK first, and nothing unmasks it.
    #[allow(unsafe_code)]
    unsafe {
        core::ptr::write_volatile(addr as *mut u32, value)
    }
}

/// UART0, owned: at most one exists.
pub struct Uart {
    _private: (),
}

impl Uart {
    /// UART0 with transmitter, receiver and RX wake-up enabled (every interrupt masked);
    /// `None` if it was taken already.
    pub fn take() -> Option<Self> {
        if TAKEN.swap(true, Ordering::AcqRel) {
            return None;
        }
        cortex_m::interrupt::disable();
        write(BAUDDIV, BAUD_DIVIDER);
        write(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_INT_EN);
        write(NVIC_ISER0, UART0_RX_IRQ_BIT);
        Some(Self { _private: () })
    }

    /// Sends one byte (waits while the transmit buffer is full).
    pub fn write_byte(&mut self, b: u8) {
        while read(STATE) & STATE_TX_FULL != 0 {}
        write(DATA, u32::from(b));
    }

    /// Sends `bytes`.
    pub fn write_all(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_byte(b);
        }
    }

    /// The next received byte (sleeps until it comes).
    pub fn read_byte(&mut self) -> u8 {
        loop {
            // Clear the wake-up first, then look: a byte that arrives after the look
            // leaves the interrupt pending, and `wfi` returns at once.
            write(INTSTATUS, INT_RX);
            write(NVIC_ICPR0, UART0_RX_IRQ_BIT);
            if read(STATE) & STATE_RX_FULL != 0 {
                return (read(DATA) & 0xFF) as u8;
            }
            cortex_m::asm::wfi();
        }
    }
}
