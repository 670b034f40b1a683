//! Tension-field wrinkling: the fabric law relaxed so that it carries no compression.
//!
//! # Model (Pipkin 1986; Roddeman et al. 1987; orthotropic as in Kang and Im 1997 and Raible
//! et al. 2005)
//! A wrinkled membrane's mean surface is shorter than its cloth: the elastic strain is
//! `Ee = E + P` with the wrinkling strain `P` positive semidefinite (wrinkles only take up
//! length). The relaxed energy is the least elastic energy over all wrinkling strains,
//!
//! `W_rel(E) = min_{P >= 0} W(E + P) = max_{S >= 0} [S : E - U(S)]`,
//!
//! with `W` the fabric law (any [`MembraneMaterial`]; the canopy's is the orthotropic one of
//! [`super::orthotropic`], paper eq. 22) and `U` its complementary energy. [`relaxed_stress`]
//! is this layer over any material: it tells the states apart and asks the material for its
//! wrinkled state ([`MembraneMaterial::wrinkled_state`]); what follows it is the orthotropic
//! fabric's ([`Compliance::wrinkled_state`]). Both problems are convex; their optimality conditions `S >= 0`, `P >= 0`, `S P = 0`
//! leave three states, told apart exactly by the mixed criterion (also for an orthotropic
//! fabric: the criterion has no gap once the wrinkled state below is solved exactly):
//! - **taut**: the smaller principal stress of `S(E)` is positive: `P = 0`, `S = S(E)`;
//! - **slack**: the larger principal strain of `E` is not positive: `P = -E`, `S = 0`, `W = 0`;
//! - **wrinkled** otherwise: `P = beta m m^T` and `S = sigma n n^T` with `sigma > 0`,
//!   `beta > 0`, `n = (cos th, sin th)` the tension direction in the warp/fill basis and `m` the
//!   in-plane normal to it (the wrinkles' crests run along `n`).
//!
//! # The wrinkled state
//! The elastic strain of the uniaxial stress `sigma n n^T` follows from the compliance
//! (`u = sin th cos th`, `v = cos 2 th`, `k = C^-1` of the linear part, `G = G12`):
//! `Ee11 = sigma (k11 c^2 + k12 s^2)`, `Ee22 = sigma (k12 c^2 + k22 s^2)`,
//! `2 Ee12 = sigma u / G + alpha (sigma u)^3`. Since `P n = 0`, `Ee` and `E` agree along `n`:
//!
//! - `G1 = n.Ee.n - n.E.n = sigma a(th) + alpha u^4 sigma^3 - E_nn = 0`,
//! - `G2 = n.Ee.m - n.E.m = sigma a'(th) / 4 + alpha u^3 v sigma^3 / 2 - E_nm = 0`,
//!
//! and `beta = m.Ee.m - E_mm`. Here `a(th) = 1 / E_th` is the uniaxial compliance in the
//! direction `th`,
//!
//! `1 / E_th = c^4 / E1 + (1 / G12 - 2 nu12 / E1) s^2 c^2 + s^4 / E2
//!          = A0 + A2 cos 2th + A4 cos 4th`,
//!
//! `A0 = (3 k11 + 3 k22 + 2 k12 + 1/G) / 8`, `A2 = (k11 - k22) / 2`,
//! `A4 = (k11 + k22 - 2 k12 - 1/G) / 8`. For a linear fabric `sigma = E_th E_nn`: the stress
//! is the uniaxial modulus in the tension direction times the strain along it, whatever the
//! lateral strain; that is what lets a strip in uniaxial tension settle.
//!
//! `G1` and `G2` are the stationarity conditions of `L(sigma, th) = sigma E_nn - U(sigma n n)`
//! (`dL/dsigma = -G1`, `dL/dth = -2 sigma G2`), and the wrinkled state is its maximum over
//! uniaxial tensions (the dual problem above restricted to rank one). With `sigma(th)` from
//! `G1`, Newton's method on `G2(th) = 0` starts from the major principal strain direction.
//! For linear shear `sigma = E_nn / a`, so it works on `N = 4 a G2 = E_nn a' - 4 a E_nm` with
//! `N' = E_nn a'' - 2 a' E_nm - 4 a (E_mm - E_nn)` (no division but the step's); with the
//! nonlinear shear `sigma` comes from the cubic `G1` (solved like the shear law) and the
//! derivative is the reduced one, `dG2/dth = J22 - J21 J12 / J11` (`J` the Jacobian of
//! `(G1, G2)` in `(sigma, th)`). Either is positive at the maximum. The iteration is
//! safeguarded: until a sign change brackets the maximum, steps go uphill and are at most
//! 0.35 rad; then they stay inside the bracket (bisection when Newton would leave it); a
//! direction without tension (`E_nn <= 0`) halves the step. The direction is turned by small
//! rotations with a Taylor sine and cosine. The answer is checked (`sigma > 0`, `beta >= 0`:
//! by convexity that makes it the unique optimum); if the solve failed, the best of 36
//! directions restarts it once. For the test fabrics (E2 ~ E1 / 2, G12 = 0.12 to 0.35 E1, with
//! and without nonlinear shear) that takes 3.6 to 4.2 evaluations per wrinkled triangle on
//! average, 4.2 for a weak-shear fabric (G12 = 0.012 E1), and the restart is never needed.
//!
//! An isotropic fabric with linear shear (`A2 = A4 = 0`, the default fabric) has `a' = 0`, so
//! `n` is the major principal strain direction and `sigma = E e1` in closed form: no
//! iteration, no trigonometry.
//!
//! # Energy and continuity
//! The wrinkled energy is `W(Ee) = sigma E_nn - U(sigma n n)`
//! `= sigma E_nn - sigma^2 a / 2 - alpha sigma^4 u^4 / 4`, the relaxed energy, and the stress
//! is its gradient. At the taut boundary `S(E)` itself is uniaxial, so `beta = 0` and the two
//! states agree; at the slack boundary `E_nn -> 0` and `sigma -> 0`. The stress is a Lipschitz
//! function of `E` with the fabric's largest modulus as constant (the gradient of an infimal
//! convolution of `W` with the cone's indicator), which the tests check.

