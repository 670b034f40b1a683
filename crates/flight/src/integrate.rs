//! Time integration of the 9DOF model: fixed-step RK4 and adaptive Dormand-Prince 5(4),
//! quaternion renormalisation after every step, events located by bisection on re-taken
//! partial steps (line stretch, ground impact, to 1e-7 s), and the [`simulate`] driver.
//!
//! Steps are clipped so that they end exactly on output samples, on a fixed line-stretch time
//! and at the end of inflation (where the right-hand side has a kink), which keeps results
//! independent of the step size and bit-identical for identical inputs. No allocation happens
//! per step (the state is a fixed-size array).

use crate::deploy::{deploy, DeployStop, DeploymentEnd, DeploymentReport};
use crate::loads::LoadModel;
use crate::model::{renormalize, Diagnostics, Model, State, N};
use crate::params::{FlightParams, IntegratorMethod, IntegratorParams};
use serde::{Deserialize, Serialize};

/// Event time tolerance, s.
pub const EVENT_TOLERANCE_S: f64 = 1e-7;
/// Height over which the steady descent velocity is averaged, m.
pub const STEADY_DESCENT_WINDOW_M: f64 = 50.0;

/// Settings of one run (from `flight.integrator`, `max_time_s`, `sample_dt_s`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSettings {
    /// Integrator.
    pub integrator: IntegratorParams,
    /// Maximum time, s.
    pub max_time_s: f64,
    /// Output interval, s.
    pub sample_dt_s: f64,
    /// Stop at ground impact (false: fly on through z = 0, for verification runs).
    pub stop_at_ground: bool,
}

impl RunSettings {
    /// From validated flight params.
    pub fn from_params(p: &FlightParams) -> Self {
        Self {
            integrator: p.integrator,
            max_time_s: p.max_time_s,
            sample_dt_s: p.sample_dt_s,
            stop_at_ground: true,
        }
    }
}

/// What the observer wants after a sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Go on.
    Continue,
    /// Stop the run (e.g. Ctrl-C).
    Stop,
}

/// One output sample handed to the observer.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Time, s.
    pub t: f64,
    /// State.
    pub state: &'a State,
    /// Diagnostics.
    pub diagnostics: &'a Diagnostics,
    /// The integration at this sample, from which [`simulate_resumed`] continues the run
    /// bit-identically (a checkpoint); `None` in the deployment phase.
    pub resume: Option<&'a Integration>,
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum StopReason {
    /// The payload nose reached the ground.
    Landed,
    /// `max_time_s` reached.
    MaxTime,
    /// The observer asked to stop.
    Stopped,
    /// The state became non-finite; `t_s` is the time of the last finite state.
    NonFinite {
        /// Time of the last finite state, s.
        t_s: f64,
    },
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Landed => write!(f, "the payload reached the ground"),
            Self::MaxTime => write!(f, "the time limit was reached"),
            Self::Stopped => write!(f, "the run was stopped"),
            Self::NonFinite { t_s } => {
                write!(f, "the state became non-finite after t = {t_s:.3} s")
            }
        }
    }
}

/// Result of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Why it stopped.
    pub reason: StopReason,
    /// True when it landed.
    pub landed: bool,
    /// Time of ground impact, s.
    pub landing_time_s: Option<f64>,
    /// Joint position `[east, north]` at ground impact, m.
    pub landing_position_m: Option<[f64; 2]>,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (dopri5).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// Largest joint (line) force seen at step points, N.
    pub max_line_force_n: f64,
    /// Time of that force, s.
    pub max_line_force_time_s: f64,
    /// Line-stretch time, s.
    pub line_stretch_time_s: Option<f64>,
    /// Mean vertical speed of O over the last 50 m of altitude before impact, m/s (positive
    /// down).
    pub steady_descent_velocity_mps: Option<f64>,
    /// Final state.
    pub final_state: State,
    /// The release and deployment phase, when the run started from `flight.release`.
    pub deployment: Option<DeploymentReport>,
}

impl Outcome {
    /// An outcome that ends at `state` for `reason` before any 9DOF step.
    fn at(state: State, reason: StopReason) -> Self {
        Self {
            reason,
            landed: reason == StopReason::Landed,
            landing_time_s: (reason == StopReason::Landed).then_some(state.t),
            landing_position_m: (reason == StopReason::Landed).then_some([state.y[0], state.y[1]]),
            steps: 0,
            rejected_steps: 0,
            rhs_evaluations: 0,
            max_line_force_n: 0.0,
            max_line_force_time_s: 0.0,
            line_stretch_time_s: state.line_stretch_time_s,
            steady_descent_velocity_mps: None,
            final_state: state,
            deployment: None,
        }
    }
}

