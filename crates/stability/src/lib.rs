//! paradyn-stability: steady descent (trim), static and dynamic stability and gust response
//! of the parachute-payload system (the source paper's sec. 5.5, issue 3).
//!
//! - [`trim`]: the steady descent by Newton's method on the 9DOF equilibrium equations
//!   (constant spin, both bodies at trim angle), and the static stability of the canopy table;
//! - [`five`]: the linear 5DOF model (the paper's missing eq. 29), derived in
//!   docs/stability.md;
//! - [`reduced`]: the 9DOF model on a minimal 15-component perturbation state and its
//!   central-difference Jacobian;
//! - [`modes`]: eigenvalues and eigenvectors (faer), modal metrics, 5DOF-9DOF mode matching;
//! - [`gust`]: lateral gust responses, nonlinear against linear, and the decay fit (eq. 30).
//!
//! One entry point: [`analyse`]. The report is plain data (serde); the caller writes it.
//!
//! Architecture Invariant: depends on paradyn-core and paradyn-flight (public API only) and
//! numeric crates; no file or terminal I/O.

pub mod error;
pub mod five;
pub mod gust;
pub mod modes;
pub mod params;
pub mod reduced;
pub mod trim;

pub use error::StabilityError;
pub use five::{FiveDofCoefficients, FiveDofModel};
pub use gust::{DecayFit, GustComparison, GustResponse, GustSeries, GustStatus, IdentifiedMode};
pub use modes::{Mode, ModeMatch, Participation};
pub use params::{GustShape, StabilityParams};
pub use reduced::JacobianCheck;
pub use trim::{StaticStability, Trim, TrimAngle};

use nalgebra::DMatrix;
use paradyn_core::Vec3;
use paradyn_flight::model::AirDensity;
use paradyn_flight::{
    atmosphere, FlightParams, Model, ParachuteBody, PayloadParams, TableLoads, WindField,
};
use serde::{Deserialize, Serialize};

/// Headline figures (what `summary.json` shows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Trim descent velocity, m/s.
    pub trim_descent_velocity_mps: f64,
    /// Trim payload roll (spin) rate, rad/s.
    pub trim_roll_rate_rad_s: f64,
    /// a_sys of eq. 30 as the paper means it: the decay rate of the payload pitch envelope
    /// after the largest gust, identified from the nonlinear response (matrix pencil over the
    /// fit window: the decay of the oscillation that carries most of the response; from the
    /// largest gust whose response has one dominant oscillation, else the largest;
    /// `a_sys_gust_mps`), 1/s (negative: it grows). See docs/stability.md.
    pub a_sys_per_s: Option<f64>,
    /// Period of that oscillation, s.
    pub a_sys_period_s: Option<f64>,
    /// The gust amplitude a_sys was identified from, m/s.
    pub a_sys_gust_mps: Option<f64>,
    /// The linear (9DOF) mode a_sys corresponds to (nearest in frequency, within 10 %): its
    /// kind (`pendulum`, `payload swing`, ...).
    pub a_sys_mode: Option<String>,
    /// That mode's decay rate -sigma from the Jacobian, 1/s.
    pub a_sys_mode_decay_per_s: Option<f64>,
    /// That mode's damped period, s.
    pub a_sys_mode_period_s: Option<f64>,
    /// Least-squares fit `theta0 exp(-a t)` to all peaks of |payload pitch| after the largest
    /// gust, 1/s: the raw envelope, a blend when several modes are visible.
    pub envelope_fit_decay_per_s: Option<f64>,
    /// The slowest pitch mode of the 9DOF linearisation: its decay rate, 1/s (negative: it
    /// grows).
    pub slowest_pitch_decay_per_s: Option<f64>,
    /// Its damped period, s.
    pub slowest_pitch_period_s: Option<f64>,
    /// The slowest pitch mode of the 5DOF model: its decay rate, 1/s.
    pub slowest_pitch_decay_5dof_per_s: Option<f64>,
    /// Decay rate of the slowest 9DOF pitch mode as identified (matrix pencil) in the
    /// nonlinear small-gust response, 1/s: compare with `slowest_pitch_decay_per_s`.
    pub identified_slowest_pitch_decay_per_s: Option<f64>,
    /// The canopy is statically stable at trim.
    pub statically_stable: bool,
    /// Largest real part of the 9DOF eigenvalues (neutral cyclic modes left out), 1/s.
    pub max_eigen_real_part_per_s: f64,
    /// Every non-neutral 9DOF eigenvalue has a negative real part.
    pub dynamically_stable: bool,
    /// Dynamically stable and every gust response decayed: the system returns to its steady
    /// descent. False is a result about the system, not a failure of the analysis.
    pub stable: bool,
    /// The modes with a positive real part (kind, growth rate 1/s, period s).
    pub unstable_modes: Vec<UnstableMode>,
    /// What each configured gust's nonlinear response did (`decayed`, `grew`, `diverged`).
    pub gust_status: Vec<String>,
    /// The pitch mode that dominates the payload pitch response (largest amplitude identified
    /// in the small-gust response): its decay rate -sigma, 1/s (the pendulum mode by default).
    pub dominant_pitch_decay_per_s: Option<f64>,
    /// Its damped period, s.
    pub dominant_pitch_period_s: Option<f64>,
    /// Linear (9DOF Jacobian) against nonlinear: largest pitch difference over the peak pitch,
    /// for the small check gust.
    pub small_gust_pitch_difference_rel: f64,
    /// The same for the largest configured gust.
    pub largest_gust_pitch_difference_rel: Option<f64>,
}