use super::orthotropic::shear_stress;
use super::MembraneMaterial;

/// Taut: both principal stresses positive.
pub const TAUT: u8 = 0;
/// Wrinkled: uniaxial tension along the wrinkles.
pub const WRINKLED: u8 = 1;
/// Slack: no stress.
pub const SLACK: u8 = 2;

/// Stress of the relaxed law at one strain.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Relaxed {
    /// Second Piola-Kirchhoff stress `[S11, S22, S12]`, warp/fill basis, Pa.
    pub s: [f64; 3],
    /// Energy density, J/m^3.
    pub energy: f64,
    /// [`TAUT`], [`WRINKLED`] or [`SLACK`].
    pub state: u8,
    /// Tension direction `(cos th, sin th)` in the warp/fill basis (wrinkled only, else 0).
    pub n: [f64; 2],
    /// Wrinkling strain `beta >= 0` across the tension direction (wrinkled only).
    pub beta: f64,
}

#[cfg(test)]
static ITERS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
/// Iterations of the direction solve.
const MAX_IT: usize = 60;
/// Convergence of the direction, rad.
const TOL_TH: f64 = 1e-13;
/// A Newton step this small is the last one, rad.
const TOL_LAST: f64 = 1e-7;
/// Largest direction step before a bracket is found, rad.
const MAX_STEP: f64 = 0.35;

/// The relaxed law of material `m` at the Green-Lagrange strain `e = [E11, E22, 2 E12]`
/// (warp/fill basis): taut when the smaller principal stress of `S(E)` is positive (the fast
/// path: the plain law and one principal-stress test), slack when the larger principal strain
/// `em + er` is not, wrinkled ([`MembraneMaterial::wrinkled_state`]) otherwise.
#[inline]
pub fn relaxed_stress<M: MembraneMaterial>(e: [f64; 3], m: &M) -> Relaxed {
    let (s, w) = m.stress_energy(e);
    let mean = 0.5 * (s[0] + s[1]);
    let rad = (0.25 * (s[0] - s[1]) * (s[0] - s[1]) + s[2] * s[2]).sqrt();
    if mean - rad > 0.0 {
        return Relaxed {
            s,
            energy: w,
            state: TAUT,
            ..Default::default()
        };
    }
    let em = 0.5 * (e[0] + e[1]);
    let er = (0.25 * (e[0] - e[1]) * (e[0] - e[1]) + 0.25 * e[2] * e[2]).sqrt();
    if em + er <= 0.0 {
        return slack();
    }
    m.wrinkled_state(e, em, er)
}

