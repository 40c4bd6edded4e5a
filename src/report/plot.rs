//! Plot primitives: a [`Figure`] is a title, two labelled axes and a list of [`Layer`]s (lines,
//! points, bands, bars, error bars, marker lines), drawn by plotters into an RGB buffer and
//! encoded as PNG bytes. Log and downward axes are transforms of the data onto a linear
//! plotters axis, with tick labels in data units, so every figure is drawn by one code path.

use super::number;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::ops::Range;
use std::sync::Once;

/// The only font of every figure (assets/README.md): plotters has no font of its own here.
const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FONT: &str = "sans-serif";

/// Pixel size of every figure.
pub const SIZE: (u32, u32) = (900, 520);

pub const BLUE: RGBColor = RGBColor(31, 119, 180);
pub const ORANGE: RGBColor = RGBColor(255, 127, 14);
pub const GREEN: RGBColor = RGBColor(44, 160, 44);
pub const RED: RGBColor = RGBColor(214, 39, 40);
pub const PURPLE: RGBColor = RGBColor(148, 103, 189);
pub const GREY: RGBColor = RGBColor(150, 150, 150);
pub const DARK: RGBColor = RGBColor(30, 30, 30);
/// Colours of successive series (worst cases, ...); red is kept for requirements and failures.
pub const PALETTE: [RGBColor; 3] = [ORANGE, PURPLE, GREEN];

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("drawing '{title}': {message}")]
    Draw { title: String, message: String },
    #[error("encoding the PNG of '{title}'")]
    Png {
        title: String,
        source: png::EncodingError,
    },
}

/// How data values map onto an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// log10; values <= 0 are left out (lines break there).
    Log,
    /// Linear, increasing downward (z toward the Earth in a side view).
    Down,
}

impl Scale {
    /// Data value to plot coordinate (NaN where it cannot be drawn).
    pub fn forward(self, v: f64) -> f64 {
        match self {
            Scale::Linear => v,
            Scale::Log if v > 0.0 => v.log10(),
            Scale::Log => f64::NAN,
            Scale::Down => -v,
        }
    }

    /// Plot coordinate back to the data value.
    pub fn inverse(self, u: f64) -> f64 {
        match self {
            Scale::Linear => u,
            Scale::Log => 10f64.powf(u),
            Scale::Down => -u,
        }
    }

    /// The tick label of plot coordinate `u`, in data units.
    fn label(self, u: f64) -> String {
        match self {
            Scale::Linear => number(u),
            Scale::Log if (u - u.round()).abs() < 1e-9 => format!("1e{}", u.round()),
            Scale::Log | Scale::Down => number(self.inverse(u)),
        }
    }
}

#[derive(Debug, Clone)]
pub struct Axis {
    /// What the axis shows, with its unit: "time (s)".
    pub label: String,
    pub scale: Scale,
    /// Names of categories at 0, 1, 2, ...: a categorical axis (bar charts).
    pub categories: Vec<String>,
}

impl Axis {
    pub fn new(label: &str, scale: Scale) -> Self {
        Axis {
            label: label.to_string(),
            scale,
            categories: Vec::new(),
        }
    }

    pub fn linear(label: &str) -> Self {
        Self::new(label, Scale::Linear)
    }

    pub fn categorical(label: &str, categories: Vec<String>) -> Self {
        Axis {
            categories,
            ..Self::linear(label)
        }
    }

    /// The label of the tick at plot coordinate `u` on an axis `span` long.
    fn tick(&self, u: f64, span: f64) -> String {
        if self.categories.is_empty() {
            // A tick at zero computed as 1e-16 is zero.
            let u = if u.abs() < 1e-9 * span { 0.0 } else { u };
            return self.scale.label(u);
        }
        let i = u.round();
        if (u - i).abs() < 1e-9 && i >= 0.0 {
            self.categories.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    }
}

/// What a layer draws, in data coordinates.
#[derive(Debug, Clone)]
pub enum Shape {
    /// A polyline through (x, y); broken where a point cannot be drawn (log of zero, NaN).
    Line(Vec<(f64, f64)>),
    /// Dots at (x, y).
    Points(Vec<(f64, f64)>),
    /// The area between (x, low) and (x, high).
    Band(Vec<(f64, f64, f64)>),
    /// Bars (x_left, x_right, height) from zero.
    Bars(Vec<(f64, f64, f64)>),
    /// Vertical error bars (x, low, high).
    ErrorBars(Vec<(f64, f64, f64)>),
    /// A vertical line across the plot at x (a requirement, the nominal value).
    VLine(f64),
    HLine(f64),
}

#[derive(Debug, Clone)]
pub struct Layer {
    pub shape: Shape,
    pub color: RGBColor,
    /// Legend entry; `None` for none.
    pub label: Option<String>,
}

impl Layer {
    pub fn new(shape: Shape, color: RGBColor, label: &str) -> Self {
        Layer {
            shape,
            color,
            label: (!label.is_empty()).then(|| label.to_string()),
        }
    }
}

#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub layers: Vec<Layer>,
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Registers the embedded font once per process.
fn register_embedded_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .unwrap_or_else(|_| panic!("the embedded font assets/DejaVuSans.ttf does not parse"))
    });
}

