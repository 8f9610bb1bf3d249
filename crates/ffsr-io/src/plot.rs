//! Figures: simple 2-D charts written as PNG and SVG with an embedded font (DejaVu Sans via
//! plotters' `ab_glyph`), so no system font is needed.
//!
//! A [`Figure`] is one or more [`Panel`]s laid out on a grid; each panel is an x–y chart
//! with line and point series. The rendering layer ([`crate::render`]) builds the figures of
//! computed results as data; this module draws them as SVG text ([`svg_string`]) and PNG
//! bytes ([`png_bytes`]), which the rendering layer writes.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::Once;

/// Font family name under which the embedded font is registered.
const FONT: &str = "sans-serif";

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TTF shipped by the `dejavu` crate; failure is impossible
        // in practice but is reported as missing text, never a panic.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold());
    });
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    /// Connected line; a `NaN` point breaks the line (for curves with gaps).
    Line,
    /// Dashed-looking thin line (drawn thinner; for thresholds and references).
    Thin,
    /// Dots of the given radius in pixels.
    Points(u32),
    /// Filled polygon (the points in order, closed automatically), drawn translucent so what
    /// lies under it stays visible; a `NaN` point starts a new polygon. For shading regions.
    Fill,
    /// Filled polygons like [`Style::Fill`] but opaque, in the series colour lightened towards
    /// white by the given percentage (0 = full colour); not in the legend. Series are drawn in
    /// order, so a caller can sort polygons far to near for a shaded 3-D look.
    Shaded(u8),
    /// The series label written, centred, at each point, in the given font size (px); not in
    /// the legend. For annotations and the axes of projected (3-D) views.
    Text(u32),
}

/// One data series of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// Colour index into the palette (see [`color`]).
    pub color: usize,
}

impl Series {
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
        Series { label: label.into(), points, style: Style::Line, color }
    }
    pub fn thin(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
        Series { label: label.into(), points, style: Style::Thin, color }
    }
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
        Series { label: label.into(), points, style: Style::Points(2), color }
    }
    pub fn fill(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
        Series { label: label.into(), points, style: Style::Fill, color }
    }
}

/// One chart: title, axis labels (with units), series, optional fixed ranges.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// No axes, grid or tick labels (for projected views that draw their own axes).
    pub hide_axes: bool,
}

/// A figure: panels on a `rows × cols` grid, `size` in pixels.
#[derive(Debug, Clone)]
pub struct Figure {
    pub panels: Vec<Panel>,
    pub rows: usize,
    pub cols: usize,
    pub size: (u32, u32),
}

impl Figure {
    /// A single-panel figure of the default size.
    pub fn single(panel: Panel) -> Figure {
        Figure { panels: vec![panel], rows: 1, cols: 1, size: (900, 600) }
    }
    /// Panels on a grid with `cols` columns; the size grows with the grid.
    pub fn grid(panels: Vec<Panel>, cols: usize) -> Figure {
        let cols = cols.max(1);
        let rows = panels.len().div_ceil(cols).max(1);
        Figure { panels, rows, cols, size: (560 * cols as u32, 400 * rows as u32) }
    }
}