/// The wrinkled state of an isotropic fabric with linear shear, in closed form:
/// `S = E e1 n n^T` with `e1 = em + er` the major principal strain along `n`, and the
/// wrinkling strain `beta = -nu E_nn - E_mm` (`k12 sigma - (em - er)`).
#[inline]
fn isotropic(e: [f64; 3], k: &Compliance, em: f64, er: f64) -> Relaxed {
    let e1 = em + er;
    let sigma = e1 / k.a0;
    let (c2, s2) = if er > 0.0 {
        (0.5 * (e[0] - e[1]) / er, 0.5 * e[2] / er)
    } else {
        (1.0, 0.0)
    };
    let (c, s) = half_angle(c2, s2);
    Relaxed {
        s: [
            0.5 * sigma * (1.0 + c2),
            0.5 * sigma * (1.0 - c2),
            0.5 * sigma * s2,
        ],
        energy: 0.5 * sigma * e1,
        state: WRINKLED,
        n: [c, s],
        beta: (k.k12 * sigma - (em - er)).max(0.0),
    }
}

#[inline]
fn slack() -> Relaxed {
    Relaxed {
        state: SLACK,
        ..Default::default()
    }
}

/// `(cos th, sin th)` with `th in (-pi/2, pi/2]` from `(cos 2th, sin 2th)` (unit).
#[inline]
fn half_angle(c2: f64, s2: f64) -> (f64, f64) {
    if c2 >= 0.0 {
        let c = (0.5 * (1.0 + c2)).sqrt();
        (c, 0.5 * s2 / c)
    } else {
        let s = (0.5 * (1.0 - c2)).sqrt();
        let s = if s2 < 0.0 { -s } else { s };
        (0.5 * s2 / s, s)
    }
}

/// The fabric constants the wrinkled solve needs, precomputed per material: the compliance
/// `k = C^-1` of the linear part, the Fourier coefficients of `a(th) = 1 / E_th`, and whether
/// the fabric is isotropic with linear shear (then `a' = 0` and the wrinkled state is in closed
/// form: `n` along the major principal strain, `sigma = E e1`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Compliance {
    k11: f64,
    k22: f64,
    k12: f64,
    h: f64,
    a0: f64,
    a2: f64,
    a4: f64,
    alpha: f64,
    iso: bool,
}

impl Compliance {
    /// The wrinkled state of the orthotropic fabric at `e` with the mean `em` and radius `er`
    /// of the principal strains (`em + er > 0`): in closed form when isotropic with linear
    /// shear, else the direction solve of the module docs.
    #[inline]
    pub fn wrinkled_state(&self, e: [f64; 3], em: f64, er: f64) -> Relaxed {
        if self.iso {
            return isotropic(e, self, em, er);
        }
        wrinkled(e, self, em, er)
    }

    /// From the stiffness `C11, C22, C12` (Pa), `G12` (Pa) and the shear law's `alpha`
    /// (1/Pa^3).
    pub fn new(c11: f64, c22: f64, c12: f64, g12: f64, alpha: f64) -> Self {
        let d = c11 * c22 - c12 * c12;
        let (k11, k22, k12, h) = (c22 / d, c11 / d, -c12 / d, 1.0 / g12);
        let a0 = (3.0 * (k11 + k22) + 2.0 * k12 + h) / 8.0;
        let a2 = 0.5 * (k11 - k22);
        let a4 = (k11 + k22 - 2.0 * k12 - h) / 8.0;
        Self {
            k11,
            k22,
            k12,
            h,
            a0,
            a2,
            a4,
            alpha,
            iso: alpha == 0.0 && a2.abs() <= 1e-12 * a0 && a4.abs() <= 1e-12 * a0,
        }
    }

    /// What both direction solves need at `(c, s)`: `u = sin cos`, `v = cos 2th`, the
    /// uniaxial compliance `a(th)` with its first two derivatives, and the strains `E_nm`,
    /// `E_mm` (`enn` is `E_nn`).
    #[inline(always)]
    fn direction_terms(&self, e: [f64; 3], c: f64, s: f64, enn: f64) -> DirectionTerms {
        let (u, v) = (c * s, c * c - s * s);
        let (cos4, sin4) = (v * v - 4.0 * u * u, 4.0 * u * v);
        DirectionTerms {
            u,
            v,
            a: self.a0 + self.a2 * v + self.a4 * cos4,
            a1: -4.0 * self.a2 * u - 4.0 * self.a4 * sin4,
            a2: -4.0 * self.a2 * v - 16.0 * self.a4 * cos4,
            enm: u * (e[1] - e[0]) + 0.5 * v * e[2],
            emm: e[0] + e[1] - enn,
        }
    }

