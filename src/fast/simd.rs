//! The loop builds of the fast path: each vectorised loop in a baseline and an AVX2 build
//! (chosen once per engine from the CPU, [`super::team::avx2_available`]), and the select
//! helpers that keep the loops free of branches.
//!
//! Every `if` on a per-item value in the loops is a select of two values both computed, so the
//! loops have no branches; each value is the twin's expression, operand for operand. Neither
//! build contracts a multiply and an add into an FMA (Rust never does unless asked, and the AVX2
//! build does not enable the FMA feature).

use crate::base::real::Real;

/// Declares the loop `$body` in two builds that are never inlined — the target's baseline and
/// AVX2 — each with every array its own slice argument: LLVM knows that distinct `&mut` slice
/// arguments do not alias, and vectorises without run-time overlap checks (of which these loops
/// would need more than it inserts).
macro_rules! versions {
    (fn $body:ident => $base:ident, $avx2:ident <$($g:ident : $b:path),*> ($($a:ident : $t:ty),* $(,)?) -> $r:ty) => {
        #[inline(never)]
        #[allow(clippy::too_many_arguments)]
        fn $base<$($g: $b),*>($($a: $t),*) -> $r {
            $body::<$($g),*>($($a),*)
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        #[inline(never)]
        #[allow(clippy::too_many_arguments)]
        unsafe fn $avx2<$($g: $b),*>($($a: $t),*) -> $r {
            $body::<$($g),*>($($a),*)
        }
    };
    // The same with one const parameter after the type parameters.
    (fn $body:ident => $base:ident, $avx2:ident <$($g:ident : $b:path),* ; const $c:ident> ($($a:ident : $t:ty),* $(,)?) -> $r:ty) => {
        #[inline(never)]
        #[allow(clippy::too_many_arguments)]
        fn $base<$($g: $b),*, const $c: usize>($($a: $t),*) -> $r {
            $body::<$($g),*, $c>($($a),*)
        }
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        #[inline(never)]
        #[allow(clippy::too_many_arguments)]
        unsafe fn $avx2<$($g: $b),*, const $c: usize>($($a: $t),*) -> $r {
            $body::<$($g),*, $c>($($a),*)
        }
    };
}

/// Calls the AVX2 build of a loop where `$avx2` (the CPU has it), else the baseline build.
macro_rules! call {
    ($avx2:expr, $base:ident, $v:ident, ($($x:expr),* $(,)?)) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if $avx2 {
                // SAFETY: `avx2` is set only where the CPU has AVX2 (`team::avx2_available`).
                unsafe { $v($($x),*) }
            } else {
                $base($($x),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = $avx2;
            $base($($x),*)
        }
    }};
}

pub(crate) use {call, versions};

/// The twin's `Real::max(x, 0)`: `x` if `x > 0`, else 0.
#[inline(always)]
pub(crate) fn pos<T: Real>(x: T) -> T {
    if x > T::ZERO {
        x
    } else {
        T::ZERO
    }
}

#[inline(always)]
pub(crate) fn sel<T: Copy>(c: bool, a: T, b: T) -> T {
    if c {
        a
    } else {
        b
    }
}