/// Palette (colour-blind friendly, Okabe–Ito).
pub fn color(i: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(120, 120, 120),
        RGBColor(0, 0, 0),
    ];
    P[i % P.len()]
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 * (1.0 + lo.abs()) {
        let pad = 0.5 * (1.0 + lo.abs()) * 1e-3_f64.max(1e-9);
        return (lo - pad, hi + pad);
    }
    let pad = 0.04 * (hi - lo);
    (lo - pad, hi + pad)
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let x = p
        .x_range
        .unwrap_or_else(|| bounds(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0))));
    let y = p
        .y_range
        .unwrap_or_else(|| bounds(p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1))));
    let (x_area, y_area) = if p.hide_axes { (0, 0) } else { (42, 70) };
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 18))
        .margin(12)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
    if !p.hide_axes {
        chart
            .configure_mesh()
            .x_desc(&p.x_label)
            .y_desc(&p.y_label)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
    }
    let mut legend = false;
    for s in &p.series {
        let c = color(s.color);
        let in_x = |v: f64| v.is_finite();
        match s.style {
            Style::Line | Style::Thin => {
                let width = if s.style == Style::Line { 2 } else { 1 };
                // Split at NaN so gaps are not bridged.
                let mut first = true;
                for seg in s.points.split(|q| !in_x(q.0) || !in_x(q.1)) {
                    if seg.is_empty() {
                        continue;
                    }
                    let drawn = chart
                        .draw_series(LineSeries::new(seg.iter().copied(), c.stroke_width(width)))
                        .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
                    if first && !s.label.is_empty() {
                        drawn.label(&s.label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                        });
                        legend = true;
                    }
                    first = false;
                }
            }
            Style::Fill => {
                let shade = c.mix(0.22);
                let mut first = true;
                for seg in s.points.split(|q| !in_x(q.0) || !in_x(q.1)) {
                    if seg.len() < 3 {
                        continue;
                    }
                    let drawn = chart
                        .draw_series(std::iter::once(Polygon::new(seg.to_vec(), shade.filled())))
                        .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
                    if first && !s.label.is_empty() {
                        drawn.label(&s.label).legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 18, y + 5)], shade.filled())
                        });
                        legend = true;
                    }
                    first = false;
                }
            }
            Style::Points(r) => {
                let drawn = chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|q| in_x(q.0) && in_x(q.1))
                            .map(|&q| Circle::new(q, r, c.filled())),
                    )
                    .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
                if !s.label.is_empty() {
                    drawn
                        .label(&s.label)
                        .legend(move |(x, y)| Circle::new((x + 9, y), 4, c.filled()));
                    legend = true;
                }
            }
            Style::Shaded(lightness) => {
                let t = f64::from(lightness.min(100)) / 100.0;
                let mix = |v: u8| (f64::from(v) + (255.0 - f64::from(v)) * t).round() as u8;
                let fill = RGBColor(mix(c.0), mix(c.1), mix(c.2));
                for poly in s.points.split(|q| !in_x(q.0) || !in_x(q.1)) {
                    if poly.len() >= 3 {
                        chart
                            .draw_series(std::iter::once(Polygon::new(
                                poly.to_vec(),
                                fill.filled(),
                            )))
                            .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
                    }
                }
            }
            Style::Text(size) => {
                let font = TextStyle::from((FONT, size).into_font())
                    .color(&c)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|q| in_x(q.0) && in_x(q.1))
                            .map(|&q| Text::new(s.label.clone(), q, font.clone())),
                    )
                    .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
            }
        }
    }
    if legend {
        chart
            .configure_series_labels()
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow!("drawing failed: {e:?}"))?;
    }
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| anyhow!("drawing failed: {e:?}"))?;
    let areas = root.split_evenly((fig.rows, fig.cols));
    for (area, panel) in areas.iter().zip(&fig.panels) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(|e| anyhow!("drawing failed: {e:?}"))?;
    Ok(())
}

/// The figure as SVG text.
pub fn svg_string(fig: &Figure) -> Result<String> {
    register_font();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, fig.size).into_drawing_area();
        draw_figure(root, fig)?;
    }
    Ok(buf)
}

/// The figure as a PNG file: 8-bit RGB pixels encoded by the `image` crate's PNG encoder with
/// its default settings — what plotters' own file output (`BitMapBackend::new(path, …)`)
/// writes, byte for byte.
pub fn png_bytes(fig: &Figure) -> Result<Vec<u8>> {
    use image::ImageEncoder as _;
    register_font();
    let (w, h) = fig.size;
    let mut pixels = vec![0u8; 3 * w as usize * h as usize];
    draw_figure(BitMapBackend::with_buffer(&mut pixels, fig.size).into_drawing_area(), fig)?;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&pixels, w, h, image::ColorType::Rgb8)
        .map_err(|e| anyhow!("PNG encoding failed: {e}"))?;
    Ok(png)
}