/// The smallest range holding `values`, padded by 4 % (a unit either side when they are all
/// equal or there are none).
fn padded_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = if hi > lo {
        0.04 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-300)
    };
    lo - pad..hi + pad
}

/// The corner of the plot that the fewest drawn points fall in (the upper right on a tie),
/// for the legend, which covers about 40 % of the width and 35 % of the height.
fn legend_corner(points: &[(f64, f64)], x: &Range<f64>, y: &Range<f64>) -> SeriesLabelPosition {
    use SeriesLabelPosition::{LowerLeft, LowerRight, UpperLeft, UpperRight};
    // Whether v lies in the `fraction` of range r at its top (or bottom) end.
    let near = |v: f64, r: &Range<f64>, fraction: f64, top: bool| {
        let t = (v - r.start) / (r.end - r.start);
        if top {
            t >= 1.0 - fraction
        } else {
            t <= fraction
        }
    };
    [
        (UpperRight, true, true),
        (UpperLeft, false, true),
        (LowerRight, true, false),
        (LowerLeft, false, false),
    ]
    .into_iter()
    .min_by_key(|&(_, right, upper)| {
        points
            .iter()
            .filter(|p| near(p.0, x, 0.4, right) && near(p.1, y, 0.35, upper))
            .count()
    })
    .map_or(UpperRight, |corner| corner.0)
}

impl Figure {
    pub fn new(title: &str, x: Axis, y: Axis) -> Self {
        Figure {
            title: title.to_string(),
            x,
            y,
            layers: Vec::new(),
        }
    }

    pub fn layer(mut self, shape: Shape, color: RGBColor, label: &str) -> Self {
        self.layers.push(Layer::new(shape, color, label));
        self
    }

    /// What the figure shows, in words: its title and axes (alt text).
    pub fn description(&self) -> String {
        format!(
            "{}. Horizontal axis: {}; vertical axis: {}.",
            self.title, self.x.label, self.y.label
        )
    }

    /// Every (x, y) a layer occupies, in plot coordinates (either may be NaN: no constraint).
    fn extent(&self) -> Vec<(f64, f64)> {
        let (fx, fy) = (|v| self.x.scale.forward(v), |v| self.y.scale.forward(v));
        let mut out = Vec::new();
        for layer in &self.layers {
            match &layer.shape {
                Shape::Line(p) | Shape::Points(p) => {
                    out.extend(p.iter().map(|&(x, y)| (fx(x), fy(y))))
                }
                Shape::Band(b) | Shape::ErrorBars(b) => {
                    for &(x, lo, hi) in b {
                        out.extend([(fx(x), fy(lo)), (fx(x), fy(hi))]);
                    }
                }
                Shape::Bars(b) => {
                    for &(x0, x1, h) in b {
                        out.extend([(fx(x0), fy(h)), (fx(x1), fy(0.0))]);
                    }
                }
                Shape::VLine(x) => out.push((fx(*x), f64::NAN)),
                Shape::HLine(y) => out.push((f64::NAN, fy(*y))),
            }
        }
        out
    }

