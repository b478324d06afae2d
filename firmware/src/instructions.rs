//! Instruction counts under QEMU's deterministic instruction counting (`-icount shift=0`),
//! measured with SysTick.
//!
//! With `-icount shift=0` QEMU advances its virtual clock by 2^0 = 1 ns per executed
//! guest instruction; SysTick, clocked by the core clock (CLKSOURCE = 1), counts the
//! virtual clock. On `mps2-an386` the core clock is 25 MHz, so one tick should be
//! 1 ns⁻¹ / 25 MHz = 40 instructions, the same on every run. Rather than trusting that,
//! [`InstructionCounter::calibrate`] measures it on two counted loops of known length:
//!
//! ```text
//! instructions per tick = (I₂ − I₁) / (T₂ − T₁)
//! ```
//!
//! where Iₖ = 10 nₖ is the instruction count of the loop `8 × nop; subs; bne` run nₖ
//! times and Tₖ its measured ticks (the difference cancels the fixed cost of the
//! measurement). A measured closure then costs
//! `(T − T₀) · (I₂ − I₁) / (T₂ − T₁)` instructions, where T₀ are the ticks of an empty
//! closure. The resolution is one tick (about 40 instructions on mps2-an386): a count is
//! exact to ±1 tick, and repeatable, because the emulation is deterministic.
//!
//! SysTick runs free: reload 0xFF_FFFF (2^24 ticks per period, a down-counter), its
//! exception enabled (TICKINT) and counting the periods in [`WRAPS`], so measurements
//! longer than one period (about 6.7 · 10^8 instructions at 40 per tick) stay right. The
//! counter is read as (wraps, current value) with interrupts masked, adding the period
//! whose exception is pending but not yet taken (ICSR.PENDSTSET).
//!
//! On real hardware SysTick counts core cycles instead, so the same code measures
//! cycles (wait states and pipeline effects included) rather than instructions.
use core::arch::asm;
use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicU32, Ordering};

/// SysTick control and status register.
const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
/// SysTick reload value register.
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
/// SysTick current value register (a write clears it and COUNTFLAG).
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;
/// Interrupt control and state register (bit 26: SysTick exception pending).
const SCB_ICSR: *const u32 = 0xE000_ED04 as *const u32;
const CSR_ENABLE: u32 = 1 << 0;
const CSR_TICKINT: u32 = 1 << 1;
const CSR_CLKSOURCE_CORE: u32 = 1 << 2;
const ICSR_PENDSTSET: u32 = 1 << 26;
/// Largest reload value (SysTick is 24 bits wide).
const RELOAD: u32 = 0x00FF_FFFF;
/// Ticks per SysTick period.
const PERIOD_TICKS: u64 = RELOAD as u64 + 1;

/// SysTick periods completed since [`start`], counted by [`systick_handler`].
static WRAPS: AtomicU32 = AtomicU32::new(0);

/// The SysTick exception handler (vector 15 in `rt`): one more period.
pub extern "C" fn systick_handler() {
    WRAPS.fetch_add(1, Ordering::Relaxed);
}

/// Start SysTick free-running on the core clock with reload 0xFF_FFFF and its wrap
/// exception enabled.
pub fn start() {
    // SAFETY: the SysTick registers exist on every ARMv7-M core; nothing else uses them.
    unsafe {
        write_volatile(SYST_CSR, 0);
        write_volatile(SYST_RVR, RELOAD);
        write_volatile(SYST_CVR, 0);
    }
    WRAPS.store(0, Ordering::Relaxed);
    // SAFETY: as above.
    unsafe { write_volatile(SYST_CSR, CSR_ENABLE | CSR_TICKINT | CSR_CLKSOURCE_CORE) };
}

/// Ticks since [`start`] (monotonic).
#[inline(always)]
pub fn now_ticks() -> u64 {
    let primask: u32;
    // SAFETY: reads PRIMASK and masks interrupts; restored below.
    unsafe { asm!("mrs {}, primask", "cpsid i", out(reg) primask, options(nomem, nostack)) };
    let wraps = WRAPS.load(Ordering::Relaxed);
    // SAFETY: SysTick and SCB registers, read only.
    let (current, pending) = unsafe {
        (
            read_volatile(SYST_CVR) & RELOAD,
            read_volatile(SCB_ICSR) & ICSR_PENDSTSET != 0,
        )
    };
    if primask & 1 == 0 {
        // SAFETY: interrupts were enabled before this function.
        unsafe { asm!("cpsie i", options(nomem, nostack)) };
    }
    // A pending wrap whose exception is not yet taken: the counter has reloaded (it is
    // then near the top of its range), the period is not yet in WRAPS.
    let extra = u64::from(pending && current > RELOAD / 2);
    (u64::from(wraps) + extra) * PERIOD_TICKS + u64::from(RELOAD - current)
}

/// Run `f`, returning its result and the SysTick ticks it took (including the fixed
/// cost of the measurement itself, a fraction of a tick).
#[inline(never)]
pub fn ticks<R>(f: impl FnOnce() -> R) -> (R, u64) {
    wait_for_tick_edge();
    let t0 = now_ticks();
    let r = call(f);
    let t1 = now_ticks();
    (r, t1.saturating_sub(t0))
}

