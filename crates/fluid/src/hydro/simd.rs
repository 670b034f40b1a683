//! Run-time dispatch of the hot passes to copies compiled for AVX2+FMA (see "SIMD" in
//! [`super`]). The copies are the same source: each wrapper below calls the
//! `#[inline(always)]` pass, which is then compiled with the wrapper's target features.

/// Runs the pass `$body(args)` (in scope at the call site) in its AVX2+FMA copy in [`avx2`]
/// when `$avx2`, else in the baseline copy.
macro_rules! dispatch {
    ($avx2:expr, $body:ident ( $($arg:expr),* $(,)? )) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if $avx2 {
                // SAFETY: the CPU supports AVX2 and FMA (`$avx2` comes from `detect_avx2`).
                unsafe { $crate::hydro::simd::avx2::$body($($arg),*) }
            } else {
                $body($($arg),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $body($($arg),*)
        }
    }};
}

/// Whether the CPU has AVX2 and FMA.
pub(super) fn detect_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// AVX2+FMA copies of the hot passes. Each is `unsafe` only for its target features: the
/// caller must have checked them ([`detect_avx2`]); the passes themselves are safe.
#[cfg(target_arch = "x86_64")]
pub(super) mod avx2 {
    use super::super::kernel::ChunkScratch;
    use super::super::{Ctx, SlabStats};
    use crate::grid::Grid;
    use crate::state::Sources;
    use crate::util::Ptr;
    use crate::NVAR;

    /// `prim::prim_slab` with AVX2+FMA. Safety: the CPU must have them.
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::hydro) unsafe fn prim_slab(
        grid: &Grid,
        gamma: f64,
        w: [f64; 3],
        u: &[Vec<f64>; NVAR],
        wp: [Ptr<'_>; NVAR],
        k: usize,
        tmp: &mut [f64],
    ) -> SlabStats {
        super::super::prim::prim_slab(grid, gamma, w, u, wp, k, tmp)
    }

    /// `final_pass::final_slab` with AVX2+FMA. Safety: the CPU must have them.
    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::hydro) unsafe fn final_slab(
        grid: &Grid,
        gamma: f64,
        dt: f64,
        g: [f64; 3],
        gravity: bool,
        centred: bool,
        src: Option<&Sources>,
        u: [Ptr<'_>; NVAR],
        wp: [&[f64]; NVAR],
        k: usize,
        tmp: &mut [f64],
    ) -> SlabStats {
        super::super::final_pass::final_slab(
            grid, gamma, dt, g, gravity, centred, src, u, wp, k, tmp,
        )
    }

    /// `kernel::chunk_kernel` with AVX2+FMA. Safety: the CPU must have them.
    #[target_feature(enable = "avx2,fma")]
    pub(in crate::hydro) unsafe fn chunk_kernel(
        ctx: &Ctx<'_>,
        g: [f64; 3],
        hancock: bool,
        cs: &mut ChunkScratch,
        k0: usize,
        k1: usize,
    ) {
        super::super::kernel::chunk_kernel(ctx, g, hancock, cs, k0, k1)
    }
}