    /// The figure as PNG bytes, [`SIZE`] pixels.
    pub fn png(&self) -> Result<Vec<u8>, PlotError> {
        register_embedded_font();
        let (w, h) = SIZE;
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
            self.draw(&root).map_err(|message| PlotError::Draw {
                title: self.title.clone(),
                message,
            })?;
        }
        let mut out = Vec::new();
        let mut encode = || -> Result<(), png::EncodingError> {
            let mut encoder = png::Encoder::new(&mut out, w, h);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.set_compression(png::Compression::Best);
            encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
            let mut writer = encoder.write_header()?;
            writer.write_image_data(&rgb)?;
            writer.finish()
        };
        encode().map_err(|source| PlotError::Png {
            title: self.title.clone(),
            source,
        })?;
        Ok(out)
    }

    fn draw(&self, root: &DrawingArea<BitMapBackend, Shift>) -> Result<(), String> {
        let err = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let extent = self.extent();
        let x_range = padded_range(extent.iter().map(|p| p.0));
        let mut y_range = padded_range(extent.iter().map(|p| p.1));
        if self
            .layers
            .iter()
            .any(|l| matches!(l.shape, Shape::Bars(_)))
            && y_range.start < 0.0
        {
            y_range.start = y_range.start.max(self.y.scale.forward(0.0));
        }
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, (FONT, 20))
            .margin(12)
            .x_label_area_size(46)
            .y_label_area_size(78)
            .build_cartesian_2d(x_range.clone(), y_range.clone())
            .map_err(err)?;
        let (x_span, y_span) = (x_range.end - x_range.start, y_range.end - y_range.start);
        let x_tick = |u: &f64| self.x.tick(*u, x_span);
        let y_tick = |u: &f64| self.y.tick(*u, y_span);
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(self.x.label.as_str())
            .y_desc(self.y.label.as_str())
            .x_label_formatter(&x_tick)
            .y_label_formatter(&y_tick)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .max_light_lines(1)
            .light_line_style(RGBColor(240, 240, 240))
            .bold_line_style(RGBColor(215, 215, 215));
        // One tick more than the categories, or the decades, so that plotters steps by one.
        if !self.x.categories.is_empty() {
            mesh.x_labels(self.x.categories.len() + 1).disable_x_mesh();
        }
        let decades = |span: f64| (span.ceil() as usize + 1).max(3);
        if self.x.scale == Scale::Log {
            mesh.x_labels(decades(x_span));
        }
        if self.y.scale == Scale::Log {
            mesh.y_labels(decades(y_span));
        }
        mesh.draw().map_err(err)?;
        for layer in &self.layers {
            self.draw_layer(&mut chart, layer, &x_range, &y_range)?;
        }
        if self.layers.iter().any(|l| l.label.is_some()) {
            chart
                .configure_series_labels()
                .label_font((FONT, 14))
                .background_style(WHITE.mix(0.85))
                .border_style(GREY)
                .position(legend_corner(&extent, &x_range, &y_range))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)
    }

    fn draw_layer<'b>(
        &self,
        chart: &mut Chart<'_, 'b>,
        layer: &Layer,
        x_range: &Range<f64>,
        y_range: &Range<f64>,
    ) -> Result<(), String> {
        let color = layer.color;
        let elements: Elements<'b> = match &layer.shape {
            Shape::Line(points) => self.line(points, color),
            Shape::Points(points) => self.points(points, color),
            Shape::Band(band) => self.band(band, color),
            Shape::Bars(bars) => self.bars(bars, color, y_range),
            Shape::ErrorBars(bars) => self.error_bars(bars, color, x_range),
            Shape::VLine(x) => {
                let x = self.x.scale.forward(*x);
                vec![
                    PathElement::new(vec![(x, y_range.start), (x, y_range.end)], stroke(color))
                        .into_dyn(),
                ]
            }
            Shape::HLine(y) => {
                let y = self.y.scale.forward(*y);
                vec![
                    PathElement::new(vec![(x_range.start, y), (x_range.end, y)], stroke(color))
                        .into_dyn(),
                ]
            }
        };
        let series = chart
            .draw_series(elements)
            .map_err(|e: DrawingAreaErrorKind<_>| e.to_string())?;
        if let Some(label) = &layer.label {
            series.label(label.as_str()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 16, y + 5)], color.filled())
            });
        }
        Ok(())
    }

    /// A data point on the plotters axes, or `None` where a scale cannot place it.
    fn point(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        Some((self.x.scale.forward(x), self.y.scale.forward(y)))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    }

    /// Runs of drawable points, each its own polyline.
    fn line<'b>(&self, points: &[(f64, f64)], color: RGBColor) -> Elements<'b> {
        let mut elements = Elements::new();
        let mut run: Vec<(f64, f64)> = Vec::new();
        for p in points.iter().map(|&(x, y)| self.point(x, y)).chain([None]) {
            match p {
                Some(p) => run.push(p),
                None if !run.is_empty() => elements
                    .push(PathElement::new(std::mem::take(&mut run), stroke(color)).into_dyn()),
                None => {}
            }
        }
        elements
    }

    fn points<'b>(&self, points: &[(f64, f64)], color: RGBColor) -> Elements<'b> {
        points
            .iter()
            .filter_map(|&(x, y)| self.point(x, y))
            .map(|p| Circle::new(p, 3, color.filled()).into_dyn())
            .collect()
    }

    /// One polygon: the upper edge left to right, then the lower edge back.
    fn band<'b>(&self, band: &[(f64, f64, f64)], color: RGBColor) -> Elements<'b> {
        let upper = band.iter().filter_map(|&(x, _, hi)| self.point(x, hi));
        let lower: Vec<_> = band
            .iter()
            .filter_map(|&(x, lo, _)| self.point(x, lo))
            .collect();
        let outline: Vec<_> = upper.chain(lower.into_iter().rev()).collect();
        vec![Polygon::new(outline, color.mix(0.25).filled()).into_dyn()]
    }

    /// Each bar filled, then outlined in white; from zero, or the bottom of the plot.
    fn bars<'b>(
        &self,
        bars: &[(f64, f64, f64)],
        color: RGBColor,
        y_range: &Range<f64>,
    ) -> Elements<'b> {
        let (fx, fy) = (|v| self.x.scale.forward(v), |v| self.y.scale.forward(v));
        let base = fy(0.0).max(y_range.start);
        let mut elements = Elements::new();
        for &(x0, x1, h) in bars {
            let corners = [(fx(x0), fy(h)), (fx(x1), base)];
            if corners.iter().all(|c| c.0.is_finite() && c.1.is_finite()) {
                elements.push(Rectangle::new(corners, color.mix(0.8).filled()).into_dyn());
                elements.push(Rectangle::new(corners, WHITE.stroke_width(1)).into_dyn());
            }
        }
        elements
    }

    /// Each bar a vertical segment with a cap at both ends, 1 % of the x range wide.
    fn error_bars<'b>(
        &self,
        bars: &[(f64, f64, f64)],
        color: RGBColor,
        x_range: &Range<f64>,
    ) -> Elements<'b> {
        let cap = 0.01 * (x_range.end - x_range.start);
        let mut elements = Elements::new();
        for &(x, lo, hi) in bars {
            if let (Some(a), Some(b)) = (self.point(x, lo), self.point(x, hi)) {
                for path in [
                    vec![a, b],
                    vec![(a.0 - cap, a.1), (a.0 + cap, a.1)],
                    vec![(b.0 - cap, b.1), (b.0 + cap, b.1)],
                ] {
                    elements.push(PathElement::new(path, stroke(color)).into_dyn());
                }
            }
        }
        elements
    }
}

