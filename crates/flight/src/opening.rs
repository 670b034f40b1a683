//! Opening load of a parachute with a finite mass: the Pflanz method (Knacke, Parachute
//! Recovery Systems Design Manual, NWC TP 6575, section 5), the reference for the coupled
//! inflation's opening-load factor.
//!
//! The system of mass `m` decelerates under its canopy's drag only (gravity and the payload's
//! drag neglected) while the drag area grows from 0 at line stretch to `(C_D S)_0` at the
//! fill time `t_f` as `(t / t_f)^n`:
//!
//! `m dv/dt = -rho v^2 (C_D S)_0 tau^n / 2`, `tau = t / t_f`, so
//! `v / v_ls = 1 / (1 + tau^(n+1) / ((n + 1) A))` with the ballistic parameter
//! `A = 2 m / (rho (C_D S)_0 v_ls t_f)`, and the force over the steady drag at line-stretch
//! speed, `F / (q_ls (C_D S)_0) = tau^n (v / v_ls)^2`. Its largest value over the fill,
//! `X1`, is the opening-load (force reduction) factor: 1 for an infinite mass (`A -> inf`,
//! the peak at `tau = 1`), falling as the system slows during the fill.

/// `A = 2 m / (rho (C_D S)_0 v_ls t_f)` (dimensionless).
pub fn ballistic_parameter(
    mass_kg: f64,
    rho: f64,
    drag_area_m2: f64,
    v_ls_mps: f64,
    t_f_s: f64,
) -> f64 {
    2.0 * mass_kg / (rho * drag_area_m2 * v_ls_mps * t_f_s)
}

/// `F / (q_ls (C_D S)_0)` at `tau = t / t_f` in [0, 1] for the growth exponent `n > 0` and
/// the ballistic parameter `a` (see the module docs).
pub fn pflanz_force_ratio(tau: f64, n: f64, a: f64) -> f64 {
    let v = 1.0 / (1.0 + tau.powf(n + 1.0) / ((n + 1.0) * a));
    tau.powf(n) * v * v
}

/// The opening-load factor `X1 = max over tau in [0, 1]` of [`pflanz_force_ratio`], and the
/// `tau` of the peak. Where the peak is inside the fill, `d/dtau = 0` gives
/// `tau^(n+1) = n (n + 1) A / (n + 2)`; otherwise it is at `tau = 1`.
pub fn pflanz_opening_load_factor(n: f64, a: f64) -> (f64, f64) {
    let inner = (n * (n + 1.0) * a / (n + 2.0)).powf(1.0 / (n + 1.0));
    let tau = if inner.is_finite() {
        inner.min(1.0)
    } else {
        1.0
    };
    (pflanz_force_ratio(tau, n, a), tau)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed form against a direct integration of `m dv/dt = -q (C_D S)(t)` (RK4, fine
    /// steps) and its largest force, for several exponents and masses.
    #[test]
    fn the_closed_form_matches_a_direct_integration() {
        let (rho, cds0, v0, tf) = (1.1, 26.6, 30.0, 0.6);
        for n in [0.5, 1.0, 2.0, 6.0] {
            for m in [20.0, 100.0, 1000.0] {
                let a = ballistic_parameter(m, rho, cds0, v0, tf);
                let (x1, _) = pflanz_opening_load_factor(n, a);
                let acc = |t: f64, v: f64| -0.5 * rho * v * v * cds0 * (t / tf).powf(n) / m;
                let steps = 200_000;
                let h = tf / steps as f64;
                let (mut t, mut v, mut fmax) = (0.0f64, v0, 0.0f64);
                for _ in 0..steps {
                    let k1 = acc(t, v);
                    let k2 = acc(t + 0.5 * h, v + 0.5 * h * k1);
                    let k3 = acc(t + 0.5 * h, v + 0.5 * h * k2);
                    let k4 = acc(t + h, v + h * k3);
                    v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                    t += h;
                    fmax = fmax.max(-m * acc(t, v));
                }
                let x1_num = fmax / (0.5 * rho * v0 * v0 * cds0);
                assert!((x1 - x1_num).abs() < 1e-6, "n {n}, m {m}: {x1} vs {x1_num}");
            }
        }
    }

    /// An infinite mass opens at the full steady force at the end of the fill.
    #[test]
    fn an_infinite_mass_gives_one() {
        for n in [1.0, 2.0, 6.0] {
            let (x1, tau) = pflanz_opening_load_factor(n, f64::INFINITY);
            assert_eq!((x1, tau), (1.0, 1.0));
        }
    }
}