/// A mode that grows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnstableMode {
    /// Its kind.
    pub kind: String,
    /// Growth rate sigma > 0, 1/s.
    pub growth_per_s: f64,
    /// Damped period, s (none when it does not oscillate).
    pub period_s: Option<f64>,
    /// Time to double, s.
    pub time_to_double_s: Option<f64>,
}

/// A linear model and its modes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearModelReport {
    /// Names of the state components.
    pub state_names: Vec<String>,
    /// State matrix A, row-major.
    pub a: Vec<Vec<f64>>,
    /// Input vector B for the lateral wind along the gust direction, per (m/s).
    pub b: Vec<f64>,
    /// Modes, by decreasing real part.
    pub modes: Vec<Mode>,
    /// All eigenvalues `[re, im]` (both members of conjugate pairs).
    pub eigenvalues: Vec<[f64; 2]>,
}

/// Everything the analysis found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StabilityReport {
    /// Headline figures.
    pub summary: Summary,
    /// Steady descent.
    pub trim: Trim,
    /// Static stability.
    pub static_stability: StaticStability,
    /// Coefficients of the 5DOF model.
    pub five_dof_coefficients: FiveDofCoefficients,
    /// Linear 5DOF model.
    pub five_dof: LinearModelReport,
    /// Linearised 9DOF model (central-difference Jacobian at trim).
    pub nine_dof: LinearModelReport,
    /// Step-size check of the Jacobian.
    pub jacobian_check: JacobianCheck,
    /// 5DOF modes matched with 9DOF modes.
    pub mode_matching: Vec<ModeMatch>,
    /// Response to each configured gust amplitude.
    pub gust_responses: Vec<GustResponse>,
    /// Response to the small check gust (`stability.small_gust_mps`).
    pub small_gust: GustResponse,
    /// The parameters used.
    pub params: StabilityParams,
}

/// The analysis model: the flight model of the given inputs, calm air, density uniform at the
/// trim altitude.
pub fn analysis_model(
    loads: &TableLoads,
    payload: &PayloadParams,
    flight: &FlightParams,
    body: &ParachuteBody,
    params: &StabilityParams,
) -> Model<TableLoads> {
    let mut m = Model::new(loads.clone(), WindField::calm(), payload, flight, body);
    m.air = AirDensity::Uniform(atmosphere::density(
        params.altitude_m + flight.ground_elevation_m,
    ));
    m
}

