//! The integration methods a run can take, behind one type: DOP853 for runs whose steps
//! accuracy sets, DOPRI5 for runs whose steps a sensor's samples bound.

use super::dopri5::{self, Dopri5};
use super::integrator::{self, Dop853};
use super::step_control::{IntegratorError, Tolerances, Track, Tracked};

/// Which method integrates a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// DOPRI5 where a noisy sensor's samples bound the steps ([`AUTO_MAX_PERIOD_S`]), DOP853
    /// elsewhere.
    #[default]
    Auto,
    /// Dormand-Prince 8(5,3), the reference.
    Dop853,
    /// Dormand-Prince 5(4).
    Dopri5,
}

impl Method {
    /// The method `self` stands for in a run whose sensor changes its held error every
    /// `sample_period_s` (infinite for none).
    pub fn resolve(self, sample_period_s: f64) -> Method {
        match self {
            Method::Auto if sample_period_s <= AUTO_MAX_PERIOD_S => Method::Dopri5,
            Method::Auto => Method::Dop853,
            chosen => chosen,
        }
    }

    /// The largest |h lambda| the method's steps are held to for the fastest mode.
    pub fn stable_h_lambda(self) -> f64 {
        match self {
            Method::Dopri5 => dopri5::STABLE_H_LAMBDA,
            Method::Dop853 | Method::Auto => integrator::STABLE_H_LAMBDA,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Auto => "auto",
            Method::Dop853 => "dop853",
            Method::Dopri5 => "dopri5",
        }
    }
}

/// `Auto` takes DOPRI5 when the sensor's samples come at most this far apart. Each sample ends a
/// step, so the steps are at most a period long, and there DOPRI5 takes 7 evaluations (6 and
/// the restart) where DOP853 takes 13. Measured with theta and eps noise, RHS evaluations per
/// case DOP853/DOPRI5: station-keeping 182,038/98,013 at 1 Hz, 18,237/13,461 at 0.1 Hz,
/// 9,395/12,179 at 0.05 Hz; the deployment 260,064/148,362 at 1 Hz, 41,544/39,537 at 0.1 Hz,
/// 29,972/37,040 at 0.05 Hz (the noiseless runs: 4,670/5,738 and 22,133/29,429).
pub const AUTO_MAX_PERIOD_S: f64 = 10.0;

/// A method in progress; every call goes to the method's own.
#[derive(Debug, Clone)]
pub enum Integrator<const N: usize> {
    Dop853(Dop853<N>),
    Dopri5(Dopri5<N>),
}

/// `$call` on the method inside `$self`.
macro_rules! each {
    ($self:expr, $ig:ident => $call:expr) => {
        match $self {
            Integrator::Dop853($ig) => $call,
            Integrator::Dopri5($ig) => $call,
        }
    };
}

impl<const N: usize> Tracked<N> for Integrator<N> {
    fn track(&self) -> &Track<N> {
        each!(self, ig => ig.track())
    }
    fn track_mut(&mut self) -> &mut Track<N> {
        each!(self, ig => ig.track_mut())
    }
}

impl<const N: usize> Integrator<N> {
    /// Starts `method` (DOP853 or DOPRI5; `Auto` is resolved before) at (t0, y0).
    pub fn new<F, R>(
        method: Method,
        f: &mut F,
        (t0, y0): (f64, [f64; N]),
        tol: Tolerances<N>,
        h_max: f64,
    ) -> Self
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        match method {
            Method::Dopri5 => Integrator::Dopri5(Dopri5::new(f, t0, y0, tol, h_max)),
            Method::Dop853 | Method::Auto => Integrator::Dop853(Dop853::new(f, t0, y0, tol, h_max)),
        }
    }

    /// f at the start and at the end of the last accepted step.
    pub fn slopes(&self) -> (&[f64; N], &[f64; N]) {
        each!(self, ig => ig.slopes())
    }
    /// The method running (never `Auto`).
    pub fn method(&self) -> Method {
        match self {
            Integrator::Dop853(_) => Method::Dop853,
            Integrator::Dopri5(_) => Method::Dopri5,
        }
    }

    /// One accepted step, never beyond `t_limit`; returns what `f` returned at its end.
    #[inline(always)]
    pub fn step<F, R>(&mut self, f: &mut F, t_limit: f64) -> Result<R, IntegratorError>
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        each!(self, ig => ig.step(f, t_limit))
    }

    /// The state at `t` inside the last accepted step.
    pub fn dense<F, R>(&mut self, f: &mut F, t: f64) -> [f64; N]
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        each!(self, ig => ig.dense(f, t))
    }

    /// Moves to (t, y), typically an event, keeping the step proposal.
    pub fn restart<F, R>(&mut self, f: &mut F, t: f64, y: [f64; N])
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        each!(self, ig => ig.restart(f, t, y))
    }

    /// [`Self::restart`] into dynamics that may be stiffer than those the step proposal was
    /// made for (a tether that takes up tension again): the proposal is cut to what `hinit`
    /// would choose at the new point, if that is smaller. Kept as it was, a proposal made while
    /// a tether was slack passes for a step across half a period of the tether's oscillation,
    /// which the error estimate can accept.
    pub fn restart_stiffer<F, R>(&mut self, f: &mut F, t: f64, y: [f64; N])
    where
        F: FnMut(f64, &[f64; N], &mut [f64; N]) -> R,
    {
        self.restart(f, t, y);
        let h0 = each!(self, ig => ig.first_step(f));
        let track = self.track_mut();
        track.h = track.h.min(h0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_resolves_by_the_sample_period_and_a_choice_stays() {
        assert_eq!(Method::Auto.resolve(1.0), Method::Dopri5);
        assert_eq!(Method::Auto.resolve(AUTO_MAX_PERIOD_S), Method::Dopri5);
        assert_eq!(
            Method::Auto.resolve(2.0 * AUTO_MAX_PERIOD_S),
            Method::Dop853
        );
        assert_eq!(Method::Auto.resolve(f64::INFINITY), Method::Dop853);
        assert_eq!(Method::Dop853.resolve(1.0), Method::Dop853);
        assert_eq!(Method::Dopri5.resolve(f64::INFINITY), Method::Dopri5);
    }
}