    /// Uniaxial stress along `(c, s)` with strain `enn` along it: `G1 = 0`.
    #[inline]
    fn sigma(&self, enn: f64, a: f64, u: f64) -> f64 {
        if self.alpha == 0.0 {
            enn / a
        } else {
            shear_stress(enn, 1.0 / a, self.alpha * u * u * u * u)
        }
    }

    /// `L = sigma E_nn - U(sigma n n)`, the energy of the uniaxial state along `(c, s)`.
    #[inline]
    fn psi(&self, e: [f64; 3], c: f64, s: f64) -> f64 {
        let (u, v) = (c * s, c * c - s * s);
        let a = self.a0 + self.a2 * v + self.a4 * (v * v - 4.0 * u * u);
        let enn = c * c * e[0] + s * s * e[1] + u * e[2];
        if enn <= 0.0 {
            return 0.0;
        }
        let sg = self.sigma(enn, a, u);
        sg * enn - 0.5 * sg * sg * a - 0.25 * self.alpha * (sg * u).powi(4)
    }
}

/// The direction-dependent terms of [`Compliance::direction_terms`].
struct DirectionTerms {
    u: f64,
    v: f64,
    a: f64,
    a1: f64,
    a2: f64,
    enm: f64,
    emm: f64,
}

/// Newton's method on `G2(th) = 0` from `(c0, s0)`, safeguarded: steps go uphill in
/// `psi` (towards larger `th` where `G2 < 0`, since `psi' = -2 sigma G2`) and at most
/// [`MAX_STEP`] until a sign change of `G2` brackets the maximum, then stay inside the bracket
/// (bisecting when Newton would leave it); a trial direction without tension (`E_nn <= 0`)
/// halves the step. Returns `(sigma, c, s, converged)`.
#[inline]
fn newton(e: [f64; 3], k: &Compliance, c0: f64, s0: f64) -> (f64, f64, f64, bool) {
    let (c, s, ok) = if k.alpha == 0.0 {
        // Linear shear: sigma = E_nn / a, so G2 = N / (4 a) with N = E_nn a' - 4 a E_nm, and
        // dN/dth = E_nn a'' - 2 a' E_nm - 4 a (E_mm - E_nn) (no division per iteration).
        solve_direction(e, c0, s0, |c, s, enn| {
            let DirectionTerms {
                a,
                a1,
                a2,
                enm,
                emm,
                ..
            } = k.direction_terms(e, c, s, enn);
            (
                enn * a1 - 4.0 * a * enm,
                enn * a2 - 2.0 * a1 * enm - 4.0 * a * (emm - enn),
            )
        })
    } else {
        // With sigma(th) from G1: G2 times J11 and the reduced derivative times J11.
        solve_direction(e, c0, s0, |c, s, enn| {
            let DirectionTerms {
                u,
                v,
                a,
                a1,
                a2,
                enm,
                emm,
            } = k.direction_terms(e, c, s, enn);
            let sigma = k.sigma(enn, a, u);
            let al = k.alpha;
            let (u3s3, s2) = (u * u * u * sigma * sigma * sigma, sigma * sigma);
            let g2 = 0.25 * sigma * a1 + 0.5 * al * u3s3 * v - enm;
            let j11 = a + 3.0 * al * u * u * u * u * s2;
            let j12 = sigma * a1 + 4.0 * al * u3s3 * v - 2.0 * enm;
            let j21 = 0.25 * a1 + 1.5 * al * u * u * u * v * s2;
            let j22 = 0.25 * sigma * a2
                + 0.5 * al * sigma * s2 * (3.0 * u * u * v * v - 4.0 * u.powi(4))
                - (emm - enn);
            (g2 * j11, j22 * j11 - j21 * j12)
        })
    };
    let (u, v) = (c * s, c * c - s * s);
    let enn = c * c * e[0] + s * s * e[1] + u * e[2];
    let a = k.a0 + k.a2 * v + k.a4 * (v * v - 4.0 * u * u);
    if !ok || enn <= 0.0 {
        return (0.0, c, s, false);
    }
    (k.sigma(enn, a, u), c, s, true)
}