/// Workspace and counters of one integration (never serialised).
struct Stepper<'a, L: LoadModel> {
    model: &'a Model<L>,
    evals: u64,
}

// Dormand-Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

#[inline]
fn axpy(y: &[f64; N], terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (c, k) in terms {
        for i in 0..N {
            out[i] += c * k[i];
        }
    }
    out
}

impl<L: LoadModel> Stepper<'_, L> {
    #[inline]
    fn f(&mut self, t: f64, y: &[f64; N], tls: Option<f64>, dy: &mut [f64; N]) -> f64 {
        self.evals += 1;
        self.model.derivatives(t, y, tls, dy)
    }

    /// One classical RK4 step of size h; `k1` is f(t, y).
    fn rk4(&mut self, t: f64, y: &[f64; N], k1: &[f64; N], h: f64, tls: Option<f64>) -> [f64; N] {
        let mut k2 = [0.0; N];
        let mut k3 = [0.0; N];
        let mut k4 = [0.0; N];
        self.f(t + 0.5 * h, &axpy(y, &[(0.5 * h, k1)]), tls, &mut k2);
        self.f(t + 0.5 * h, &axpy(y, &[(0.5 * h, &k2)]), tls, &mut k3);
        self.f(t + h, &axpy(y, &[(h, &k3)]), tls, &mut k4);
        let mut out = axpy(
            y,
            &[
                (h / 6.0, k1),
                (h / 3.0, &k2),
                (h / 3.0, &k3),
                (h / 6.0, &k4),
            ],
        );
        renormalize(&mut out);
        out
    }

    /// One Dormand-Prince step; returns (y5, k7 = f(t+h, y5) before renormalisation, error
    /// norm).
    fn dopri5(
        &mut self,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
        tls: Option<f64>,
        ip: &IntegratorParams,
    ) -> ([f64; N], [f64; N], f64, f64) {
        let mut k2 = [0.0; N];
        let mut k3 = [0.0; N];
        let mut k4 = [0.0; N];
        let mut k5 = [0.0; N];
        let mut k6 = [0.0; N];
        let mut k7 = [0.0; N];
        self.f(t + C2 * h, &axpy(y, &[(h * A21, k1)]), tls, &mut k2);
        self.f(
            t + C3 * h,
            &axpy(y, &[(h * A31, k1), (h * A32, &k2)]),
            tls,
            &mut k3,
        );
        self.f(
            t + C4 * h,
            &axpy(y, &[(h * A41, k1), (h * A42, &k2), (h * A43, &k3)]),
            tls,
            &mut k4,
        );
        self.f(
            t + C5 * h,
            &axpy(
                y,
                &[
                    (h * A51, k1),
                    (h * A52, &k2),
                    (h * A53, &k3),
                    (h * A54, &k4),
                ],
            ),
            tls,
            &mut k5,
        );
        self.f(
            t + h,
            &axpy(
                y,
                &[
                    (h * A61, k1),
                    (h * A62, &k2),
                    (h * A63, &k3),
                    (h * A64, &k4),
                    (h * A65, &k5),
                ],
            ),
            tls,
            &mut k6,
        );
        let y5 = axpy(
            y,
            &[
                (h * B1, k1),
                (h * B3, &k3),
                (h * B4, &k4),
                (h * B5, &k5),
                (h * B6, &k6),
            ],
        );
        let force7 = self.f(t + h, &y5, tls, &mut k7);
        let mut err2 = 0.0;
        for i in 0..N {
            let e =
                h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            let sc = ip.atol + ip.rtol * y[i].abs().max(y5[i].abs());
            err2 += (e / sc) * (e / sc);
        }
        let err = (err2 / N as f64).sqrt();
        (
            y5,
            k7,
            if err.is_finite() { err } else { f64::INFINITY },
            force7,
        )
    }

    /// A single step of size h from (t, y) with the configured method (used for event
    /// location; dopri5 takes its 5th-order solution without step control).
    fn partial(
        &mut self,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
        tls: Option<f64>,
        ip: &IntegratorParams,
    ) -> [f64; N] {
        match ip.method {
            IntegratorMethod::Rk4 => self.rk4(t, y, k1, h, tls),
            IntegratorMethod::Dopri5 => {
                let (mut y5, _, _, _) = self.dopri5(t, y, k1, h, tls, ip);
                renormalize(&mut y5);
                y5
            }
        }
    }

    /// Bisection for the first root of `g` in (0, h], g(0) < 0 <= g(h) assumed; returns the
    /// step size and the state there.
    #[allow(clippy::too_many_arguments)]
    fn locate<G: Fn(f64, &[f64; N]) -> f64>(
        &mut self,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
        tls: Option<f64>,
        ip: &IntegratorParams,
        g: G,
    ) -> (f64, [f64; N]) {
        let (mut lo, mut hi) = (0.0, h);
        let mut y_hi = self.partial(t, y, k1, h, tls, ip);
        while hi - lo > EVENT_TOLERANCE_S {
            let mid = 0.5 * (lo + hi);
            let ym = self.partial(t, y, k1, mid, tls, ip);
            if g(t + mid, &ym) >= 0.0 {
                hi = mid;
                y_hi = ym;
            } else {
                lo = mid;
            }
        }
        (hi, y_hi)
    }
}

