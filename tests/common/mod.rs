//! Shared by the trace tests: one case traced to MCAP in memory, and the same case recorded by
//! a `MemoryRecorder` to compare with.

use std::io::Cursor;
use tethermc::physics::metrics::Metrics;
use tethermc::physics::params::{Params, Scenario};
use tethermc::physics::recorder::MemoryRecorder;
use tethermc::physics::sim::{simulate, SimOptions};
use tethermc::trace::{McapRecorder, RunInfo};

/// A short run of a scenario with some parameters set.
pub struct Case {
    pub scenario: Scenario,
    pub params: Params,
    pub options: SimOptions,
    pub interval_s: f64,
}

impl Case {
    pub fn new(scenario: Scenario, sets: &[(&str, f64)], duration_s: f64, interval_s: f64) -> Self {
        let mut params = Params::nominal(scenario);
        for (name, value) in sets {
            params.set(name, *value).unwrap();
        }
        let mut options = SimOptions::for_scenario(scenario);
        options.duration_s = duration_s;
        Case {
            scenario,
            params,
            options,
            interval_s,
        }
    }

    /// The 600-s start of the deployment at 1 Hz: no events.
    pub fn deployment_start() -> Self {
        Self::new(Scenario::Deployment, &[], 600.0, 1.0)
    }

    /// The deployment up to 4600 s at 0.1 Hz: the switch to phase II at about 4478 s.
    pub fn deployment_to_phase_2() -> Self {
        Self::new(Scenario::Deployment, &[], 4600.0, 10.0)
    }

    /// Station-keeping from the unmatched start: both tethers go slack near 94 s.
    pub fn unmatched_start() -> Self {
        Self::new(
            Scenario::Stationkeeping,
            &[("unmatched_start", 1.0)],
            300.0,
            0.5,
        )
    }

    /// The crawl scenario to 3000 s at 0.1 Hz, with accelerometer errors: from 2,000 s the
    /// crawler heads for 1e-3 g.
    pub fn crawl_start() -> Self {
        Self::new(
            Scenario::Crawl,
            &[("accel_bias_g", 2e-9), ("accel_noise_g_rt_hz", 1e-8)],
            3000.0,
            10.0,
        )
    }

    /// The MCAP bytes of the run.
    pub fn trace(&self) -> Vec<u8> {
        let info = RunInfo {
            scenario: self.scenario,
            params: &self.params,
            options: &self.options,
        };
        let mut rec = McapRecorder::new(Cursor::new(Vec::new()), self.interval_s, &info).unwrap();
        let result = simulate(&self.params, self.scenario, &self.options, &mut rec).unwrap();
        rec.finish(Some(&result.metrics)).unwrap().into_inner()
    }

    /// What a `MemoryRecorder` gets from the same run, and the run's metrics.
    pub fn memory(&self) -> (MemoryRecorder, Metrics) {
        let mut rec = MemoryRecorder::every(self.interval_s);
        let result = simulate(&self.params, self.scenario, &self.options, &mut rec).unwrap();
        (rec, result.metrics)
    }
}
