//! The g-laboratory's crawler: how it moves along the tether (MODEL.md, "The crawler").
//!
//! The crawler passes unstretched length from one tether to the other: with s its
//! displacement from where the run started, positive toward the end platform,
//! l_c1 = (reel 1) + s and l_c2 = (reel 2) - s, so d l_c1/dt = +v_c and d l_c2/dt = -v_c with
//! the reels' laws acting on top. The forces are internal: the C.M. moves as it would without
//! it. A move starts and ends at rest and follows the fastest profile its speed and
//! acceleration limits allow (accelerate, cruise, decelerate); the kinks of that profile are
//! time events of the run, so that no step straddles them.

use std::f64::consts::TAU;

use super::params::Params;

/// What the crawler can do: its speed and acceleration limits, the shortest ramp it makes and
/// where it can go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrawlLimits {
    pub speed_m_s: f64,
    pub accel_m_s2: f64,
    pub ramp_min_s: f64,
    /// The least and the largest displacement s: the lab stays `crawl_margin_m` of commanded
    /// length away from either end (measured on the natural lengths l_sk).
    pub travel_m: [f64; 2],
}

impl CrawlLimits {
    /// The limits of `p`.
    pub fn of(p: &Params) -> Self {
        CrawlLimits {
            speed_m_s: p.crawler.crawl_speed_m_s,
            accel_m_s2: p.crawler.crawl_accel_m_s2,
            ramp_min_s: p.crawler.crawl_ramp_min_s,
            travel_m: [
                p.crawler.crawl_margin_m - p.l_sk1_m,
                p.l_sk2_m - p.crawler.crawl_margin_m,
            ],
        }
    }

    /// `s_m` brought inside the travel limits: the crawler cannot pass an end.
    pub fn clamp(&self, s_m: f64) -> f64 {
        s_m.clamp(self.travel_m[0], self.travel_m[1])
    }
}

/// One move of the crawler from rest at `from_m` to rest at `to_m`, starting at `start_s`; a
/// parked crawler is a move of zero length.
///
/// Speed ramps up and down as a raised cosine, a = (V/T_r) (1 - cos(2 pi tau/T_r)) over a ramp
/// of T_r (peak 2 V/T_r), and cruises at V between: the acceleration is continuous, so the
/// lab's longitudinal mode (about 50 s) is not rung as a step of it would ring it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Move {
    pub start_s: f64,
    pub from_m: f64,
    pub to_m: f64,
    /// Signed top speed V.
    speed_m_s: f64,
    /// Durations of the ramp up (and of the ramp down), T_r, and of the cruise.
    ramp_s: f64,
    cruise_s: f64,
}

impl Move {
    /// The crawler at rest at `s_m`.
    pub const fn parked(s_m: f64) -> Self {
        Move {
            start_s: f64::NEG_INFINITY,
            from_m: s_m,
            to_m: s_m,
            speed_m_s: 0.0,
            ramp_s: 0.0,
            cruise_s: 0.0,
        }
    }

    /// The fastest move from rest at `from_m` to rest at `to_m` (clamped to the travel limits)
    /// starting at `start_s` within the limits: ramps of T_r = max(2 V/a_max, ramp_min), a
    /// cruise at V = v_max when the distance allows one, else none and V as large as the
    /// distance d = V T_r allows.
    pub fn plan(start_s: f64, from_m: f64, to_m: f64, limits: &CrawlLimits) -> Self {
        let to_m = limits.clamp(to_m);
        let d = (to_m - from_m).abs();
        let (v_max, a_max, t_min) = (limits.speed_m_s, limits.accel_m_s2, limits.ramp_min_s);
        let full_ramp_s = (2.0 * v_max / a_max).max(t_min);
        let (speed, ramp_s, cruise_s) = if d >= v_max * full_ramp_s {
            (v_max, full_ramp_s, d / v_max - full_ramp_s)
        } else {
            // No cruise: d = 2 V^2/a_max when the acceleration limits the ramp, else V t_min.
            let v = (0.5 * a_max * d).sqrt();
            if 2.0 * v / a_max >= t_min {
                (v, 2.0 * v / a_max, 0.0)
            } else {
                (d / t_min, t_min, 0.0)
            }
        };
        Move {
            start_s,
            from_m,
            to_m,
            speed_m_s: if d > 0.0 {
                speed.copysign(to_m - from_m)
            } else {
                0.0
            },
            ramp_s: if d > 0.0 { ramp_s } else { 0.0 },
            cruise_s,
        }
    }

