//! The hot loops (plant integration, controller samples) compiled a second time for the AVX
//! instruction set and chosen at run time when the processor has it.
//!
//! Why: x86-64's baseline SSE2 encodes arithmetic with two operands, so nearly every
//! operation of the model code needs a register copy first; AVX's three-operand encoding does
//! not (a third fewer instructions in a derivative evaluation). The operations themselves are
//! the same IEEE-754 double operations in the same order — Rust never contracts `a·b + c` into
//! a fused multiply-add on its own, and floating-point reductions are not reassociated — so
//! both paths give bit-identical results (tested in `tests/closed_loop_integrator.rs` and in
//! `simulation::plant`'s unit tests). Without AVX (or on other architectures) the baseline code
//! runs; it costs about a fifth more instructions (plant step 7,674 against 6,741, closed-loop
//! sample 5,668 against 4,756, measured by disabling the detection).

/// Which compilation of the hot loops runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// The baseline instruction set of the target (SSE2 on x86-64).
    Baseline,
    /// AVX where the processor has it, else the baseline.
    Detected,
}

/// Whether the processor has AVX (detected once by the standard library, then a load).
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn has_avx() -> bool {
    std::arch::is_x86_feature_detected!("avx")
}
