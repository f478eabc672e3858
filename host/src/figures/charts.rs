//! The paper's line charts (Figs. 3, 4, 5, 7) and the error-against-run-time chart, drawn with
//! plotters into SVG strings. Text sizes come from plotters' built-in estimate (no font
//! files), so the same numbers give byte-identical SVG on every machine.

use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;

/// Width and height of every chart, px: readable at a paper's column width.
pub const SIZE: (u32, u32) = (520, 380);

/// One line of a chart: a name and its points, with optional ± error bars.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// `(x, y)` points, in x order.
    pub points: Vec<(f64, f64)>,
    /// Half-heights of error bars, one per point (empty = none).
    pub errors: Vec<f64>,
    /// Dashed reference line drawn without markers.
    pub reference: bool,
    /// Markers only, each with its label beside it (empty labels = a line through them).
    pub labels: Vec<String>,
    /// A marker at every point (off for dense curves such as profiles).
    pub markers: bool,
}

impl Series {
    /// A plain series with markers.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.into(),
            points,
            errors: Vec::new(),
            reference: false,
            labels: Vec::new(),
            markers: true,
        }
    }

    /// A plain line without markers, for dense curves.
    pub fn curve(name: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            markers: false,
            ..Series::new(name, points)
        }
    }

    /// Markers with a label each, no line.
    pub fn scatter(
        name: impl Into<String>,
        points: Vec<(f64, f64)>,
        labels: Vec<String>,
    ) -> Series {
        Series {
            labels,
            ..Series::new(name, points)
        }
    }
}

/// Axis labels and title of a chart.
#[derive(Debug, Clone)]
pub struct Axes<'a> {
    /// Title above the plot.
    pub title: &'a str,
    /// x axis label, with units.
    pub x: &'a str,
    /// y axis label, with units.
    pub y: &'a str,
    /// Logarithmic axes (x, y).
    pub log: (bool, bool),
    /// Where the legend goes (where the data leave room).
    pub legend: SeriesLabelPosition,
}

/// Colours that stay distinct in greyscale print, in series order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
];

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let lo = lo.max(1e-12);
        (lo / 2.0, hi.max(lo) * 2.0)
    } else {
        let pad = ((hi - lo) * 0.08).max(1e-3 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    }
}

/// Draws `series` as an SVG chart.
pub fn line_chart(axes: &Axes<'_>, series: &[Series]) -> Result<String, String> {
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let ys = series.iter().flat_map(|s| {
        s.points.iter().enumerate().flat_map(move |(k, p)| {
            let e = s.errors.get(k).copied().unwrap_or(0.0);
            [p.1 - e, p.1 + e]
        })
    });
    let (x0, x1) = range(xs, axes.log.0);
    let (y0, y1) = range(ys, axes.log.1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(axes.title, ("sans-serif", 17))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(58);
        // The four axis kinds are four types: one generic body draws them all.
        match axes.log {
            (false, false) => {
                let chart = builder
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(|e| e.to_string())?;
                draw_body(chart, axes, series)?;
            }
            (true, true) => {
                let chart = builder
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(|e| e.to_string())?;
                draw_body(chart, axes, series)?;
            }
            (true, false) => {
                let chart = builder
                    .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                    .map_err(|e| e.to_string())?;
                draw_body(chart, axes, series)?;
            }
            (false, true) => {
                let chart = builder
                    .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                    .map_err(|e| e.to_string())?;
                draw_body(chart, axes, series)?;
            }
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

fn draw_body<'a, X, Y>(
    mut chart: ChartContext<'a, SVGBackend<'a>, Cartesian2d<X, Y>>,
    axes: &Axes<'_>,
    series: &[Series],
) -> Result<(), String>
where
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(axes.x)
        .y_desc(axes.y)
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 13))
        .light_line_style(WHITE)
        .x_labels(7)
        .x_label_formatter(&|v| format_tick(*v))
        .y_label_formatter(&|v| format_tick(*v))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, s) in series.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let style = ShapeStyle::from(color).stroke_width(2);
        if s.reference {
            let line = DashedLineSeries::new(s.points.iter().copied(), 6, 4, style);
            chart
                .draw_series(line)
                .map_err(|e| e.to_string())?
                .label(s.name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
            continue;
        }
        if !s.labels.is_empty() {
            chart
                .draw_series(s.points.iter().zip(&s.labels).map(|(&p, l)| {
                    EmptyElement::at(p)
                        + Circle::new((0, 0), 3, color.filled())
                        + Text::new(l.clone(), (5, -12), ("sans-serif", 11))
                }))
                .map_err(|e| e.to_string())?
                .label(s.name.as_str())
                .legend(move |(x, y)| Circle::new((x + 9, y), 3, color.filled()));
            continue;
        }
        let drawn = chart
            .draw_series(LineSeries::new(s.points.iter().copied(), style))
            .map_err(|e| e.to_string())?
            .label(s.name.as_str());
        if s.markers {
            drawn.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (18, 0)], style)
                    + Circle::new((9, 0), 3, color.filled())
            });
        } else {
            drawn.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
        }
        if s.markers {
            chart
                .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(|e| e.to_string())?;
        }
        if !s.errors.is_empty() {
            chart
                .draw_series(s.points.iter().zip(&s.errors).map(|(&(x, y), &e)| {
                    PathElement::new(vec![(x, y - e), (x, y + e)], style.stroke_width(1))
                }))
                .map_err(|e| e.to_string())?;
        }
    }
    chart
        .configure_series_labels()
        .position(axes.legend.clone())
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A tick label: no more digits than the value needs (plotters' default prints log-axis ticks
/// as `500.0600.0`-like runs).
fn format_tick(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e4 || v.abs() < 1e-3) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}
