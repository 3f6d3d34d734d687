//! Stack high-water mark by painting: fill the free stack below the current stack
//! pointer with a pattern, run, then find the lowest word that changed.
//!
//! The stack grows down from `_stack_start` (the top of RAM) towards `_stack_end`
//! (the end of `.bss`/`.uninit`), both defined by cortex-m-rt's `link.x`. Only the
//! `PAINT_BYTES` below the stack pointer are painted, which bounds the time the paint
//! and the scan take; a use deeper than that reads as "at least" the painted depth.

// Reading and writing memory below the stack pointer needs raw pointers: the region is
// outside every Rust object (nothing lives below the stack pointer on a single-stack,
// interrupt-free program), word-aligned and inside RAM (checked against the linker's
// bounds before any access).
#![allow(unsafe_code)]

use core::ptr;

const PATTERN: u32 = 0xC0DE_5AFE;
/// How much of the free stack is painted, bytes.
pub const PAINT_BYTES: usize = 64 * 1024;
/// Left untouched just below the painting function's own stack pointer, bytes.
const MARGIN: usize = 64;

unsafe extern "C" {
    static _stack_start: u32;
    static _stack_end: u32;
}

fn top() -> usize {
    // Only the address of the linker symbol is taken, never its value.
    ptr::addr_of!(_stack_start) as usize
}

fn floor() -> usize {
    ptr::addr_of!(_stack_end) as usize
}

/// The painted region `[lo, hi)`.
#[derive(Clone, Copy)]
pub struct Painted {
    lo: usize,
    hi: usize,
}

/// Paints up to [`PAINT_BYTES`] below the current stack pointer.
#[inline(never)]
pub fn paint() -> Painted {
    let sp = cortex_m::register::msp::read() as usize;
    let hi = (sp.saturating_sub(MARGIN)) & !3;
    let lo = hi.saturating_sub(PAINT_BYTES).max((floor() + 3) & !3);
    let mut a = lo;
    while a < hi {
        // SAFETY: `a` is word-aligned, in `[_stack_end, sp - MARGIN)`: RAM that no live
        // object occupies (see the module note).
        unsafe { ptr::write_volatile(a as *mut u32, PATTERN) };
        a += 4;
    }
    Painted { lo, hi }
}

impl Painted {
    /// Bytes of stack used since the reset, from the top of the stack to the lowest
    /// word that no longer holds the pattern (`None`: the whole painted region was
    /// used: at least [`Painted::capacity_bytes`]).
    pub fn high_water_bytes(&self) -> Option<usize> {
        let mut a = self.lo;
        while a < self.hi {
            // SAFETY: the same region `paint` wrote, word-aligned, inside RAM.
            if unsafe { ptr::read_volatile(a as *const u32) } != PATTERN {
                return if a == self.lo { None } else { Some(top() - a) };
            }
            a += 4;
        }
        Some(top() - self.hi)
    }

    /// The depth from the top of the stack that the painting can measure, bytes.
    pub fn capacity_bytes(&self) -> usize {
        top() - self.lo
    }
}