/// Run the flight from the initial state in `params.initial` to landing, `max_time_s`, an
/// observer stop or a non-finite state. The observer is called at t = 0, at every multiple of
/// `sample_dt_s` and at the final time.
pub fn simulate<L: LoadModel, F: FnMut(&Sample) -> Control>(
    model: &Model<L>,
    params: &FlightParams,
    observer: F,
) -> Outcome {
    simulate_with(model, params, &RunSettings::from_params(params), observer)
}

/// [`simulate`] with other run settings (integrator, sample interval, end time), e.g. the
/// planning analyses' fast preset: from `params.initial`, or from `params.release` through
/// the deployment phase.
pub fn simulate_with<L: LoadModel, F: FnMut(&Sample) -> Control>(
    model: &Model<L>,
    params: &FlightParams,
    settings: &RunSettings,
    observer: F,
) -> Outcome {
    match &params.release {
        None => simulate_from(
            model,
            settings,
            model.initial_state(&params.initial),
            observer,
        ),
        Some(rel) => simulate_released(model, settings, rel, observer),
    }
}

/// Release from an aircraft: the deployment phase (crate::deploy) to the end of the snatch,
/// then the 9DOF model to the end.
fn simulate_released<L: LoadModel, F: FnMut(&Sample) -> Control>(
    model: &Model<L>,
    settings: &RunSettings,
    rel: &crate::params::ReleaseParams,
    mut observer: F,
) -> Outcome {
    let (end, report) = deploy(
        model,
        rel,
        settings.max_time_s,
        settings.sample_dt_s,
        |s, d| {
            observer(&Sample {
                t: s.t,
                state: s,
                diagnostics: d,
                resume: None,
            }) == Control::Continue
        },
    );
    match end {
        DeploymentEnd::Handover(s) => {
            let mut run = Integration::start(settings, s);
            run.deployment = Some(report);
            simulate_resumed(model, settings, run, &mut observer)
        }
        DeploymentEnd::Landed(s) => with_deployment(Outcome::at(s, StopReason::Landed), report),
        DeploymentEnd::Stopped(s, why) => with_deployment(
            Outcome::at(
                s,
                match why {
                    DeployStop::Observer => StopReason::Stopped,
                    DeployStop::MaxTime => StopReason::MaxTime,
                    DeployStop::NonFinite => StopReason::NonFinite { t_s: s.t },
                },
            ),
            report,
        ),
    }
}

/// The outcome with the deployment phase's report merged in (its snatch force counts for the
/// largest line force).
fn with_deployment(mut out: Outcome, report: DeploymentReport) -> Outcome {
    if report.snatch_force_n > out.max_line_force_n {
        out.max_line_force_n = report.snatch_force_n;
        out.max_line_force_time_s = report.snatch_time_s;
    }
    if report.line_stretch_time_s > 0.0 || report.snatch_force_n > 0.0 {
        out.line_stretch_time_s = Some(report.line_stretch_time_s);
    }
    out.deployment = Some(report);
    out
}

/// Length of the descent-history ring (samples of `(t, z_O)` every 0.25 m of drop).
const HIST: usize = 8192;

/// The 9DOF integration between two steps: everything the loop of [`simulate_from`] carries,
/// so that a run continued from a copy taken at a sample ([`Sample::resume`]) is
/// bit-identical to one that never stopped (checkpoints, `paradyn resume`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Integration {
    /// The state.
    pub state: State,
    /// Step size for the next step, s.
    h: f64,
    /// Right-hand side at the state, when `k1_valid` (the FSAL stage of dopri5).
    k1: Vec<f64>,
    k1_valid: bool,
    /// Index of the next output sample.
    n_sample: u64,
    /// The outcome so far (counters, largest line force, line stretch).
    #[serde(with = "outcome_in_progress")]
    out: Outcome,
    /// Descent history ring, its fill and head, and z_O at its last entry.
    hist: Vec<(f64, f64)>,
    hist_len: usize,
    hist_head: usize,
    last_z: f64,
    /// Right-hand-side evaluations so far.
    evals: u64,
    /// Time of the last state handed to the observer, s.
    last_reported: f64,
    /// The deployment phase's report, merged into the outcome at the end.
    deployment: Option<DeploymentReport>,
    /// Not yet started: the initial state is still to be checked and reported.
    fresh: bool,
}

