//! Counting instructions with SysTick. Under `qemu-system-arm -icount shift=0` the virtual
//! clock advances 1 ns per instruction and SysTick counts the CPU clock (25 MHz on the
//! mps2-an500), so one tick is 40 instructions; the ratio is measured at start-up on a loop of
//! known length rather than assumed, and the cost of reading the counter is measured and
//! subtracted. Per-step sums of 40-instruction ticks average out over thousands of steps.

use cortex_m::peripheral::{SYST, syst::SystClkSource};

/// SysTick as an instruction counter.
pub struct InsnCounter {
    insns_per_tick: f64,
    overhead_ticks: f64,
}

const MASK: u32 = 0x00FF_FFFF;

impl InsnCounter {
    /// Starts SysTick free-running and calibrates it.
    pub fn start(syst: &mut SYST) -> Self {
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(MASK);
        syst.clear_current();
        syst.enable_counter();
        // a loop of exactly 2 instructions per iteration (subs, bne), 2e6 in all
        let iterations: u32 = 1_000_000;
        let a = Self::now();
        // SAFETY: a counted loop on one scratch register, no memory access.
        unsafe {
            core::arch::asm!(
                "1:",
                "subs {0}, {0}, #1",
                "bne 1b",
                inout(reg) iterations => _,
                options(nomem, nostack),
            );
        }
        let b = Self::now();
        let ticks = Self::elapsed(a, b) as f64;
        let insns_per_tick = 2.0 * iterations as f64 / ticks;
        // reading the counter twice in a row, many times
        let mut total = 0u64;
        let reps = 20_000;
        for _ in 0..reps {
            let a = Self::now();
            let b = Self::now();
            total += Self::elapsed(a, b) as u64;
        }
        Self {
            insns_per_tick,
            overhead_ticks: total as f64 / reps as f64,
        }
    }

    /// The counter now (counts down).
    #[inline(always)]
    pub fn now() -> u32 {
        SYST::get_current()
    }

    /// Ticks from `a` to `b` (two readings of [`InsnCounter::now`], less than 2^24 ticks apart).
    #[inline(always)]
    pub fn elapsed(a: u32, b: u32) -> u32 {
        a.wrapping_sub(b) & MASK
    }

    /// Mean instructions of `intervals` intervals that summed `ticks`, less the counter's own.
    pub fn insns(&self, ticks: u64, intervals: u64) -> f64 {
        let mean = ticks as f64 / intervals.max(1) as f64 - self.overhead_ticks;
        mean * self.insns_per_tick
    }
}