/// Return just after SysTick's counter has changed, so that a measurement starts at
/// (nearly) the same phase of a tick every time and repeats give the same ticks.
#[inline(always)]
fn wait_for_tick_edge() {
    // SAFETY: SysTick register, read only.
    let c0 = unsafe { read_volatile(SYST_CVR) };
    // SAFETY: as above.
    while unsafe { read_volatile(SYST_CVR) } == c0 {}
}

/// A call that the compiler cannot inline, so `f`'s work cannot move across the timer
/// reads around it.
#[inline(never)]
fn call<R>(f: impl FnOnce() -> R) -> R {
    core::hint::black_box(f())
}

/// `8 × nop; subs; bne` run `n` times (n ≥ 1): exactly 10 n instructions (plus the call
/// and return).
#[inline(never)]
pub fn counted_loop(n: u32) {
    // SAFETY: only `n`'s register and the flags change.
    unsafe {
        asm!(
            "2:",
            "nop", "nop", "nop", "nop", "nop", "nop", "nop", "nop",
            "subs {n}, {n}, #1",
            "bne 2b",
            n = inout(reg) n.max(1) => _,
            options(nomem, nostack),
        );
    }
}

/// Loop counts of the two calibration runs: 10⁵ and 1.1 · 10⁶ instructions.
const CALIBRATION_LOOPS: [u32; 2] = [10_000, 110_000];
/// Instructions per pass of [`counted_loop`].
const INSTRUCTIONS_PER_LOOP: u64 = 10;

/// Why calibration failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationError {
    /// SysTick did not advance over the longer loop (not running, or no core clock).
    TimerStopped,
    /// Repeating a calibration run gave ticks more than one tick apart (not a
    /// deterministic clock: QEMU without `-icount`, or hardware with caches or
    /// interrupts).
    NotDeterministic { first_ticks: u64, repeat_ticks: u64 },
}

/// SysTick ticks turned into instructions, calibrated on a counted loop.
#[derive(Clone, Copy, Debug)]
pub struct InstructionCounter {
    /// Instructions of the calibration difference (I₂ − I₁).
    pub calibration_instructions: u64,
    /// Its ticks (T₂ − T₁).
    pub calibration_ticks: u64,
    /// Ticks of measuring an empty closure (T₀), subtracted from every measurement.
    pub overhead_ticks: u64,
}

impl InstructionCounter {
    /// Start SysTick ([`start`]) and calibrate against the counted loop; every run is
    /// done twice and must agree to one tick (the resolution; the smaller is kept).
    pub fn calibrate() -> Result<Self, CalibrationError> {
        start();
        let mut loop_ticks = [0_u64; 2];
        for (t, &n) in loop_ticks.iter_mut().zip(&CALIBRATION_LOOPS) {
            *t = repeatable(|| ticks(|| counted_loop(core::hint::black_box(n))).1)?;
        }
        let overhead_ticks = repeatable(|| ticks(|| ()).1)?;
        let calibration_ticks = loop_ticks[1].saturating_sub(loop_ticks[0]);
        if calibration_ticks == 0 {
            return Err(CalibrationError::TimerStopped);
        }
        let loops = u64::from(CALIBRATION_LOOPS[1] - CALIBRATION_LOOPS[0]);
        Ok(Self {
            calibration_instructions: loops * INSTRUCTIONS_PER_LOOP,
            calibration_ticks,
            overhead_ticks,
        })
    }

    /// Instructions per tick, times 1000 (rounded).
    pub fn milli_instructions_per_tick(&self) -> u64 {
        (self.calibration_instructions * 1000 + self.calibration_ticks / 2) / self.calibration_ticks
    }

    /// Instructions of `ticks` measured ticks, the measurement's own cost removed
    /// (rounded to the nearest instruction).
    pub fn instructions(&self, ticks: u64) -> u64 {
        let net = ticks.saturating_sub(self.overhead_ticks);
        (net * self.calibration_instructions + self.calibration_ticks / 2) / self.calibration_ticks
    }

    /// Resolution of [`Self::measure`]: the instructions of one tick (rounded up).
    pub fn resolution_instructions(&self) -> u64 {
        self.calibration_instructions
            .div_ceil(self.calibration_ticks)
    }

    /// Run `f` and count its instructions (±1 tick, see the module header).
    pub fn measure<R>(&self, f: impl FnOnce() -> R) -> (R, u64) {
        let (r, t) = ticks(f);
        (r, self.instructions(t))
    }
}

/// `run()` twice; the smaller value if both agree to one tick.
fn repeatable(mut run: impl FnMut() -> u64) -> Result<u64, CalibrationError> {
    let first_ticks = run();
    let repeat_ticks = run();
    if first_ticks.abs_diff(repeat_ticks) <= 1 {
        Ok(first_ticks.min(repeat_ticks))
    } else {
        Err(CalibrationError::NotDeterministic {
            first_ticks,
            repeat_ticks,
        })
    }
}