impl Integration {
    /// A run from `initial` (renormalised), not yet started.
    fn start(settings: &RunSettings, initial: State) -> Self {
        let mut s = initial;
        s.renormalize();
        let ip = settings.integrator;
        let mut run = Self {
            state: s,
            h: match ip.method {
                IntegratorMethod::Rk4 => ip.dt_s,
                IntegratorMethod::Dopri5 => ip.dt_initial_s,
            },
            k1: vec![0.0; N],
            k1_valid: false,
            n_sample: 0,
            out: Outcome {
                reason: StopReason::MaxTime,
                landed: false,
                landing_time_s: None,
                landing_position_m: None,
                steps: 0,
                rejected_steps: 0,
                rhs_evaluations: 0,
                max_line_force_n: 0.0,
                max_line_force_time_s: 0.0,
                line_stretch_time_s: s.line_stretch_time_s,
                steady_descent_velocity_mps: None,
                final_state: s,
                deployment: None,
            },
            hist: vec![(0.0, 0.0); HIST],
            hist_len: 0,
            hist_head: 0,
            last_z: s.y[2],
            evals: 0,
            last_reported: f64::NAN,
            deployment: None,
            fresh: true,
        };
        run.push_hist();
        run
    }

    /// Record `(t, z_O)` of the state in the descent history.
    fn push_hist(&mut self) {
        self.hist[self.hist_head] = (self.state.t, self.state.y[2]);
        self.hist_head = (self.hist_head + 1) % HIST;
        self.hist_len = (self.hist_len + 1).min(HIST);
        self.last_z = self.state.y[2];
    }

    /// Hand the state to the observer; `resumable`: the loop goes on from here (a sample, not
    /// the final state), so the observer may take a checkpoint.
    fn report<L: LoadModel, F: FnMut(&Sample) -> Control>(
        &mut self,
        model: &Model<L>,
        observer: &mut F,
        resumable: bool,
    ) -> Control {
        self.last_reported = self.state.t;
        let d = model.diagnostics(&self.state);
        observer(&Sample {
            t: self.state.t,
            state: &self.state,
            diagnostics: &d,
            resume: resumable.then_some(&*self),
        })
    }
}

/// The serde form of an [`Outcome`] inside a running [`Integration`]: without the stop reason
/// (always `MaxTime`, the initial value, while the loop runs), whose internally tagged form
/// the non-self-describing bincode of checkpoints cannot read.
mod outcome_in_progress {
    use super::{DeploymentReport, Outcome, State, StopReason};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    struct Counters {
        landed: bool,
        landing_time_s: Option<f64>,
        landing_position_m: Option<[f64; 2]>,
        steps: u64,
        rejected_steps: u64,
        rhs_evaluations: u64,
        max_line_force_n: f64,
        max_line_force_time_s: f64,
        line_stretch_time_s: Option<f64>,
        steady_descent_velocity_mps: Option<f64>,
        final_state: State,
        deployment: Option<DeploymentReport>,
    }