    /// When the crawler is at rest at `to_m` again.
    pub fn end_s(&self) -> f64 {
        if self.ramp_s == 0.0 {
            return self.start_s;
        }
        self.start_s + 2.0 * self.ramp_s + self.cruise_s
    }

    /// Whether the crawler is moving at `t_s` (start included, end excluded).
    pub fn is_moving(&self, t_s: f64) -> bool {
        self.ramp_s > 0.0 && t_s >= self.start_s && t_s < self.end_s()
    }

    /// Distance and speed `tau` into a ramp up, both unsigned fractions of V times seconds:
    /// V (tau^2/(2 T_r) + T_r/(4 pi^2) (cos(2 pi tau/T_r) - 1)) and V (tau/T_r - sin(2 pi
    /// tau/T_r)/(2 pi)).
    #[inline(always)]
    fn ramp(&self, tau: f64) -> (f64, f64) {
        let t_r = self.ramp_s;
        let (sin, cos) = (TAU * tau / t_r).sin_cos();
        let k = t_r / TAU;
        (
            0.5 * tau * tau / t_r + k * k / t_r * (cos - 1.0),
            tau / t_r - sin / TAU,
        )
    }

    /// Displacement and speed at `t_s`.
    #[inline(always)]
    pub fn at(&self, t_s: f64) -> (f64, f64) {
        if self.ramp_s == 0.0 || t_s <= self.start_s {
            return (self.from_m, 0.0);
        }
        let v = self.speed_m_s;
        let tau = t_s - self.start_s;
        if tau < self.ramp_s {
            let (p, q) = self.ramp(tau);
            return (self.from_m + v * p, v * q);
        }
        let cruise_end_s = self.ramp_s + self.cruise_s;
        if tau < cruise_end_s {
            return (self.from_m + v * (tau - 0.5 * self.ramp_s), v);
        }
        // The ramp down mirrors the ramp up, counted back from the end.
        let left = (2.0 * self.ramp_s + self.cruise_s - tau).max(0.0);
        let (p, q) = self.ramp(left);
        (self.to_m - v * p, v * q)
    }

    /// Displacement at `t_s`.
    #[inline(always)]
    pub fn position_m(&self, t_s: f64) -> f64 {
        self.at(t_s).0
    }

    /// The first kink of the profile (start, end of the ramp up, end of cruise, end) after
    /// `t_s`; infinite when none is left. The acceleration is continuous there, its rate is
    /// not: the integration stops at each.
    pub fn next_kink_s(&self, t_s: f64) -> f64 {
        if self.ramp_s == 0.0 {
            return f64::INFINITY;
        }
        let s0 = self.start_s;
        let kinks = [
            s0,
            s0 + self.ramp_s,
            s0 + self.ramp_s + self.cruise_s,
            self.end_s(),
        ];
        kinks
            .into_iter()
            .find(|&k| k > t_s)
            .unwrap_or(f64::INFINITY)
    }