/// Trim of the analysis model and its static stability.
pub fn find_trim(
    loads: &TableLoads,
    payload: &PayloadParams,
    flight: &FlightParams,
    body: &ParachuteBody,
    params: &StabilityParams,
) -> Result<(Model<TableLoads>, Trim, StaticStability), StabilityError> {
    // A table without a zero of C_m has no trim: say so before Newton tries.
    trim::canopy_trim_angles(&loads.canopy)?;
    let model = analysis_model(loads, payload, flight, body, params);
    let rho = model.density(params.altitude_m);
    let drag_area = loads.s0 * loads.canopy.eval(0.0).cd + loads.sb * loads.payload.eval(0.0).cx;
    if drag_area <= 0.0 {
        return Err(paradyn_core::InputError::new(
            "flight.canopy_table",
            format!(
                "the axial drag area at zero angle of attack is {drag_area} m^2: no steady descent"
            ),
        )
        .into());
    }
    let w = (payload.mass_kg + body.mass_kg) * flight.gravity_mps2;
    let v = (2.0 * w / (rho * drag_area)).sqrt();
    let p = if loads.clp != 0.0 {
        -2.0 * loads.cl0 * v / (loads.clp * loads.d)
    } else if loads.cl0 == 0.0 {
        0.0
    } else {
        return Err(paradyn_core::InputError::new(
            "payload.roll_damping_derivative",
            "is 0 while payload.roll_moment_coefficient is not: the spin has no steady rate",
        )
        .into());
    };
    let guess = |tilt: f64| trim::TrimGuess {
        descent_velocity_mps: v,
        roll_rate_rad_s: p,
        tilt_rad: tilt,
    };
    let t = trim::solve_trim(&model, params.altitude_m, guess(0.0), params.trim_tolerance)?;
    let st = trim::static_stability(loads, &t)?;
    if !st.statically_stable {
        // The vertical descent is an equilibrium by symmetry but statically unstable: look for
        // the gliding trim at a stable trim angle (below 60 deg) instead, from a tilted guess.
        if let Some(a) = st
            .trim_angles
            .iter()
            .find(|a| a.stable && a.alpha_deg > 0.0 && a.alpha_deg < 60.0)
        {
            let tilt = a.alpha_deg.to_radians();
            if let Ok(tg) = trim::solve_trim(
                &model,
                params.altitude_m,
                guess(tilt),
                params.trim_tolerance,
            ) {
                let sg = trim::static_stability(loads, &tg)?;
                if sg.statically_stable && tg.parachute_alpha_deg > 0.5 * a.alpha_deg {
                    return Ok((model, tg, sg));
                }
            }
        }
    }
    Ok((model, t, st))
}

fn rows<const R: usize, const C: usize>(a: &[[f64; C]; R]) -> Vec<Vec<f64>> {
    a.iter().map(|r| r.to_vec()).collect()
}

fn dm_rows(a: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..a.nrows())
        .map(|i| (0..a.ncols()).map(|j| a[(i, j)]).collect())
        .collect()
}

fn all_eigenvalues(a: &DMatrix<f64>) -> Result<Vec<[f64; 2]>, StabilityError> {
    Ok(modes::eigen(a)?
        .into_iter()
        .map(|(l, _)| [l.re, l.im])
        .collect())
}

/// Linear models only (no gust runs): trim, 5DOF and 9DOF matrices, modes, matching.
pub struct LinearAnalysis {
    /// Analysis model.
    pub model: Model<TableLoads>,
    /// Trim.
    pub trim: Trim,
    /// Static stability.
    pub static_stability: StaticStability,
    /// 5DOF model.
    pub five: FiveDofModel,
    /// 5DOF report.
    pub five_report: LinearModelReport,
    /// 9DOF Jacobian.
    pub a9: DMatrix<f64>,
    /// 9DOF gust input.
    pub b9: nalgebra::DVector<f64>,
    /// 9DOF report.
    pub nine_report: LinearModelReport,
    /// Jacobian step check.
    pub jacobian_check: JacobianCheck,
    /// Mode matching.
    pub matching: Vec<ModeMatch>,
    /// Reference trajectory.
    pub reference: reduced::Reference,
}

