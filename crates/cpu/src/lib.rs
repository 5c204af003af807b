//! The instruction-set levels of cablespace's hot paths.
//!
//! A few kernels (the search's block walk, the n = 8 full solve, the equilibrium mode's
//! lane evaluation and regularity test) are compiled more than once: for the x86-64
//! baseline, for AVX2, and some for AVX-512. The CPU picks at run time, so one binary runs
//! everywhere. Every copy runs the same operations in the same order (Rust never fuses or
//! reorders floating-point arithmetic, and the copies are the same source), so the results
//! are the same bit for bit whatever the level: the tests run each level this CPU has and
//! compare.
//!
//! The pattern at each kernel: a public function asks [`Level::detected`] (or takes a
//! [`Level`] for the tests), and calls a `#[target_feature]` copy of an `#[inline(always)]`
//! body. A level above [`Level::detected`] is never run: [`Level::clamp`] lowers it.
#![deny(missing_docs)]

use std::sync::atomic::{AtomicU8, Ordering};

/// An instruction-set level, in increasing order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Level {
    /// The x86-64 baseline (SSE2), or any other architecture.
    Portable,
    /// AVX2 (4-wide `f64` vectors).
    Avx2,
    /// AVX-512 F, VL, DQ, BW and CD with AVX2 (8-wide vectors and mask registers): the
    /// copies enable `avx512f,avx512vl,avx512dq,avx512bw,avx512cd,avx2`, what
    /// [`Level::detected`] checks.
    Avx512,
}

/// The environment variable that caps the level (`CABLESPACE_CPU=avx2` runs the AVX2 copies
/// on an AVX-512 CPU; for measurements and for reproducing a run of another machine's
/// level: the results are the same at every level). Read once, at the first detection
/// ([`Level::cap`]).
pub const CAP_VAR: &str = "CABLESPACE_CPU";

/// 0: not detected yet; otherwise 1 + the level.
static DETECTED: AtomicU8 = AtomicU8::new(0);

impl Level {
    /// Every level, lowest first.
    pub const ALL: [Level; 3] = [Level::Portable, Level::Avx2, Level::Avx512];

    /// The highest level this CPU runs (detected once, then read from a static).
    #[inline]
    pub fn detected() -> Level {
        match DETECTED.load(Ordering::Relaxed) {
            1 => Level::Portable,
            2 => Level::Avx2,
            3 => Level::Avx512,
            _ => {
                let l = Level::detect();
                DETECTED.store(l as u8 + 1, Ordering::Relaxed);
                l
            }
        }
    }

    /// What the CPU has, capped by the environment variable [`CAP_VAR`] when it names a
    /// level (`portable`, `avx2`, `avx512`; the library ignores anything else).
    fn detect() -> Level {
        let cpu = Level::of_cpu();
        match Level::cap() {
            Ok(Some(cap)) => cap.min(cpu),
            _ => cpu,
        }
    }

    /// The cap that [`CAP_VAR`] sets: `Ok(None)` when it is unset or empty, an error naming
    /// the variable and the accepted values when it names no level. The library ignores a
    /// bad value (the results are the same at every level); the command line refuses it,
    /// so that a measurement never runs at a level it did not ask for.
    pub fn cap() -> Result<Option<Level>, String> {
        let bad = |v: &dyn std::fmt::Debug| {
            format!("{CAP_VAR}={v:?}: not a level (portable, avx2 or avx512)")
        };
        match std::env::var(CAP_VAR) {
            Err(std::env::VarError::NotPresent) => Ok(None),
            Err(std::env::VarError::NotUnicode(v)) => Err(bad(&v)),
            Ok(v) if v.trim().is_empty() => Ok(None),
            Ok(v) => Level::parse(&v).map(Some).ok_or_else(|| bad(&v)),
        }
    }

    /// The level named `name` (`portable`, `avx2`, `avx512`).
    pub fn parse(name: &str) -> Option<Level> {
        Level::ALL.into_iter().find(|l| l.name() == name.trim())
    }

    fn of_cpu() -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx512f")
                && has!("avx512vl")
                && has!("avx512dq")
                && has!("avx512bw")
                && has!("avx512cd")
                && has!("avx2")
            {
                return Level::Avx512;
            }
            if has!("avx2") {
                return Level::Avx2;
            }
        }
        Level::Portable
    }

    /// `self`, lowered to what this CPU runs.
    #[inline]
    pub fn clamp(self) -> Level {
        self.min(Level::detected())
    }

    /// The levels this CPU runs, lowest first (what the tests compare).
    pub fn available() -> Vec<Level> {
        Level::ALL
            .into_iter()
            .filter(|&l| l <= Level::detected())
            .collect()
    }

    /// The level's name: `portable`, `avx2` or `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Level::Portable => "portable",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::Level;

    /// The detected level is stable, the portable level always runs, and no level above
    /// the detected one is ever handed out.
    #[test]
    fn levels_are_ordered_and_clamped() {
        let d = Level::detected();
        assert_eq!(Level::detected(), d);
        assert_eq!(Level::available().first(), Some(&Level::Portable));
        assert_eq!(Level::available().last(), Some(&d));
        for l in Level::ALL {
            assert!(l.clamp() <= d);
            assert_eq!(l.clamp(), l.min(d));
        }
        assert!(Level::Portable < Level::Avx2 && Level::Avx2 < Level::Avx512);
        assert_eq!(Level::Avx512.to_string(), "avx512");
        for l in Level::ALL {
            assert_eq!(Level::parse(l.name()), Some(l));
        }
        assert_eq!(Level::parse("sse9"), None);
    }
}
