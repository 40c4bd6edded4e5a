//! Figs. 4a-f and 5a-f: the quantity on each axis, read off the samples of a run.

use super::runs::PaperRuns;
use crate::physics::params::{Params, Scenario};
use crate::physics::recorder::Sample;
use crate::report::plot::{Axis, Figure, Scale, Shape, BLUE, GREY};

/// A quantity on one axis: its label with the unit, how to read it off a sample, its scale.
#[derive(Clone, Copy)]
struct Quantity {
    label: &'static str,
    value: fn(&Sample, &Params) -> f64,
    scale: Scale,
}

impl Quantity {
    const fn linear(label: &'static str, value: fn(&Sample, &Params) -> f64) -> Self {
        Quantity {
            label,
            value,
            scale: Scale::Linear,
        }
    }
}

const TIME: Quantity = Quantity::linear("time (s)", |s, _| s.t_s);

/// Position of mass `i` relative to the C.M. of the three masses, (x, z).
pub(super) fn relative_to_cm(s: &Sample, p: &Params, i: usize) -> [f64; 2] {
    let m = [p.m1_kg, p.m2_kg, p.m3_kg];
    let cm = |c: usize| (0..3).map(|k| m[k] * s.position_m[k][c]).sum::<f64>() / p.total_mass_kg();
    [s.position_m[i][0] - cm(0), s.position_m[i][1] - cm(1)]
}

/// One figure of the paper.
pub struct PaperFigure {
    /// "4a".
    pub id: &'static str,
    /// Names the file: fig4a-tether1-length.png.
    slug: &'static str,
    /// What it shows, after "Fig. 4a".
    what: &'static str,
    pub scenario: Scenario,
    /// `None`: against time.
    x: Option<Quantity>,
    y: Quantity,
}

/// Figs. 4a-f and 5a-f, in the paper's order.
pub const FIGURES: [PaperFigure; 12] = {
    use Scenario::{Deployment as D, Stationkeeping as S};
    const fn fig(
        id: &'static str,
        slug: &'static str,
        what: &'static str,
        scenario: Scenario,
        y: Quantity,
    ) -> PaperFigure {
        PaperFigure {
            id,
            slug,
            what,
            scenario,
            x: None,
            y,
        }
    }
    [
        fig(
            "4a",
            "tether1-length",
            "Station-keeping: tether 1 length",
            S,
            Quantity::linear("tether 1 length l1 (m)", |s, _| s.l_m[0]),
        ),
        fig(
            "4b",
            "damper1-length",
            "Station-keeping: damper 1 length",
            S,
            Quantity::linear("damper 1 length ld1 (m)", |s, _| s.ld_m[0]),
        ),
        fig(
            "4c",
            "theta",
            "Station-keeping: libration angle",
            S,
            Quantity::linear("libration angle θ (deg)", |s, _| s.theta_deg),
        ),
        fig(
            "4d",
            "eps",
            "Station-keeping: lateral displacement of m2",
            S,
            Quantity::linear("lateral displacement ε (m)", |s, _| s.eps_m),
        ),
        fig(
            "4e",
            "accel-horizontal",
            "Station-keeping: horizontal acceleration at the g-laboratory",
            S,
            Quantity::linear("horizontal acceleration a_x (g)", |s, _| s.accel_lab_g[0]),
        ),
        fig(
            "4f",
            "accel-vertical",
            "Station-keeping: vertical acceleration at the g-laboratory",
            S,
            Quantity::linear("vertical acceleration a_z (g)", |s, _| s.accel_lab_g[1]),
        ),
        fig(
            "5a",
            "tether1-length",
            "Deployment: tether 1 length",
            D,
            Quantity::linear("tether 1 length l1 (m)", |s, _| s.l_m[0]),
        ),
        fig(
            "5b",
            "tether1-speed",
            "Deployment: tether 1 speed",
            D,
            Quantity::linear("tether 1 speed dl1/dt (m/s)", |s, _| s.l_rate_m_s[0]),
        ),
        fig(
            "5c",
            "theta",
            "Deployment: libration angle",
            D,
            Quantity::linear("libration angle θ (deg)", |s, _| s.theta_deg),
        ),
        PaperFigure {
            id: "5d",
            slug: "m1-trajectory",
            what: "Deployment: trajectory of mass 1 relative to the C.M. (side view)",
            scenario: D,
            x: Some(Quantity::linear(
                "x, along the flight direction (m)",
                |s, p| relative_to_cm(s, p, 0)[0],
            )),
            y: Quantity {
                label: "z, toward the Earth (m)",
                value: |s, p| relative_to_cm(s, p, 0)[1],
                scale: Scale::Down,
            },
        },
        fig(
            "5e",
            "eps",
            "Deployment: lateral displacement of m2",
            D,
            Quantity::linear("lateral displacement ε (m)", |s, _| s.eps_m),
        ),
        fig(
            "5f",
            "tension1",
            "Deployment: tension in tether 1",
            D,
            Quantity::linear("tension in tether 1 T1 (N)", |s, _| s.tension_n[0]),
        ),
    ]
};

impl PaperFigure {
    /// "fig4a-tether1-length.png".
    pub fn file(&self) -> String {
        format!("fig{}-{}.png", self.id, self.slug)
    }

    /// "Fig. 4a  Station-keeping: tether 1 length".
    pub fn title(&self) -> String {
        format!("Fig. {}  {}", self.id, self.what)
    }

    /// The figure for `runs`. Time plots of the deployment mark the phase switches.
    pub fn figure(&self, runs: &PaperRuns) -> Figure {
        let run = runs.of(self.scenario);
        let p = &run.params;
        let x = self.x.unwrap_or(TIME);
        let points = run
            .samples
            .iter()
            .map(|s| ((x.value)(s, p), (self.y.value)(s, p)))
            .collect();
        let mut fig = Figure::new(
            &self.title(),
            Axis::new(x.label, x.scale),
            Axis::new(self.y.label, self.y.scale),
        );
        if self.scenario == Scenario::Deployment && self.x.is_none() {
            let m = &run.result.metrics;
            let switches = [m.decel_start_s, m.transition_start_s, m.transition_end_s];
            for (k, t) in switches.into_iter().flatten().enumerate() {
                let label = if k == 0 {
                    "phase switches: t_E, t_T, t_T + ΔT"
                } else {
                    ""
                };
                fig = fig.layer(Shape::VLine(t), GREY, label);
            }
        }
        fig.layer(Shape::Line(points), BLUE, "")
    }
}
