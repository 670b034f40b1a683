//! The exact solution of the Riemann problem for the ideal-gas Euler equations (Toro 2009,
//! ch. 4: Newton iteration on the pressure function from the two-rarefaction guess, then
//! the similarity sampling of sec. 4.5). The verification tests compare the solver against
//! it and `paradyn fluid` plots a Riemann run's lineout against it. No vacuum.

use super::RiemannState;

/// Exact solution of the Riemann problem for the ideal-gas Euler equations.
#[derive(Debug, Clone, Copy)]
pub struct ExactRiemann {
    /// Ratio of specific heats.
    pub g: f64,
    /// Left state.
    pub l: RiemannState,
    /// Right state.
    pub r: RiemannState,
    /// Star-region pressure.
    pub p_star: f64,
    /// Star-region velocity.
    pub u_star: f64,
}

fn sound(g: f64, s: &RiemannState) -> f64 {
    (g * s.p / s.rho).sqrt()
}

/// Toro's pressure function f_K and its derivative.
fn fk(g: f64, p: f64, s: &RiemannState) -> (f64, f64) {
    let c = sound(g, s);
    if p > s.p {
        let a = 2.0 / ((g + 1.0) * s.rho);
        let b = (g - 1.0) / (g + 1.0) * s.p;
        let q = (a / (p + b)).sqrt();
        ((p - s.p) * q, q * (1.0 - 0.5 * (p - s.p) / (b + p)))
    } else {
        let e = (g - 1.0) / (2.0 * g);
        let pr = p / s.p;
        (
            2.0 * c / (g - 1.0) * (pr.powf(e) - 1.0),
            1.0 / (s.rho * c) * pr.powf(-(g + 1.0) / (2.0 * g)),
        )
    }
}

impl ExactRiemann {
    /// Solve for the star state (panics on a vacuum-generating pair).
    pub fn new(g: f64, l: RiemannState, r: RiemannState) -> Self {
        let (cl, cr) = (sound(g, &l), sound(g, &r));
        assert!(
            2.0 / (g - 1.0) * (cl + cr) > r.u - l.u,
            "vacuum generated: the exact solver does not cover it"
        );
        // Two-rarefaction guess (robust for all the problems here).
        let e = (g - 1.0) / (2.0 * g);
        let mut p = ((cl + cr - 0.5 * (g - 1.0) * (r.u - l.u))
            / (cl / l.p.powf(e) + cr / r.p.powf(e)))
        .powf(1.0 / e);
        for _ in 0..100 {
            let (f1, d1) = fk(g, p, &l);
            let (f2, d2) = fk(g, p, &r);
            let pn = (p - (f1 + f2 + r.u - l.u) / (d1 + d2)).max(1e-12);
            let ch = 2.0 * (pn - p).abs() / (pn + p);
            p = pn;
            if ch < 1e-14 {
                break;
            }
        }
        let u = 0.5 * (l.u + r.u) + 0.5 * (fk(g, p, &r).0 - fk(g, p, &l).0);
        Self {
            g,
            l,
            r,
            p_star: p,
            u_star: u,
        }
    }

    /// `(rho, u, p)` at similarity coordinate `s = x / t` (Toro's sampling, sec. 4.5).
    pub fn sample(&self, s: f64) -> (f64, f64, f64) {
        let g = self.g;
        let (ps, us) = (self.p_star, self.u_star);
        let gm = (g - 1.0) / (g + 1.0);
        if s <= us {
            let k = self.l;
            let c = sound(g, &k);
            if ps > k.p {
                let sk =
                    k.u - c * ((g + 1.0) / (2.0 * g) * ps / k.p + (g - 1.0) / (2.0 * g)).sqrt();
                if s <= sk {
                    (k.rho, k.u, k.p)
                } else {
                    let r = k.rho * (ps / k.p + gm) / (gm * ps / k.p + 1.0);
                    (r, us, ps)
                }
            } else {
                let sh = k.u - c;
                let cs = c * (ps / k.p).powf((g - 1.0) / (2.0 * g));
                let st = us - cs;
                if s <= sh {
                    (k.rho, k.u, k.p)
                } else if s >= st {
                    (k.rho * (ps / k.p).powf(1.0 / g), us, ps)
                } else {
                    let f = 2.0 / (g + 1.0) + gm / c * (k.u - s);
                    let r = k.rho * f.powf(2.0 / (g - 1.0));
                    let u = 2.0 / (g + 1.0) * (c + (g - 1.0) / 2.0 * k.u + s);
                    (r, u, k.p * f.powf(2.0 * g / (g - 1.0)))
                }
            }
        } else {
            let k = self.r;
            let c = sound(g, &k);
            if ps > k.p {
                let sk =
                    k.u + c * ((g + 1.0) / (2.0 * g) * ps / k.p + (g - 1.0) / (2.0 * g)).sqrt();
                if s >= sk {
                    (k.rho, k.u, k.p)
                } else {
                    let r = k.rho * (ps / k.p + gm) / (gm * ps / k.p + 1.0);
                    (r, us, ps)
                }
            } else {
                let sh = k.u + c;
                let cs = c * (ps / k.p).powf((g - 1.0) / (2.0 * g));
                let st = us + cs;
                if s >= sh {
                    (k.rho, k.u, k.p)
                } else if s <= st {
                    (k.rho * (ps / k.p).powf(1.0 / g), us, ps)
                } else {
                    let f = 2.0 / (g + 1.0) - gm / c * (k.u - s);
                    let r = k.rho * f.powf(2.0 / (g - 1.0));
                    let u = 2.0 / (g + 1.0) * (-c + (g - 1.0) / 2.0 * k.u + s);
                    (r, u, k.p * f.powf(2.0 * g / (g - 1.0)))
                }
            }
        }
    }
}
