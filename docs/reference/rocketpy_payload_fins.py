#!/usr/bin/env python3
"""Barrowman normal-force slope and centre of pressure of paradyn's default
payload (meshes/payload.msh), from RocketPy's own aerodynamic surfaces
(rocketpy.NoseCone, rocketpy.TrapezoidalFins: Barrowman's method with
Diederich's planform lift slope, the body-fin interference factor and the
fin-number correction for six fins), as the reference the `coeffs.body`
sweep of solver-configs/payload-coeffs.toml is compared with.

Usage:  pip install rocketpy==1.13.0 scipy
        python docs/reference/rocketpy_payload_fins.py [mach]

The payload (crates/sim/src/setup.rs, payload_mesh): 1.2 m long, 0.3 m
diameter, conical nose 0.3 m, centre of mass (the moment reference) 0.6 m
behind the tip; six wrap-around fins at the base, chord 0.3 m, each an arc
of the body radius over 60 deg, reaching r sqrt((1 + sin 60)^2 +
(1 - cos 60)^2) - r = 0.1398 m beyond the body. Barrowman's fins are flat:
they are taken as flat rectangular fins of that span (the radial extent),
the usual equivalence for wrap-around fins at small angles (their curvature
adds a rolling moment, not normal force, to first order).

Barrowman's fin term carries the fins' lift on the body only as K_T(B) =
1 + r / (s + r) (the fins in the body's upwash); slender-body theory (Pitts,
Nielsen and Kaattari, NACA Report 1307, 1957) adds the lift the fins carry
over onto the body, K_B(W) = (1 + tau)^2 - K_W(B) with tau = r / (r + s) and
K_W(B) its closed form, which matters here (tau = 0.52: K_W(B) = 1.47,
K_B(W) = 0.83). Both are printed: `barrowman` (RocketPy's sum) and `pnk`
(the nose plus the fins alone times K_W(B) + K_B(W), the carried-over lift
placed at the fins' centre of pressure).

Prints the roll-damping derivative C_lp (paradyn's convention: rolling moment on
q S d against p d / 2 V) with and without Barrowman's body interference, and the slopes per radian, the centre of pressure from the tip, the
static margin and the moment slope about the centre of mass on q S d
(S = pi d^2 / 4, paradyn's convention: positive increasing alpha), and the
linear C_N (paradyn's C_y) and C_m at 5 and 10 deg.
"""
import importlib.metadata
import json
import math
import sys

from rocketpy import NoseCone, TrapezoidalFins

mach = float(sys.argv[1]) if len(sys.argv) > 1 else 0.15
length, d, nose_len, x_cg = 1.2, 0.3, 0.3, 0.6
r = 0.5 * d
arc = math.pi / 3
span = r * math.hypot(1 + math.sin(arc), 1 - math.cos(arc)) - r
chord = 0.3
x_fin_le = length - chord

nose = NoseCone(nose_len, "conical", base_radius=r, rocket_radius=r)
fins = TrapezoidalFins(6, chord, chord, span, r)
cn_nose = float(nose.clalpha(mach))
cn_fins = float(fins.clalpha(mach))
x_nose = float(nose.cpz)
x_fins = x_fin_le + float(fins.cpz)
cn = cn_nose + cn_fins
x_cp = (cn_nose * x_nose + cn_fins * x_fins) / cn
cm_alpha = -cn * (x_cp - x_cg) / d
out = {
    "rocketpy": importlib.metadata.version("rocketpy"),
    "mach": mach,
    "fin_span_m": span,
    "cn_alpha_nose_per_rad": cn_nose,
    "cn_alpha_fins_per_rad": cn_fins,
    "cn_alpha_per_rad": cn,
    "x_cp_nose_m": x_nose,
    "x_cp_fins_m": x_fins,
    "x_cp_m": x_cp,
    "static_margin_calibers": (x_cp - x_cg) / d,
    "cm_alpha_per_rad": cm_alpha,
    "finless_cm_alpha_per_rad": -cn_nose * (x_nose - x_cg) / d,
}
for a in (5.0, 10.0):
    out[f"cn_{a:g}deg"] = cn * math.radians(a)
    out[f"cm_{a:g}deg"] = cm_alpha * math.radians(a)

# Pitts-Nielsen-Kaattari (slender body) interference on the fins alone.
tau = r / (r + span)
k_wb = (2 / math.pi) * (
    (1 + tau**4) * (0.5 * math.atan(0.5 * (1 / tau - tau)) + math.pi / 4)
    - tau**2 * ((1 / tau - tau) + 2 * math.atan(tau))
) / (1 - tau) ** 2
k_bw = (1 + tau) ** 2 - k_wb
fins_alone = cn_fins / float(fins.lift_interference_factor)
cn_pnk = cn_nose + fins_alone * (k_wb + k_bw)
x_pnk = (cn_nose * x_nose + fins_alone * (k_wb + k_bw) * x_fins) / cn_pnk
cm_pnk = -cn_pnk * (x_pnk - x_cg) / d
out["pnk"] = {
    "tau": tau,
    "k_wb": k_wb,
    "k_bw": k_bw,
    "barrowman_k_tb": float(fins.lift_interference_factor),
    "cn_alpha_fins_alone_per_rad": fins_alone,
    "cn_alpha_per_rad": cn_pnk,
    "x_cp_m": x_pnk,
    "cm_alpha_per_rad": cm_pnk,
}
for a in (5.0, 10.0):
    out["pnk"][f"cn_{a:g}deg"] = cn_pnk * math.radians(a)
    out["pnk"][f"cm_{a:g}deg"] = cm_pnk * math.radians(a)

# Roll damping (the `coeffs.body.roll_rate_rad_s` runs): RocketPy's Barrowman roll damping,
# M = -q S d cld_omega (p d / 2 V), so paradyn's C_lp = -cld_omega; cld_omega is strip theory
# (each fin's section lift slope at the local incidence p y / V, integrated over the span:
# `roll_geometrical_constant` = chord ((r + s)^3 - r^3) / 3 for these rectangular fins) times
# the roll-damping interference factor of the body (Barrowman's K_d).
_, cld, _ = fins.roll_parameters
cld_omega = float(cld(mach))
k_damp = float(fins.roll_damping_interference_factor)
out["roll"] = {
    "cld_omega": cld_omega,
    "c_lp": -cld_omega,
    "roll_damping_interference_factor": k_damp,
    "c_lp_fins_alone": -cld_omega / k_damp,
    "strip_integral_m4": float(fins.roll_geometrical_constant),
    "check_strip_integral_m4": chord * ((r + span) ** 3 - r**3) / 3,
}
print(json.dumps(out, indent=2))