/// The elements of one layer, in plotters' coordinates, drawn as one series.
type Elements<'b> = Vec<DynElement<'static, BitMapBackend<'b>, (f64, f64)>>;

/// The stroke of lines and error bars.
fn stroke(color: RGBColor) -> ShapeStyle {
    color.stroke_width(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_and_downward_scales_label_in_data_units() {
        assert_eq!(Scale::Log.forward(1e-8), -8.0);
        assert!(Scale::Log.forward(0.0).is_nan());
        assert_eq!(Scale::Log.label(-8.0), "1e-8");
        assert_eq!(Scale::Down.label(Scale::Down.forward(250.0)), "250");
        let cats = Axis::categorical("flag", vec!["slack".into(), "microg".into()]);
        let ticks = [1.0, 0.5, 2.0].map(|u| cats.tick(u, 2.0));
        assert_eq!(ticks, ["microg", "", ""]);
        assert_eq!(Axis::linear("x").tick(-1.1e-16, 1.0), "0");
    }

    #[test]
    fn a_figure_is_a_png_of_the_stated_size() {
        let fig = Figure::new(
            "test",
            Axis::linear("x (s)"),
            Axis::new("y (g)", Scale::Log),
        )
        .layer(
            Shape::Line(vec![(0.0, 1e-6), (1.0, 0.0), (2.0, 1e-9)]),
            BLUE,
            "line",
        )
        .layer(Shape::HLine(1e-8), RED, "requirement");
        let bytes = fig.png().unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let info = decoder.read_info().unwrap().info().clone();
        assert_eq!((info.width, info.height), SIZE);
    }
}