    pub fn serialize<S: Serializer>(o: &Outcome, s: S) -> Result<S::Ok, S::Error> {
        debug_assert_eq!(o.reason, StopReason::MaxTime);
        Counters {
            landed: o.landed,
            landing_time_s: o.landing_time_s,
            landing_position_m: o.landing_position_m,
            steps: o.steps,
            rejected_steps: o.rejected_steps,
            rhs_evaluations: o.rhs_evaluations,
            max_line_force_n: o.max_line_force_n,
            max_line_force_time_s: o.max_line_force_time_s,
            line_stretch_time_s: o.line_stretch_time_s,
            steady_descent_velocity_mps: o.steady_descent_velocity_mps,
            final_state: o.final_state,
            deployment: o.deployment,
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Outcome, D::Error> {
        let c = Counters::deserialize(d)?;
        Ok(Outcome {
            reason: StopReason::MaxTime,
            landed: c.landed,
            landing_time_s: c.landing_time_s,
            landing_position_m: c.landing_position_m,
            steps: c.steps,
            rejected_steps: c.rejected_steps,
            rhs_evaluations: c.rhs_evaluations,
            max_line_force_n: c.max_line_force_n,
            max_line_force_time_s: c.max_line_force_time_s,
            line_stretch_time_s: c.line_stretch_time_s,
            steady_descent_velocity_mps: c.steady_descent_velocity_mps,
            final_state: c.final_state,
            deployment: c.deployment,
        })
    }
}

/// [`simulate`] from a given state and settings.
pub fn simulate_from<L: LoadModel, F: FnMut(&Sample) -> Control>(
    model: &Model<L>,
    settings: &RunSettings,
    initial: State,
    mut observer: F,
) -> Outcome {
    let run = Integration::start(settings, initial);
    simulate_resumed(model, settings, run, &mut observer)
}

/// Continue a run from an [`Integration`] taken at a sample ([`Sample::resume`]) with the same
/// model and settings: the observer sees the samples after it, and the outcome is the one the
/// uninterrupted run would have had.
pub fn simulate_resumed<L: LoadModel, F: FnMut(&Sample) -> Control>(
    model: &Model<L>,
    settings: &RunSettings,
    mut run: Integration,
    mut observer: F,
) -> Outcome {
    let observer = &mut observer;
    let mut st = Stepper {
        model,
        evals: run.evals,
    };
    let mut k1 = [0.0; N];
    k1.copy_from_slice(&run.k1);
    if run.fresh {
        if let Some(reason) = run.begin(model, settings.sample_dt_s, observer) {
            run.out.reason = reason;
            return finish(run, st.evals);
        }
    }
    run.out.reason = loop {
        if let Some(reason) = run.advance(&mut st, settings, &mut k1, observer) {
            break reason;
        }
    };
    // The observer always sees the final state (max time off the sample grid, non-finite).
    let s = run.state;
    if s.t != run.last_reported && s.is_finite() && run.out.reason != StopReason::Stopped {
        let _ = run.report(model, observer, false);
    }
    finish(run, st.evals)
}

/// The end of the next step from state `s` with step size `h`: `t_e = t + h`, pulled back
/// onto a breakpoint `t_b` (in turn the next sample `n dt_s`, `max_time_s`, then the end of
/// inflation `t_ls + t_fill` or a fixed line-stretch time, where the right-hand side has a
/// kink) when `t + tol < t_b <= t_e + tol`, with `tol = 1e-9 max(h, 1e-6)`.
struct StepEnd {
    /// End time, s.
    te: f64,
    /// A breakpoint moved the end.
    clipped: bool,
    /// The time tolerance, s (also the one that puts a step's end on a sample).
    tol: f64,
}

impl StepEnd {
    #[inline]
    fn new<L: LoadModel>(model: &Model<L>, s: &State, h: f64, t_sample: f64, t_end: f64) -> Self {
        let tol = 1e-9 * h.max(1e-6);
        let mut end = Self {
            te: s.t + h,
            clipped: false,
            tol,
        };
        let mut clip = |tb: f64| {
            if tb > s.t + tol && end.te >= tb - tol {
                end.te = tb;
                end.clipped = true;
            }
        };
        clip(t_sample);
        clip(t_end);
        match s.line_stretch_time_s {
            Some(tls) => clip(tls + model.fill_time()),
            None => {
                if let Some(tl) = model.line_stretch_time {
                    clip(tl);
                }
            }
        }
        end
    }
}

/// Why an attempted step gave no new state.
enum NoStep {
    /// Rejected by the dopri5 error control: try again with the reduced step.
    Retry,
    /// The new state is non-finite, or the step size collapsed.
    Failed,
}

/// An accepted step: the renormalised new `y` and, with dopri5, the FSAL stage
/// `k7 = f(t + h, y5)` (at the unnormalised `y5`) with the line force there.
type Accepted = ([f64; N], Option<([f64; N], f64)>);

/// Where a step ends after its events: line stretch and ground impact.
struct StepTo {
    /// The state vector there.
    y: [f64; N],
    /// Time, s.
    t: f64,
    /// Line-stretch time after the step.
    tls: Option<f64>,
    /// Line stretch happened in the step (the right-hand side changed, so the FSAL stage is
    /// stale).
    rhs_changed: bool,
    /// The payload nose reached the ground.
    landed: bool,
}

impl<L: LoadModel> Stepper<'_, L> {
    /// Line stretch in the step of size `hh` from `s` to `(te, y_new)`. By speed: the first
    /// root of `g = |V_joint air| - V_ls`, located by bisection (at `s` itself when the joint
    /// is already fast enough there); at a fixed time `t_l`: once the step reaches `t_l`.
    #[inline]
    fn line_stretch(
        &mut self,
        s: &State,
        k1: &[f64; N],
        hh: f64,
        ip: &IntegratorParams,
        y_new: [f64; N],
        te: f64,
    ) -> StepTo {
        let model = self.model;
        let tls = s.line_stretch_time_s;
        let mut to = StepTo {
            y: y_new,
            t: te,
            tls,
            rhs_changed: false,
            landed: false,
        };
        if tls.is_none() && model.line_stretch_time.is_none() {
            let ls_speed = model.line_stretch_speed;
            let g = |t: f64, y: &[f64; N]| model.joint_airspeed(t, y) - ls_speed;
            if g(to.t, &to.y) >= 0.0 {
                if g(s.t, &s.y) >= 0.0 {
                    to.tls = Some(s.t);
                    // Already fast at release: stretch immediately.
                    to.y = s.y;
                    to.t = s.t;
                } else {
                    let (tau, yl) = self.locate(s.t, &s.y, k1, hh, tls, ip, g);
                    to.y = yl;
                    to.t = s.t + tau;
                    to.tls = Some(to.t);
                }
                to.rhs_changed = true;
            }
        } else if tls.is_none() {
            if let Some(tl) = model.line_stretch_time {
                if to.t >= tl - 1e-12 {
                    to.t = to.t.max(tl);
                    to.tls = Some(tl);
                    to.rhs_changed = true;
                }
            }
        }
        to
    }

    /// Ground impact in the step from `s` to `to`: the first root of `g = -z_nose` (the
    /// payload nose at z = 0), located by bisection (at `s` itself when the nose is already
    /// at or below the ground there).
    #[inline]
    fn ground_impact(&mut self, s: &State, k1: &[f64; N], ip: &IntegratorParams, to: &mut StepTo) {
        let model = self.model;
        if model.nose_altitude(&to.y) <= 0.0 {
            let g = |_t: f64, y: &[f64; N]| -model.nose_altitude(y);
            let tau_max = to.t - s.t;
            if model.nose_altitude(&s.y) <= 0.0 {
                to.y = s.y;
                to.t = s.t;
            } else {
                let (tau, yl) = self.locate(s.t, &s.y, k1, tau_max, s.line_stretch_time_s, ip, g);
                to.y = yl;
                to.t = s.t + tau;
            }
            to.landed = true;
        }
    }
}

impl Integration {
    /// Start a fresh run: check the initial state, put the sample counter on the grid of
    /// multiples of `sdt` (also when the run starts late, after a deployment phase or a coupled
    /// opening: the next sample is `n = max(1, floor(t / sdt (1 + 1e-12)) + 1)`) and report the
    /// initial state. Returns the stop reason when the run ends right here.
    fn begin<L: LoadModel, F: FnMut(&Sample) -> Control>(
        &mut self,
        model: &Model<L>,
        sdt: f64,
        observer: &mut F,
    ) -> Option<StopReason> {
        self.fresh = false;
        if !self.state.is_finite() {
            return Some(StopReason::NonFinite { t_s: self.state.t });
        }
        self.n_sample = 1u64.max((self.state.t / sdt * (1.0 + 1e-12)).floor() as u64 + 1);
        if self.report(model, observer, true) == Control::Stop {
            return Some(StopReason::Stopped);
        }
        None
    }