    /// Length of the move.
    pub fn travel_m(&self) -> f64 {
        (self.to_m - self.from_m).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: CrawlLimits = CrawlLimits {
        speed_m_s: 0.5,
        accel_m_s2: 0.001,
        ramp_min_s: 300.0,
        travel_m: [-900.0, 9_000.0],
    };

    /// Integrates the speed of `m` by the trapezoidal rule at 10 ms, and checks that the speed
    /// is that of the position (central differences) and within the limits on the way.
    fn integrated_travel_m(m: &Move, limits: &CrawlLimits) -> f64 {
        let dt = 1e-2;
        let n = ((m.end_s() - m.start_s) / dt).ceil() as usize + 10;
        let mut travel = 0.0;
        for k in 0..n {
            let t = m.start_s + k as f64 * dt;
            let (v0, v1) = (m.at(t).1, m.at(t + dt).1);
            travel += 0.5 * (v0 + v1) * dt;
            assert!(v0.abs() <= limits.speed_m_s * (1.0 + 1e-12), "{v0} at {t}");
            assert!(
                (v1 - v0).abs() / dt <= limits.accel_m_s2 * 1.001,
                "accel at {t}"
            );
            let fd = (m.position_m(t + 1e-3) - m.position_m(t - 1e-3)) / 2e-3;
            assert!((fd - v0).abs() < 1e-6, "{fd} vs {v0} at {t}");
        }
        travel
    }

    #[test]
    fn a_long_move_ramps_to_the_top_speed_and_cruises() {
        let m = Move::plan(100.0, 10.0, 2_678.0, &LIMITS);
        // Ramps of 2 V/a = 1,000 s cover V T_r/2 = 250 m each; the rest at 0.5 m/s.
        let cruise_s = (2_668.0 - 500.0) / 0.5;
        assert!((m.end_s() - (100.0 + 2_000.0 + cruise_s)).abs() < 1e-9);
        assert_eq!(m.at(100.0), (10.0, 0.0));
        assert!((m.at(1_100.0).1 - 0.5).abs() < 1e-12);
        assert!((m.position_m(1_100.0) - 260.0).abs() < 1e-9);
        let end = m.at(m.end_s());
        assert!((end.0 - 2_678.0).abs() < 1e-9 && end.1.abs() < 1e-12);
        assert!((integrated_travel_m(&m, &LIMITS) - 2_668.0).abs() < 1e-6);
        // Position, speed and acceleration are continuous at every kink.
        let mut t = m.next_kink_s(m.start_s - 1.0);
        while t.is_finite() {
            let (b, a) = (m.at(t - 1e-6), m.at(t + 1e-6));
            assert!(
                (b.0 - a.0).abs() < 1e-5 && (b.1 - a.1).abs() < 1e-8,
                "at {t}"
            );
            let accel = |t: f64| (m.at(t + 1e-3).1 - m.at(t - 1e-3).1) / 2e-3;
            assert!((accel(t - 0.01) - accel(t + 0.01)).abs() < 1e-6, "at {t}");
            t = m.next_kink_s(t);
        }
    }

    #[test]
    fn short_moves_take_the_shortest_ramps_and_backward_ones_mirror_them() {
        // 10 m: V = sqrt(a d/2) = 0.0707 m/s over ramps of 2 V/a = 141 s, shorter than the
        // least ramp: V = d/300 s instead.
        let m = Move::plan(0.0, 5.0, -5.0, &LIMITS);
        assert!((m.end_s() - 600.0).abs() < 1e-12);
        assert!((m.at(300.0).1 + 10.0 / 300.0).abs() < 1e-12);
        assert!((m.position_m(300.0)).abs() < 1e-12);
        assert!((integrated_travel_m(&m, &LIMITS) + 10.0).abs() < 1e-6);
        assert!(m.is_moving(0.0) && !m.is_moving(600.0));
        // 200 m with no least ramp: the acceleration limits it, 2 V^2/a = d.
        let quick = CrawlLimits {
            ramp_min_s: 0.0,
            ..LIMITS
        };
        let m = Move::plan(0.0, 0.0, 200.0, &quick);
        let v = (0.5 * 0.001 * 200.0_f64).sqrt();
        assert!((m.end_s() - 4.0 * v / 0.001).abs() < 1e-9);
        assert!((integrated_travel_m(&m, &quick) - 200.0).abs() < 1e-6);
    }

    #[test]
    fn travel_limits_stop_the_crawler_before_an_end() {
        let m = Move::plan(0.0, 0.0, 20_000.0, &LIMITS);
        assert_eq!(m.to_m, 9_000.0);
        assert_eq!(m.position_m(1e9), 9_000.0);
        let parked = Move::parked(3.0);
        assert_eq!(parked.at(1e3), (3.0, 0.0));
        assert_eq!(parked.next_kink_s(0.0), f64::INFINITY);
        assert!(!parked.is_moving(0.0));
        let nowhere = Move::plan(5.0, 3.0, 3.0, &LIMITS);
        assert_eq!((nowhere.end_s(), nowhere.at(6.0)), (5.0, (3.0, 0.0)));
    }
}