/// Trim, both linear models, their modes and the matching (the fast part of [`analyse`]).
pub fn linear_analysis(
    loads: &TableLoads,
    payload: &PayloadParams,
    flight: &FlightParams,
    body: &ParachuteBody,
    params: &StabilityParams,
) -> Result<LinearAnalysis, StabilityError> {
    params.validate()?;
    payload.validate()?;
    flight.validate()?;
    body.validate()?;
    let (model, trim, st) = find_trim(loads, payload, flight, body, params)?;
    let vref = trim.descent_velocity_mps.abs().max(1.0);
    let thr = params.neutral_threshold_per_s;

    let five = FiveDofModel::new(FiveDofCoefficients::new(
        loads, payload, flight, body, &trim,
    ));
    let a5 = DMatrix::from_fn(5, 5, |i, j| five.a[i][j]);
    let modes5 = modes::modes(&a5, &modes::layout_5dof(), vref, thr)?;

    let reference = reduced::Reference::new(&trim);
    let a9 = reduced::jacobian(&model, &reference, params.jacobian_step);
    let a9c = reduced::jacobian(&model, &reference, params.jacobian_check_step);
    let d = reduced::compare(&a9, &a9c);
    let jacobian_check = JacobianCheck {
        step: params.jacobian_step,
        check_step: params.jacobian_check_step,
        max_relative_difference: d,
        tolerance: params.jacobian_tolerance,
        passed: d <= params.jacobian_tolerance,
    };
    let g = params.gust_direction;
    let dir = Vec3::new(g[0], g[1], 0.0).normalize();
    let b9 = reduced::input_vector(&model, &reference, &dir, params.jacobian_step);
    let modes9 = modes::modes(&a9, &modes::layout_9dof(), vref, thr)?;
    let matching = modes::match_modes(&a5, &a9, &modes5, &modes9, &g, vref)?;

    let five_report = LinearModelReport {
        state_names: five::STATE_NAMES.iter().map(|s| s.to_string()).collect(),
        a: rows(&five.a),
        b: five.b.to_vec(),
        eigenvalues: all_eigenvalues(&a5)?,
        modes: modes5,
    };
    let nine_report = LinearModelReport {
        state_names: reduced::STATE_NAMES.iter().map(|s| s.to_string()).collect(),
        a: dm_rows(&a9),
        b: b9.iter().copied().collect(),
        eigenvalues: all_eigenvalues(&a9)?,
        modes: modes9,
    };
    Ok(LinearAnalysis {
        model,
        trim,
        static_stability: st,
        five,
        five_report,
        a9,
        b9,
        nine_report,
        jacobian_check,
        matching,
        reference,
    })
}