    /// One pass of the loop: a step (or a rejected attempt) with its events, recorded and
    /// reported. Returns the stop reason when the run ends.
    #[inline]
    fn advance<L: LoadModel, F: FnMut(&Sample) -> Control>(
        &mut self,
        st: &mut Stepper<L>,
        settings: &RunSettings,
        k1: &mut [f64; N],
        observer: &mut F,
    ) -> Option<StopReason> {
        let model = st.model;
        let ip = &settings.integrator;
        let sdt = settings.sample_dt_s;
        let s = self.state;
        if s.t >= settings.max_time_s - 1e-12 {
            return Some(StopReason::MaxTime);
        }
        if !self.k1_valid {
            self.rhs_at_state(st, k1);
        }
        self.k1_valid = false;
        let end = StepEnd::new(
            model,
            &s,
            self.h,
            self.n_sample as f64 * sdt,
            settings.max_time_s,
        );
        let hh = end.te - s.t;
        let (y_new, fsal) = match self.attempt(st, &s, k1, hh, end.clipped, ip) {
            Ok(step) => step,
            Err(NoStep::Retry) => return None,
            Err(NoStep::Failed) => return Some(StopReason::NonFinite { t_s: s.t }),
        };
        let mut to = st.line_stretch(&s, k1, hh, ip, y_new, end.te);
        if settings.stop_at_ground {
            st.ground_impact(&s, k1, ip, &mut to);
        }
        let at_sample = self.accept(s, &to, &end, sdt, fsal, k1);
        if to.landed {
            return Some(self.land(model, observer));
        }
        if at_sample {
            return self.sample(model, observer, k1, st.evals);
        }
        None
    }

    /// `k1 = f(t, y)` at the state (when the FSAL stage cannot be reused), counting the line
    /// force there towards the largest.
    #[inline]
    fn rhs_at_state<L: LoadModel>(&mut self, st: &mut Stepper<L>, k1: &mut [f64; N]) {
        let s = &self.state;
        let f = st.f(s.t, &s.y, s.line_stretch_time_s, k1);
        if f > self.out.max_line_force_n {
            self.out.max_line_force_n = f;
            self.out.max_line_force_time_s = s.t;
        }
    }

