//! A small reusable PNG line-plot helper on plotters' bitmap backend.
//!
//! Text uses the embedded DejaVu Sans (`cli/assets/DejaVuSans.ttf`)
//! registered with plotters' ab_glyph font registry, so plots render on
//! machines without system fonts. A series may contain NaN values: they break
//! the line (used at contact-point jumps).

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, anyhow};
use plotters::prelude::*;
use plotters::style::{FontStyle, RGBColor, register_font};

static FONT: Once = Once::new();
const FAMILY: &str = "sans-serif";

fn ensure_font() {
    FONT.call_once(|| {
        // The embedded font is valid; a failure would only lose the text.
        let _ = register_font(
            FAMILY,
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        );
    });
}

/// Ten distinct colours (the Tableau 10 set; the first six in the order the
/// plots used before): blue, red, green, orange, purple, cyan, brown, pink,
/// grey, olive.
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineStyle {
    /// A solid line.
    Solid,
    /// A dashed line.
    Dashed,
    /// A dotted line.
    Dotted,
    /// Markers only, no line.
    Points,
}

/// Colour and line style of the `i`-th of many lines: the ten colours of
/// [`PALETTE`] first solid, then dashed, then dotted, so 30 lines are
/// distinct.
pub fn nth_style(i: usize) -> (RGBColor, LineStyle) {
    const STYLES: [LineStyle; 3] = [LineStyle::Solid, LineStyle::Dashed, LineStyle::Dotted];
    (PALETTE[i % PALETTE.len()], STYLES[(i / PALETTE.len()) % 3])
}

/// One named line.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points `(x, y)`; a NaN y breaks the line.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub color: RGBColor,
    /// Line style.
    pub style: LineStyle,
}

impl Series {
    /// A solid series from label, points and colour.
    pub fn new(label: &str, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Self {
            label: label.to_string(),
            points,
            color,
            style: LineStyle::Solid,
        }
    }

    /// The `i`-th of many lines, colour and style from [`nth_style`].
    pub fn nth(label: &str, points: Vec<(f64, f64)>, i: usize) -> Self {
        let (color, style) = nth_style(i);
        Self::new(label, points, color).with_style(style)
    }

    /// The same series drawn with `style`.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }
}

/// One chart: title, axis labels and its lines.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Chart title.
    pub title: String,
    /// X axis label (with unit).
    pub x_label: String,
    /// Y axis label (with unit).
    pub y_label: String,
    /// Lines drawn.
    pub series: Vec<Series>,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-3)
    };
    (lo - pad, hi + pad)
}

/// Draws `panels` on a grid with `cols` columns into a PNG of `size` pixels.
pub fn draw_panels(
    path: &Path,
    panels: &[Panel],
    cols: usize,
    size: (u32, u32),
) -> anyhow::Result<()> {
    ensure_font();
    let cols = cols.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE)
        .map_err(|e| anyhow!("plot {}: {e}", path.display()))?;
    let areas = root.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        draw_one(panel, area)
            .with_context(|| format!("plot {}: panel {:?}", path.display(), panel.title))?;
    }
    root.present()
        .map_err(|e| anyhow!("writing plot {}: {e}", path.display()))?;
    Ok(())
}

fn draw_one(
    panel: &Panel,
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
) -> anyhow::Result<()> {
    let (x0, x1) = range(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0)),
    );
    let (y0, y1) = range(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1)),
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    for s in &panel.series {
        let style = ShapeStyle::from(&s.color).stroke_width(2);
        let c = s.color;
        let mut first = true;
        for seg in s.points.split(|p| !p.1.is_finite()) {
            if seg.is_empty() {
                continue;
            }
            let pts = seg.iter().copied();
            let drawn = match s.style {
                LineStyle::Solid => chart.draw_series(LineSeries::new(pts, style)),
                LineStyle::Dashed => chart.draw_series(DashedLineSeries::new(pts, 10, 6, style)),
                LineStyle::Dotted => chart.draw_series(DashedLineSeries::new(pts, 2, 5, style)),
                LineStyle::Points => chart.draw_series(
                    seg.iter()
                        .map(|p| Circle::new(*p, 4, ShapeStyle::from(&c).filled())),
                ),
            }
            .map_err(|e| anyhow!("{e}"))?;
            if first {
                let label = s.label.as_str();
                match s.style {
                    LineStyle::Solid => drawn.label(label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    }),
                    LineStyle::Dashed => drawn.label(label).legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (8, 0)], c.stroke_width(2))
                            + PathElement::new(vec![(13, 0), (21, 0)], c.stroke_width(2))
                    }),
                    LineStyle::Dotted => drawn.label(label).legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (2, 0)], c.stroke_width(2))
                            + PathElement::new(vec![(8, 0), (10, 0)], c.stroke_width(2))
                            + PathElement::new(vec![(16, 0), (18, 0)], c.stroke_width(2))
                    }),
                    LineStyle::Points => drawn
                        .label(label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled())),
                };
                first = false;
            }
        }
    }
    if panel.series.len() > 1 {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 14))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}