/// The safeguarded Newton iteration of [`newton`] on a residual `r(th)` with the sign of
/// `G2` and its derivative `d` (positive at the maximum), both from `eval(c, s, E_nn)`.
/// Returns the direction `(c, s)` and whether it converged.
#[inline(always)]
fn solve_direction(
    e: [f64; 3],
    c0: f64,
    s0: f64,
    eval: impl Fn(f64, f64, f64) -> (f64, f64),
) -> (f64, f64, bool) {
    // `t` is the angle from the start; `(c, s)` is kept at `t` by small rotations.
    let (mut t, mut t_prev) = (0.0f64, 0.0f64);
    let (mut lo, mut hi) = (f64::NAN, f64::NAN);
    let (mut c, mut s) = (c0, s0);
    for it in 0..MAX_IT {
        #[cfg(test)]
        ITERS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let enn = c * c * e[0] + s * s * e[1] + c * s * e[2];
        if enn <= 0.0 {
            if it == 0 {
                return (c, s, false);
            }
            let back = 0.5 * (t_prev - t);
            (c, s) = rotate(c, s, back);
            t += back;
            continue;
        }
        let (r, d) = eval(c, s, enn);
        if r < 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        let step = -r / d;
        let bracketed = lo.is_finite() && hi.is_finite();
        let newton_ok = d > 0.0 && step.is_finite();
        let (next, took_newton) = if bracketed {
            let (a, b) = (lo.min(hi), lo.max(hi));
            if newton_ok && t + step > a && t + step < b {
                (t + step, true)
            } else {
                (0.5 * (a + b), false)
            }
        } else if newton_ok && step.abs() <= MAX_STEP {
            (t + step, true)
        } else {
            (t - MAX_STEP * r.signum(), false)
        };
        if !next.is_finite() {
            return (c, s, false);
        }
        let dt = next - t;
        if dt.abs() <= TOL_TH || (bracketed && (hi - lo).abs() <= TOL_TH) {
            return (c, s, true);
        }
        (c, s) = rotate(c, s, dt);
        if took_newton && dt.abs() <= TOL_LAST {
            // Newton converges quadratically: this step's error is about its square.
            return (c, s, true);
        }
        t_prev = t;
        t = next;
    }
    (c, s, false)
}

/// `(c, s)` turned by `x` (|x| <= 0.35 here): sine and cosine by their Taylor series to
/// `x^13` and `x^14` (truncation under 1e-16 for |x| <= 0.5), cheaper than libm's.
#[inline]
fn rotate(c: f64, s: f64, x: f64) -> (f64, f64) {
    let (sd, cd) = if x.abs() <= 0.5 {
        const S: [f64; 6] = [
            -1.0 / 6.0,
            1.0 / 120.0,
            -1.0 / 5040.0,
            1.0 / 362880.0,
            -1.0 / 39916800.0,
            1.0 / 6227020800.0,
        ];
        const C: [f64; 7] = [
            -1.0 / 2.0,
            1.0 / 24.0,
            -1.0 / 720.0,
            1.0 / 40320.0,
            -1.0 / 3628800.0,
            1.0 / 479001600.0,
            -1.0 / 87178291200.0,
        ];
        // Estrin's scheme: short dependency chains.
        let (x2, x4) = (x * x, x * x * x * x);
        let x8 = x4 * x4;
        let ps = (S[0] + S[1] * x2) + x4 * (S[2] + S[3] * x2) + x8 * (S[4] + S[5] * x2);
        let pc =
            (C[0] + C[1] * x2) + x4 * (C[2] + C[3] * x2) + x8 * ((C[4] + C[5] * x2) + x4 * C[6]);
        (x + x * x2 * ps, 1.0 + x2 * pc)
    } else {
        x.sin_cos()
    };
    (c * cd - s * sd, s * cd + c * sd)
}