    /// One step of size `hh` from `s` with the configured method. dopri5 controls the step
    /// with the factor `fac = clamp(0.9 err^(-1/5), 0.2, 5)` (5 at `err = 0`): rejected
    /// (`err > 1`) it retries with `h = hh min(fac, 0.9)` and fails when that falls below
    /// 1e-12 s (1e-9 s for a non-finite error); accepted, the next step is
    /// `min(hh fac, dt_max)`, or `min(max(h, hh), dt_max)` after a step clipped to a
    /// breakpoint.
    #[inline]
    fn attempt<L: LoadModel>(
        &mut self,
        st: &mut Stepper<L>,
        s: &State,
        k1: &[f64; N],
        hh: f64,
        clipped: bool,
        ip: &IntegratorParams,
    ) -> Result<Accepted, NoStep> {
        let tls = s.line_stretch_time_s;
        let (y_new, fsal) = match ip.method {
            IntegratorMethod::Rk4 => (st.rk4(s.t, &s.y, k1, hh, tls), None),
            IntegratorMethod::Dopri5 => {
                let (y5, k7, err, force7) = st.dopri5(s.t, &s.y, k1, hh, tls, ip);
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                if err > 1.0 {
                    self.out.rejected_steps += 1;
                    self.h = hh * fac.min(0.9);
                    self.k1_valid = true; // k1 still holds f(t, y)
                    return if self.h < 1e-12 || !err.is_finite() && self.h < 1e-9 {
                        Err(NoStep::Failed)
                    } else {
                        Err(NoStep::Retry)
                    };
                }
                let h = self.h;
                let mut h = if clipped {
                    h.max(hh)
                } else {
                    (hh * fac).min(ip.dt_max_s)
                };
                h = h.min(ip.dt_max_s);
                self.h = h;
                let mut y5 = y5;
                renormalize(&mut y5);
                (y5, Some((k7, force7)))
            }
        };
        if !y_new.iter().all(|v| v.is_finite()) {
            return Err(NoStep::Failed);
        }
        Ok((y_new, fsal))
    }

    /// Take the step from `s` to `to`: count it, put its time exactly on the sample `n dt_s`
    /// when within `end.tol` of it, record line stretch, keep the dopri5 FSAL stage as the
    /// next `k1` when the step ended where it was computed (no event) and add `(t, z_O)` to
    /// the descent history every 0.25 m of drop and at landing. Returns whether the new state
    /// is a sample.
    #[inline]
    fn accept(
        &mut self,
        s: State,
        to: &StepTo,
        end: &StepEnd,
        sdt: f64,
        fsal: Option<([f64; N], f64)>,
        k1: &mut [f64; N],
    ) -> bool {
        let out = &mut self.out;
        if to.t > s.t {
            out.steps += 1;
        }
        let t_sample = self.n_sample as f64 * sdt;
        let at_sample = (to.t - t_sample).abs() <= end.tol;
        let mut s_new = s;
        s_new.t = if at_sample { t_sample } else { to.t };
        s_new.y = to.y;
        s_new.line_stretch_time_s = to.tls;
        if to.tls != s.line_stretch_time_s {
            out.line_stretch_time_s = to.tls;
        }
        if let Some((k7, force7)) = fsal {
            if !to.rhs_changed && !to.landed && to.t == end.te {
                *k1 = k7;
                self.k1_valid = true;
                if force7 > out.max_line_force_n {
                    out.max_line_force_n = force7;
                    out.max_line_force_time_s = to.t;
                }
                // The FSAL stage is at the unnormalised y5; the difference is roundoff.
            }
        }
        self.state = s_new;
        if s_new.y[2] <= self.last_z - 0.25 || to.landed {
            self.push_hist();
        }
        at_sample
    }

    /// Landed: record the impact time and point, report the final state.
    fn land<L: LoadModel, F: FnMut(&Sample) -> Control>(
        &mut self,
        model: &Model<L>,
        observer: &mut F,
    ) -> StopReason {
        let s = self.state;
        let out = &mut self.out;
        out.landed = true;
        out.reason = StopReason::Landed;
        out.landing_time_s = Some(s.t);
        out.landing_position_m = Some([s.y[0], s.y[1]]);
        let _ = self.report(model, observer, false);
        StopReason::Landed
    }

