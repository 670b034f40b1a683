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
    let ip = settings.integrator;
    let mut st = Stepper {
        model,
        evals: run.evals,
    };
    let t_end = settings.max_time_s;
    let sdt = settings.sample_dt_s;
    let ls_speed = model.line_stretch_speed;
    let mut k1 = [0.0; N];
    k1.copy_from_slice(&run.k1);
    if run.fresh {
        run.fresh = false;
        if !run.state.is_finite() {
            run.out.reason = StopReason::NonFinite { t_s: run.state.t };
            return finish(run, st.evals);
        }
        // Samples stay on the grid of multiples of sample_dt when the run starts late (after
        // a deployment phase or a coupled opening); the first is the initial state.
        run.n_sample = 1u64.max((run.state.t / sdt * (1.0 + 1e-12)).floor() as u64 + 1);
        if run.report(model, observer, true) == Control::Stop {
            run.out.reason = StopReason::Stopped;
            return finish(run, st.evals);
        }
    }
    loop {
        let s = run.state;
        let out = &mut run.out;
        if s.t >= t_end - 1e-12 {
            out.reason = StopReason::MaxTime;
            break;
        }
        if !run.k1_valid {
            let f = st.f(s.t, &s.y, s.line_stretch_time_s, &mut k1);
            if f > out.max_line_force_n {
                out.max_line_force_n = f;
                out.max_line_force_time_s = s.t;
            }
        }
        run.k1_valid = false;
        // End of this step: clipped to the next sample, breakpoints and max time.
        let h = run.h;
        let tol = 1e-9 * h.max(1e-6);
        let mut te = s.t + h;
        let mut clipped = false;
        let clip = |tb: f64, te: &mut f64, clipped: &mut bool| {
            if tb > s.t + tol && *te >= tb - tol {
                *te = tb;
                *clipped = true;
            }
        };
        clip(run.n_sample as f64 * sdt, &mut te, &mut clipped);
        clip(t_end, &mut te, &mut clipped);
        match s.line_stretch_time_s {
            Some(tls) => clip(tls + model.fill_time(), &mut te, &mut clipped),
            None => {
                if let Some(tl) = model.line_stretch_time {
                    clip(tl, &mut te, &mut clipped);
                }
            }
        }
        let hh = te - s.t;
        let tls = s.line_stretch_time_s;
        let (mut y_new, next_k1) = match ip.method {
            IntegratorMethod::Rk4 => (st.rk4(s.t, &s.y, &k1, hh, tls), None),
            IntegratorMethod::Dopri5 => {
                let (y5, k7, err, force7) = st.dopri5(s.t, &s.y, &k1, hh, tls, &ip);
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                if err > 1.0 {
                    out.rejected_steps += 1;
                    run.h = hh * fac.min(0.9);
                    run.k1_valid = true; // k1 still holds f(t, y)
                    if run.h < 1e-12 || !err.is_finite() && run.h < 1e-9 {
                        out.reason = StopReason::NonFinite { t_s: s.t };
                        break;
                    }
                    continue;
                }
                let mut h = if clipped {
                    h.max(hh)
                } else {
                    (hh * fac).min(ip.dt_max_s)
                };
                h = h.min(ip.dt_max_s);
                run.h = h;
                let mut y5 = y5;
                renormalize(&mut y5);
                (y5, Some((k7, force7)))
            }
        };
        if !y_new.iter().all(|v| v.is_finite()) {
            out.reason = StopReason::NonFinite { t_s: s.t };
            break;
        }
        let mut t_new = te;
        let mut new_tls = tls;
        let mut rhs_changed = false;
        // Line stretch by speed: the first crossing of the joint airspeed.
        if tls.is_none() && model.line_stretch_time.is_none() {
            let g = |t: f64, y: &[f64; N]| model.joint_airspeed(t, y) - ls_speed;
            if g(t_new, &y_new) >= 0.0 {
                if g(s.t, &s.y) >= 0.0 {
                    new_tls = Some(s.t);
                    // Already fast at release: stretch immediately.
                    y_new = s.y;
                    t_new = s.t;
                } else {
                    let (tau, yl) = st.locate(s.t, &s.y, &k1, hh, tls, &ip, g);
                    y_new = yl;
                    t_new = s.t + tau;
                    new_tls = Some(t_new);
                }
                rhs_changed = true;
            }
        } else if tls.is_none() {
            if let Some(tl) = model.line_stretch_time {
                if t_new >= tl - 1e-12 {
                    t_new = t_new.max(tl);
                    new_tls = Some(tl);
                    rhs_changed = true;
                }
            }
        }
        // Ground impact: the payload nose at z = 0.
        let mut landed = false;
        if settings.stop_at_ground && model.nose_altitude(&y_new) <= 0.0 {
            let g = |_t: f64, y: &[f64; N]| -model.nose_altitude(y);
            let tau_max = t_new - s.t;
            if model.nose_altitude(&s.y) <= 0.0 {
                y_new = s.y;
                t_new = s.t;
            } else {
                let (tau, yl) = st.locate(s.t, &s.y, &k1, tau_max, tls, &ip, g);
                y_new = yl;
                t_new = s.t + tau;
            }
            landed = true;
        }
        if t_new > s.t {
            out.steps += 1;
        }
        let at_sample = (t_new - run.n_sample as f64 * sdt).abs() <= tol;
        let mut s = s;
        s.t = if at_sample {
            run.n_sample as f64 * sdt
        } else {
            t_new
        };
        s.y = y_new;
        s.line_stretch_time_s = new_tls;
        if new_tls != tls {
            out.line_stretch_time_s = new_tls;
        }
        if let Some((k7, force7)) = next_k1 {
            if !rhs_changed && !landed && t_new == te {
                k1 = k7;
                run.k1_valid = true;
                if force7 > out.max_line_force_n {
                    out.max_line_force_n = force7;
                    out.max_line_force_time_s = t_new;
                }
                // The FSAL stage is at the unnormalised y5; the difference is roundoff.
            }
        }
        run.state = s;
        if s.y[2] <= run.last_z - 0.25 || landed {
            run.push_hist();
        }
        if landed {
            let out = &mut run.out;
            out.landed = true;
            out.reason = StopReason::Landed;
            out.landing_time_s = Some(s.t);
            out.landing_position_m = Some([s.y[0], s.y[1]]);
            let _ = run.report(model, observer, false);
            break;
        }
        if at_sample {
            run.n_sample += 1;
            run.k1.copy_from_slice(&k1);
            run.evals = st.evals;
            if run.report(model, observer, true) == Control::Stop {
                run.out.reason = StopReason::Stopped;
                break;
            }
        }
    }
    // The observer always sees the final state (max time off the sample grid, non-finite).
    let s = run.state;
    if s.t != run.last_reported && s.is_finite() && run.out.reason != StopReason::Stopped {
        let _ = run.report(model, observer, false);
    }
    finish(run, st.evals)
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
