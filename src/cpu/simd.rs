//! The SIMD instructions the CPU traversals run on, chosen once at run time.
//!
//! The packet and eight-wide traversals are written once over `fearless_simd`'s `f32x8`
//! and compiled twice on x86-64: for AVX2, where an `f32x8` is one register, and for the
//! SSE2 baseline every x86-64 processor has, where it is two. The processor's best is
//! used unless `SPECULA_SIMD=baseline` asks for the build's baseline (SSE2, unless the
//! build targets a newer processor with `-C target-cpu`), to measure what AVX2 brings or
//! to rule it out. Both give the same hits bit for bit: the lanes do the same
//! IEEE operations in the same order, and nothing is fused.

use std::sync::OnceLock;

pub use fearless_simd::Level;

/// The level the CPU backend uses (see the module documentation).
pub fn level() -> Level {
    static LEVEL: OnceLock<Level> = OnceLock::new();
    *LEVEL.get_or_init(|| match std::env::var("SPECULA_SIMD").as_deref() {
        Ok("baseline") => Level::baseline(),
        Ok("best") | Err(_) => Level::new(),
        Ok(other) => {
            eprintln!("warning: SPECULA_SIMD={other} is not 'baseline' or 'best'; using the best");
            Level::new()
        }
    })
}

/// Every level the traversals are compiled for that this processor runs, best first.
#[cfg(test)]
pub fn levels() -> Vec<Level> {
    let mut levels = vec![Level::new()];
    if name(Level::baseline()) != name(levels[0]) {
        levels.push(Level::baseline());
    }
    levels
}

/// The instruction set a level runs the traversals on, for reports.
pub fn name(level: Level) -> &'static str {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    {
        if level.as_avx2().is_some() {
            "avx2"
        } else {
            "sse2"
        }
    }
    #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
    {
        if level.is_fallback() {
            "scalar"
        } else {
            "simd"
        }
    }
}

/// Runs `$body` with `$simd` bound to the SIMD token of `$level`, compiled with that
/// level's target features. On x86-64 only two levels are compiled, AVX2 and SSE2, to
/// keep the build small; elsewhere `fearless_simd::dispatch!` picks among its own.
/// Everything `$body` calls on the hot path must be `#[inline(always)]` so that it is
/// compiled inside the target-feature context.
macro_rules! dispatch {
    ($level:expr, $simd:ident => $body:expr) => {{
        #[cfg(target_arch = "x86_64")]
        {
            use fearless_simd::Simd as _;
            let level: $crate::cpu::simd::Level = $level;
            match level.as_avx2() {
                Some($simd) => $simd.vectorize(
                    #[inline(always)]
                    || $body,
                ),
                None => {
                    let $simd = level
                        .as_sse2()
                        .expect("every x86-64 processor has SSE2");
                    $simd.vectorize(
                        #[inline(always)]
                        || $body,
                    )
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            fearless_simd::dispatch!($level, $simd => $body)
        }
    }};
}

pub(crate) use dispatch;

/// `[f(0), f(1), f(2)]`, one element an axis. Written out on purpose: `array::map` and
/// `array::from_fn` are not always inlined, and SIMD code in a function that is not
/// inlined into the dispatched context loses its target features (every operation
/// becomes a call).
#[inline(always)]
pub(crate) fn axes<T>(mut f: impl FnMut(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}