    /// At a sample: move on to the next one, keep `k1` and the evaluation count for a
    /// checkpoint and report (the run stops when the observer says so).
    fn sample<L: LoadModel, F: FnMut(&Sample) -> Control>(
        &mut self,
        model: &Model<L>,
        observer: &mut F,
        k1: &[f64; N],
        evals: u64,
    ) -> Option<StopReason> {
        self.n_sample += 1;
        self.k1.copy_from_slice(k1);
        self.evals = evals;
        (self.report(model, observer, true) == Control::Stop).then_some(StopReason::Stopped)
    }
}

/// The outcome of a finished loop: the steady descent from the history, the counters, the
/// deployment phase merged in.
fn finish(run: Integration, evals: u64) -> Outcome {
    let mut out = run.out;
    // Steady descent: 50 m over the time O took to drop its last 50 m.
    if out.landed && run.hist_len >= 2 {
        let idx = |k: usize| run.hist[(run.hist_head + HIST - 1 - k) % HIST]; // k = 0 newest
        let (t_l, z_l) = idx(0);
        let z_top = z_l + STEADY_DESCENT_WINDOW_M;
        for k in 1..run.hist_len {
            let (t1, z1) = idx(k);
            if z1 >= z_top {
                let (t0, z0) = idx(k - 1);
                let t_cross = if z1 == z0 {
                    t1
                } else {
                    t1 + (t0 - t1) * (z1 - z_top) / (z1 - z0)
                };
                if t_l > t_cross {
                    out.steady_descent_velocity_mps =
                        Some(STEADY_DESCENT_WINDOW_M / (t_l - t_cross));
                }
                break;
            }
        }
    }
    out.rhs_evaluations = evals;
    out.final_state = run.state;
    match run.deployment {
        Some(r) => with_deployment(out, r),
        None => out,
    }
}

/// Report of one [`step`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StepReport {
    /// Joint (line) force magnitude at the start of the step, N.
    pub line_force_n: f64,
    /// False when the new state would be non-finite (the state is then left unchanged).
    pub finite: bool,
    /// Line stretch happened inside this step (the step then ends exactly there).
    pub line_stretch: bool,
    /// The payload nose is at or below the ground after the step.
    pub below_ground: bool,
    /// Right-hand-side evaluations used.
    pub rhs_evaluations: u64,
}

/// Advance `state` by one classical RK4 step of `dt` (the entry point of an outer coupled
/// loop, e.g. FSI: the load model then returns the loads of the current fluid-structure
/// step). Quaternions are renormalised; line stretch by speed is located inside the step by
/// bisection and the step ends there (`state.t` shows how far it got). Does not allocate and
/// does not fail: a non-finite result leaves the state untouched and says so.
pub fn step<L: LoadModel>(model: &Model<L>, state: &mut State, dt: f64) -> StepReport {
    let ip = IntegratorParams {
        method: IntegratorMethod::Rk4,
        dt_s: dt,
        ..Default::default()
    };
    let mut st = Stepper { model, evals: 0 };
    let mut k1 = [0.0; N];
    let tls = state.line_stretch_time_s;
    let line_force_n = st.f(state.t, &state.y, tls, &mut k1);
    let mut h = dt;
    if let Some(ts) = tls {
        // End exactly at the end of inflation, where the right-hand side has a kink.
        let te = ts + model.fill_time();
        if te > state.t && te < state.t + dt {
            h = te - state.t;
        }
    }
    let mut y = st.rk4(state.t, &state.y, &k1, h, tls);
    let mut report = StepReport {
        line_force_n,
        finite: true,
        ..Default::default()
    };
    if !y.iter().all(|v| v.is_finite()) {
        report.finite = false;
        report.rhs_evaluations = st.evals;
        return report;
    }
    let mut t_new = state.t + h;
    let mut new_tls = tls;
    if tls.is_none() {
        match model.line_stretch_time {
            Some(tl) if tl <= t_new => {
                if tl > state.t {
                    y = st.rk4(state.t, &state.y, &k1, tl - state.t, tls);
                    t_new = tl;
                }
                new_tls = Some(tl.max(state.t));
                report.line_stretch = true;
            }
            Some(_) => {}
            None => {
                let g =
                    |t: f64, y: &[f64; N]| model.joint_airspeed(t, y) - model.line_stretch_speed;
                if g(t_new, &y) >= 0.0 {
                    if g(state.t, &state.y) >= 0.0 {
                        y = state.y;
                        t_new = state.t;
                    } else {
                        let (tau, yl) = st.locate(state.t, &state.y, &k1, h, tls, &ip, g);
                        y = yl;
                        t_new = state.t + tau;
                    }
                    new_tls = Some(t_new);
                    report.line_stretch = true;
                }
            }
        }
    }
    state.y = y;
    state.t = t_new;
    state.line_stretch_time_s = new_tls;
    report.below_ground = model.nose_altitude(&state.y) <= 0.0;
    report.rhs_evaluations = st.evals;
    report
}