/// The wrinkled state (see the module docs); `em`, `er` the mean and radius of the principal
/// strains (`em + er > 0`).
#[inline(never)]
fn wrinkled(e: [f64; 3], k: &Compliance, em: f64, er: f64) -> Relaxed {
    let (c0, s0) = if er > 0.0 {
        half_angle(0.5 * (e[0] - e[1]) / er, 0.5 * e[2] / er)
    } else {
        (1.0, 0.0)
    };
    let tol = 1e-9 * (er + em.abs());
    let mut out = None;
    let (sigma, c, s, ok) = newton(e, k, c0, s0);
    if ok {
        out = finish(e, k, sigma, c, s, tol);
    }
    if out.is_none() {
        // Restart from the best of 36 directions.
        let mut best = (f64::NEG_INFINITY, 1.0, 0.0);
        for i in 0..36 {
            let (sn, cn) = (std::f64::consts::PI * i as f64 / 36.0).sin_cos();
            let p = k.psi(e, cn, sn);
            if p > best.0 {
                best = (p, cn, sn);
            }
        }
        let (sigma, c, s, ok) = newton(e, k, best.1, best.2);
        if ok {
            out = finish(e, k, sigma, c, s, tol);
        }
    }
    out.unwrap_or_else(slack)
}

/// Stress, energy and wrinkling strain of the uniaxial state; `None` unless it is admissible
/// (`sigma > 0`, `beta >= -tol`).
#[inline]
fn finish(e: [f64; 3], k: &Compliance, sigma: f64, c: f64, s: f64, tol: f64) -> Option<Relaxed> {
    if sigma.is_nan() || sigma <= 0.0 {
        return None;
    }
    let u = c * s;
    let ee11 = sigma * (k.k11 * c * c + k.k12 * s * s);
    let ee22 = sigma * (k.k12 * c * c + k.k22 * s * s);
    let ge = sigma * u * k.h + k.alpha * (sigma * u).powi(3);
    let emm = s * s * e[0] + c * c * e[1] - u * e[2];
    let beta = s * s * ee11 + c * c * ee22 - u * ge - emm;
    if beta < -tol {
        return None;
    }
    let enn = c * c * e[0] + s * s * e[1] + u * e[2];
    let v = c * c - s * s;
    let a = k.a0 + k.a2 * v + k.a4 * (v * v - 4.0 * u * u);
    Some(Relaxed {
        s: [sigma * c * c, sigma * s * s, sigma * u],
        energy: sigma * enn - 0.5 * sigma * sigma * a - 0.25 * k.alpha * (sigma * u).powi(4),
        state: WRINKLED,
        n: [c, s],
        beta: beta.max(0.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{FabricParams, OrthotropicFabric};

    fn ortho(g12: f64, alpha: f64) -> OrthotropicFabric {
        OrthotropicFabric::from_fabric(&FabricParams {
            e2_pa: 2.0e8,
            g12_pa: Some(g12),
            nu12: 0.25,
            shear_alpha_per_pa3: alpha,
            ..FabricParams::default()
        })
    }

    /// A cheap deterministic generator (the proptests in tests/ sample more widely).
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    /// The wrinkled answer is the optimum: the plain law at `E + beta m m^T` gives back
    /// `sigma n n^T` (`S_mm = S_nm = 0`), for isotropic, orthotropic, weak-shear and
    /// nonlinear-shear fabrics.
    #[test]
    fn wrinkled_stress_is_the_law_at_the_relaxed_strain() {
        let iso = OrthotropicFabric::from_fabric(&FabricParams::default());
        let mats = [
            iso,
            ortho(5e7, 0.0),
            ortho(5e6, 0.0),
            ortho(5e7, 2e-20),
            ortho(1.5e8, 0.0),
        ];
        let mut seed = 7;
        let mut count = [0usize; 3];
        for m in &mats {
            for _ in 0..2000 {
                let e = [
                    0.01 * lcg(&mut seed),
                    0.01 * lcg(&mut seed),
                    0.02 * lcg(&mut seed),
                ];
                let r = relaxed_stress(e, m);
                count[r.state as usize] += 1;
                if r.state != WRINKLED {
                    continue;
                }
                let [c, s] = r.n;
                let ee = [
                    e[0] + r.beta * s * s,
                    e[1] + r.beta * c * c,
                    e[2] - 2.0 * r.beta * c * s,
                ];
                let (sl, wl) = m.stress_energy(ee);
                let scale = r.s[0].abs() + r.s[1].abs() + 1.0;
                for i in 0..3 {
                    assert!(
                        (sl[i] - r.s[i]).abs() < 1e-8 * scale,
                        "{e:?}: {sl:?} vs {:?}",
                        r.s
                    );
                }
                assert!((wl - r.energy).abs() < 1e-8 * wl.abs().max(1e-3));
                assert!(r.beta >= 0.0 && r.s[0] + r.s[1] > 0.0);
            }
        }
        assert!(count.iter().all(|&c| c > 1000), "{count:?}");
    }

    /// The criterion is complete: every wrinkled state is found by Newton from the principal
    /// strain direction, without the restart, for realistic fabrics.
    #[test]
    fn newton_converges_from_the_principal_strain_direction() {
        let mut seed = 11;
        for m in [
            ortho(5e7, 0.0),
            ortho(5e7, 2e-20),
            ortho(1.5e8, 0.0),
            ortho(5e6, 0.0),
        ] {
            let k = m.compliance;
            let mut n = 0;
            ITERS.store(0, std::sync::atomic::Ordering::Relaxed);
            for _ in 0..5000 {
                let e = [
                    0.01 * lcg(&mut seed),
                    0.01 * lcg(&mut seed),
                    0.02 * lcg(&mut seed),
                ];
                let (s, _) = m.stress_energy(e);
                let mean = 0.5 * (s[0] + s[1]);
                let rad = (0.25 * (s[0] - s[1]).powi(2) + s[2] * s[2]).sqrt();
                let em = 0.5 * (e[0] + e[1]);
                let er = (0.25 * (e[0] - e[1]).powi(2) + 0.25 * e[2] * e[2]).sqrt();
                if mean - rad > 0.0 || em + er <= 0.0 {
                    continue;
                }
                let (c0, s0) = half_angle(0.5 * (e[0] - e[1]) / er, 0.5 * e[2] / er);
                let (sigma, c, s, ok) = newton(e, &k, c0, s0);
                n += 1;
                assert!(ok, "{e:?}");
                assert!(finish(e, &k, sigma, c, s, 1e-9 * (er + em.abs())).is_some());
            }
            println!(
                "{} iterations per solve",
                ITERS.load(std::sync::atomic::Ordering::Relaxed) as f64 / n as f64
            );
        }
    }

    /// The isotropic closed form is what the general solve gives.
    #[test]
    fn isotropic_closed_form_matches_the_general_solve() {
        let m = OrthotropicFabric::from_fabric(&FabricParams::default());
        assert!(m.compliance.iso);
        let mut seed = 3;
        let mut n = 0;
        for _ in 0..2000 {
            let e = [
                0.01 * lcg(&mut seed),
                0.01 * lcg(&mut seed),
                0.02 * lcg(&mut seed),
            ];
            let r = relaxed_stress(e, &m);
            if r.state != WRINKLED {
                continue;
            }
            n += 1;
            let em = 0.5 * (e[0] + e[1]);
            let er = (0.25 * (e[0] - e[1]).powi(2) + 0.25 * e[2] * e[2]).sqrt();
            let g = wrinkled(e, &m.compliance, em, er);
            let scale = r.s[0] + r.s[1];
            for i in 0..3 {
                assert!((g.s[i] - r.s[i]).abs() < 1e-10 * scale, "{e:?}");
            }
            assert!((g.energy - r.energy).abs() < 1e-10 * r.energy);
            assert!((g.beta - r.beta).abs() < 1e-9 * er);
            assert!((g.n[0] * r.n[0] + g.n[1] * r.n[1]).abs() > 1.0 - 1e-12);
        }
        assert!(n > 500);
    }

    #[test]
    fn isotropic_tension_direction_is_the_principal_strain() {
        let m = OrthotropicFabric::from_fabric(&FabricParams::default());
        let e = [0.01, -0.02, 0.006];
        let r = relaxed_stress(e, &m);
        assert_eq!(r.state, WRINKLED);
        let th = 0.5 * e[2].atan2(e[0] - e[1]);
        assert!((r.n[0] - th.cos()).abs() < 1e-14 && (r.n[1] - th.sin()).abs() < 1e-14);
        let e1 = 0.5 * (e[0] + e[1]) + (0.25 * (e[0] - e[1]).powi(2) + 0.25 * e[2].powi(2)).sqrt();
        let sigma = r.s[0] + r.s[1];
        assert!((sigma / (4.309e8 * e1) - 1.0).abs() < 1e-12);
    }
}