/// The whole analysis: trim, static stability, 5DOF and 9DOF linear models with their modes
/// and metrics, mode matching, gust responses (each configured amplitude and the small check
/// gust; nonlinear, linearised 9DOF and 5DOF) and the decay fit.
pub fn analyse(
    loads: &TableLoads,
    payload: &PayloadParams,
    flight: &FlightParams,
    body: &ParachuteBody,
    params: &StabilityParams,
) -> Result<StabilityReport, StabilityError> {
    let la = linear_analysis(loads, payload, flight, body, params)?;
    let setup = gust::GustSetup {
        model: &la.model,
        reference: &la.reference,
        a9: &la.a9,
        b9: &la.b9,
        five: &la.five,
        params,
        ramp_s: params.ramp_s(la.trim.descent_velocity_mps),
        l_b: payload.cm_offset_m,
    };
    let small_gust = setup.run(params.small_gust_mps)?;
    let mut gust_responses = Vec::new();
    for &a in &params.gust_amplitudes_mps {
        gust_responses.push(setup.run(a)?);
    }
    let slow9 = modes::slowest_pitch_mode(&la.nine_report.modes);
    let slow5 = modes::slowest_pitch_mode(&la.five_report.modes);
    let max_re = modes::max_real_part(&la.nine_report.modes);
    let largest = gust_responses
        .iter()
        .max_by(|a, b| a.amplitude_mps.total_cmp(&b.amplitude_mps));
    let dominant = dominant_mode(&small_gust, &la.nine_report.modes).map(|(_, m)| m);
    // a_sys: the oscillation that carries most of the largest gust's response, and the
    // linear mode it corresponds to. A response the matrix pencil cannot resolve into one
    // dominant oscillation (its largest amplitude under twice the next: a strongly nonlinear
    // swing fitted by several near-equal components) does not define it; the next smaller
    // gust is used then (`a_sys_gust_mps` says which).
    let mut by_size: Vec<&GustResponse> = gust_responses.iter().collect();
    by_size.sort_by(|a, b| b.amplitude_mps.total_cmp(&a.amplitude_mps));
    let oscillations = |g: &GustResponse| {
        g.identified_modes
            .iter()
            .filter(|id| id.omega_rad_s > 1e-3)
            .copied()
            .collect::<Vec<_>>()
    };
    let dominant_oscillation = |g: &GustResponse| {
        let osc = oscillations(g);
        let (first, rest) = osc.split_first()?;
        let resolved = rest
            .iter()
            .all(|id| id.amplitude.abs() * 2.0 <= first.amplitude.abs());
        resolved.then_some(*first)
    };
    // When no gust has one (or there are none), the largest gust's leading oscillation.
    let (env, a_sys_id) = by_size
        .iter()
        .find_map(|g| dominant_oscillation(g).map(|id| (*g, Some(id))))
        .unwrap_or_else(|| {
            let g = largest.unwrap_or(&small_gust);
            (g, oscillations(g).first().copied())
        });
    let a_sys_lin = a_sys_id.and_then(|id| nearest_pitch_mode(&la.nine_report.modes, &id));
    let unstable_modes: Vec<UnstableMode> = la
        .nine_report
        .modes
        .iter()
        .filter(|m| !m.neutral && m.sigma_per_s > 0.0)
        .map(|m| UnstableMode {
            kind: m.kind.clone(),
            growth_per_s: m.sigma_per_s,
            period_s: m.period_s,
            time_to_double_s: m.time_to_double_s,
        })
        .collect();
    let all_decayed = std::iter::once(&small_gust)
        .chain(&gust_responses)
        .all(|g| g.status == gust::GustStatus::Decayed);
    let summary = Summary {
        trim_descent_velocity_mps: la.trim.descent_velocity_mps,
        trim_roll_rate_rad_s: la.trim.roll_rate_rad_s,
        a_sys_per_s: a_sys_id.map(|id| -id.sigma_per_s),
        a_sys_period_s: a_sys_id
            .filter(|id| id.omega_rad_s > 0.0)
            .map(|id| std::f64::consts::TAU / id.omega_rad_s),
        a_sys_gust_mps: a_sys_id.map(|_| env.amplitude_mps),
        a_sys_mode: a_sys_lin.map(|m| m.kind.clone()),
        a_sys_mode_decay_per_s: a_sys_lin.map(|m| -m.sigma_per_s),
        a_sys_mode_period_s: a_sys_lin.and_then(|m| m.period_s),
        envelope_fit_decay_per_s: largest
            .unwrap_or(&small_gust)
            .decay_fit
            .as_ref()
            .map(|f| f.a_per_s),
        slowest_pitch_decay_per_s: slow9.map(|m| -m.sigma_per_s),
        slowest_pitch_period_s: slow9.and_then(|m| m.period_s),
        slowest_pitch_decay_5dof_per_s: slow5.map(|m| -m.sigma_per_s),
        identified_slowest_pitch_decay_per_s: slow9
            .and_then(|m| small_gust.identified_near(m.omega_rad_s))
            .map(|id| -id.sigma_per_s),
        statically_stable: la.static_stability.statically_stable,
        max_eigen_real_part_per_s: max_re,
        dynamically_stable: max_re < 0.0,
        stable: max_re < 0.0 && all_decayed,
        unstable_modes,
        gust_status: gust_responses
            .iter()
            .map(|g| g.status.name().to_string())
            .collect(),
        dominant_pitch_decay_per_s: dominant.map(|m| -m.sigma_per_s),
        dominant_pitch_period_s: dominant.and_then(|m| m.period_s),
        small_gust_pitch_difference_rel: small_gust.comparison.max_pitch_difference_9dof_rel,
        largest_gust_pitch_difference_rel: largest
            .map(|g| g.comparison.max_pitch_difference_9dof_rel),
    };
    Ok(StabilityReport {
        summary,
        trim: la.trim,
        static_stability: la.static_stability,
        five_dof_coefficients: la.five.coefficients,
        five_dof: la.five_report,
        nine_dof: la.nine_report,
        jacobian_check: la.jacobian_check,
        mode_matching: la.matching,
        gust_responses,
        small_gust,
        params: params.clone(),
    })
}

/// The 9DOF pitch mode nearest in frequency to an identified oscillation (within 10 %).
fn nearest_pitch_mode<'a>(modes: &'a [Mode], id: &IdentifiedMode) -> Option<&'a Mode> {
    modes
        .iter()
        .filter(|m| {
            m.pitch && (m.omega_rad_s - id.omega_rad_s).abs() <= 0.1 * m.omega_rad_s.max(1e-9)
        })
        .min_by(|a, b| {
            (a.omega_rad_s - id.omega_rad_s)
                .abs()
                .total_cmp(&(b.omega_rad_s - id.omega_rad_s).abs())
        })
}

/// The identified oscillation of largest amplitude that matches a 9DOF pitch mode, with it.
fn dominant_mode<'a>(g: &GustResponse, modes: &'a [Mode]) -> Option<(f64, &'a Mode)> {
    g.identified_modes
        .iter()
        .filter_map(|id| nearest_pitch_mode(modes, id).map(|m| (id.amplitude, m)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// The paper's default case (the same inputs as `paradyn_flight::default_model`).
pub use paradyn_flight::default_inputs;
