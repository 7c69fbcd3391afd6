//! The report's SVG charts: plotters' SVG backend into a string (text as SVG `<text>` in the
//! browser's sans-serif, laid out with the bundled font's metrics), one colour per BSDF.

use crate::error::Result;
use crate::image::annotate::{drawing_error, register_font, FONT};
use plotters::prelude::*;

/// The colour of the `k`th BSDF of a report (Tableau 10, then around again).
pub fn colour(k: usize) -> RGBColor {
    let c = colorous::TABLEAU10[k % colorous::TABLEAU10.len()];
    RGBColor(c.r, c.g, c.b)
}

/// The same colour as CSS `#rrggbb`.
pub fn css_colour(k: usize) -> String {
    let RGBColor(r, g, b) = colour(k);
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// A label style of the given size.
pub fn text(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Draw a chart of `size` pixels into an SVG document.
pub fn svg(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<String> {
    register_font();
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size).into_drawing_area();
        root.fill(&WHITE).map_err(drawing_error)?;
        draw(&root)?;
        root.present().map_err(drawing_error)?;
    }
    Ok(out)
}

/// The legend's sample of a curve: a short line in its style.
pub fn swatch(style: ShapeStyle, length: i32) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + length, y)], style)
}

/// Draw a chart's legend (the series' labels) at `position`.
pub fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    size: u32,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .label_font(text(size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .position(position)
        .draw()
        .map_err(drawing_error)
}
