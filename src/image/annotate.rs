//! Annotation of 8-bit pictures: a colour bar with labelled values beside a false-colour
//! image, and θ/φ tick labels with a horizon line around a latitude-longitude plot.
//!
//! The picture's pixels (image and colour bar) are written directly, so every bar row has the
//! exact colour of the value it stands for; plotters (bitmap backend, text from the bundled
//! DejaVu Sans through ab_glyph, no system fonts) draws the ticks, labels and lines on top.
//! The tick values come from plotters' own axis logic, and [`Picture::ticks`] returns them
//! with the rows they are drawn at, so tests can check that the labels match the colours.

use super::colormap::{short, ColorMap, Range, Scale};
use crate::error::{Error, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The font family every label uses (DejaVu Sans, registered under this name).
pub const FONT: &str = "sans-serif";

/// Register the bundled font with plotters (once per process).
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font; should registration fail, text is left out.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular());
    });
}

/// A drawing error as bbm reports it.
pub fn drawing_error(e: impl std::fmt::Debug) -> Error {
    Error::Other(format!("drawing failed: {e:?}"))
}

/// The kind of picture, for its annotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    /// A picture (a sphere render): at most a colour bar.
    Picture,
    /// A latitude-longitude plot: θ down, φ across, the horizon at half height.
    LatLong,
}

/// Smallest image that gets annotations (labels need room).
pub const MIN_ANNOTATED: (usize, usize) = (48, 24);

const TOP: usize = 10;
const PAD: usize = 10;
const LEFT: usize = 50;
const BOTTOM: usize = 24;
const BAR_GAP: usize = 14;
const BAR_WIDTH: usize = 16;
const BAR_LABELS: usize = 66;
const TEXT: u32 = 12;

/// A colour-bar tick: its value, its label and the canvas row it is drawn at.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    pub value: f64,
    pub label: String,
    pub row: usize,
}

/// An 8-bit RGB picture, possibly annotated.
#[derive(Clone, Debug)]
pub struct Picture {
    pub width: usize,
    pub height: usize,
    /// Row-major, 3 bytes a pixel.
    pub rgb: Vec<u8>,
    /// Where the image's top-left pixel is.
    pub image_at: (usize, usize),
    /// The colour bar's left column, top row, width and height (rows run from hi to lo).
    pub bar_at: Option<(usize, usize, usize, usize)>,
    pub ticks: Vec<Tick>,
}

impl Picture {
    /// The picture of an image's colours without annotation.
    pub fn bare(width: usize, height: usize, rgb: Vec<u8>) -> Picture {
        Picture {
            width,
            height,
            rgb,
            image_at: (0, 0),
            bar_at: None,
            ticks: vec![],
        }
    }

    /// The colour at (x, y).
    pub fn get(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    fn put(&mut self, x: usize, y: usize, c: [u8; 3]) {
        let i = 3 * (y * self.width + x);
        self.rgb[i..i + 3].copy_from_slice(&c);
    }
}

/// Annotate an image's colours (`rgb`, `w × h`): a colour bar for `bar`, axes for a lat-long
/// plot. Too small an image, or nothing to add, gives the bare picture.
pub fn annotate(
    rgb: Vec<u8>,
    w: usize,
    h: usize,
    layout: Layout,
    bar: Option<(ColorMap, Range)>,
) -> Result<Picture> {
    let axes = layout == Layout::LatLong;
    if (!axes && bar.is_none()) || w < MIN_ANNOTATED.0 || h < MIN_ANNOTATED.1 {
        return Ok(Picture::bare(w, h, rgb));
    }
    let (left, top, bottom) = if axes {
        (LEFT, TOP, BOTTOM)
    } else {
        (PAD, PAD, PAD)
    };
    let right = if bar.is_some() {
        BAR_GAP + BAR_WIDTH + BAR_LABELS
    } else {
        PAD
    };
    let (cw, ch) = (left + w + right, top + h + bottom);
    let mut pic = Picture {
        width: cw,
        height: ch,
        rgb: vec![255; 3 * cw * ch],
        image_at: (left, top),
        bar_at: None,
        ticks: vec![],
    };
    for y in 0..h {
        let row = 3 * ((top + y) * cw + left);
        pic.rgb[row..row + 3 * w].copy_from_slice(&rgb[3 * y * w..3 * (y + 1) * w]);
    }
    if let Some((map, range)) = bar {
        let x0 = left + w + BAR_GAP;
        fill_bar(&mut pic, (x0, top, BAR_WIDTH, h), map);
        pic.ticks = ticks(&range, top, h);
    }
    draw_marks(&mut pic, w, h, axes)?;
    Ok(pic)
}

/// The bar's rows: the top row is `hi`, each row the colour of its centre's position.
fn fill_bar(pic: &mut Picture, at: (usize, usize, usize, usize), map: ColorMap) {
    let (x0, y0, bw, bh) = at;
    for r in 0..bh {
        let c = map.rgb8(1.0 - (r as f64 + 0.5) / bh as f64);
        for x in x0..x0 + bw {
            pic.put(x, y0 + r, c);
        }
    }
    pic.bar_at = Some(at);
}

/// Tick values (plotters' choice of round numbers over the range) and their rows.
pub fn ticks(range: &Range, top: usize, h: usize) -> Vec<Tick> {
    let values: Vec<f64> = match range.scale {
        Scale::Linear => RangedCoordf64::from(range.lo..range.hi).key_points(6),
        Scale::Log => {
            let c: plotters::coord::combinators::LogCoord<f64> =
                (range.lo..range.hi).log_scale().into();
            c.key_points(6)
        }
    };
    values
        .into_iter()
        .filter(|v| (range.lo..=range.hi).contains(v))
        .map(|value| {
            let t = range.t(value);
            let row = ((1.0 - t) * h as f64 - 0.5)
                .round()
                .clamp(0.0, (h - 1) as f64) as usize;
            Tick {
                value,
                label: short(value),
                row: top + row,
            }
        })
        .collect()
}

type Root<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// The dashed horizon and the θ and φ ticks and labels around the image at (x0, y0, w, h).
fn draw_axes(
    root: &Root,
    (x0, y0, wi, hi): (i32, i32, i32, i32),
    grey: RGBColor,
    font: &TextStyle,
) -> Result<()> {
    // The horizon (θ = 90°), dashed so that the image shows through.
    let yh = y0 + hi / 2;
    let dash = WHITE.mix(0.8).stroke_width(1);
    for xs in (x0..x0 + wi).step_by(8) {
        root.draw(&PathElement::new(
            vec![(xs, yh), ((xs + 4).min(x0 + wi - 1), yh)],
            dash,
        ))
        .map_err(drawing_error)?;
    }
    for (k, deg) in [0, 45, 90, 135, 180].into_iter().enumerate() {
        let y = y0 + (deg * hi) / 180 - i32::from(deg == 180);
        root.draw(&PathElement::new(vec![(x0 - 5, y), (x0 - 1, y)], grey))
            .map_err(drawing_error)?;
        let label = if k == 0 {
            format!("θ {deg}°")
        } else {
            format!("{deg}°")
        };
        let at = font.pos(Pos::new(HPos::Right, VPos::Center));
        root.draw(&Text::new(label, (x0 - 7, y), at))
            .map_err(drawing_error)?;
    }
    for (k, deg) in [0, 90, 180, 270, 360].into_iter().enumerate() {
        let x = x0 + (deg * wi) / 360 - i32::from(deg == 360);
        root.draw(&PathElement::new(
            vec![(x, y0 + hi), (x, y0 + hi + 4)],
            grey,
        ))
        .map_err(drawing_error)?;
        let label = if k == 0 {
            format!("φ {deg}°")
        } else {
            format!("{deg}°")
        };
        let hpos = match k {
            0 => HPos::Left,
            4 => HPos::Right,
            _ => HPos::Center,
        };
        root.draw(&Text::new(
            label,
            (x, y0 + hi + 6),
            font.pos(Pos::new(hpos, VPos::Top)),
        ))
        .map_err(drawing_error)?;
    }
    Ok(())
}

/// The colour bar's frame, tick marks and labels.
fn draw_bar_ticks(
    root: &Root,
    (bx, by, bw, bh): (usize, usize, usize, usize),
    ticks: &[Tick],
    font: &TextStyle,
    frame: &dyn Fn(i32, i32, i32, i32) -> Rectangle<(i32, i32)>,
) -> Result<()> {
    let (bx, by, bw, bh) = (bx as i32, by as i32, bw as i32, bh as i32);
    root.draw(&frame(bx, by, bw, bh)).map_err(drawing_error)?;
    for t in ticks {
        let y = t.row as i32;
        root.draw(&PathElement::new(
            vec![(bx + bw, y), (bx + bw + 4, y)],
            BLACK,
        ))
        .map_err(drawing_error)?;
        root.draw(&Text::new(
            t.label.clone(),
            (bx + bw + 7, y),
            font.pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(drawing_error)?;
    }
    Ok(())
}

/// Frame, axes, horizon, tick marks and labels, drawn by plotters on the picture's pixels.
fn draw_marks(pic: &mut Picture, w: usize, h: usize, axes: bool) -> Result<()> {
    register_font();
    let (cw, ch) = (pic.width as u32, pic.height as u32);
    let (x0, y0) = (pic.image_at.0 as i32, pic.image_at.1 as i32);
    let (wi, hi) = (w as i32, h as i32);
    let ticks = pic.ticks.clone();
    let bar = pic.bar_at;
    let root = BitMapBackend::with_buffer(&mut pic.rgb, (cw, ch)).into_drawing_area();
    let grey = RGBColor(96, 96, 96);
    let font = (FONT, TEXT).into_font().color(&BLACK);
    let frame = |x: i32, y: i32, fw: i32, fh: i32| {
        Rectangle::new([(x - 1, y - 1), (x + fw, y + fh)], grey.stroke_width(1))
    };
    root.draw(&frame(x0, y0, wi, hi)).map_err(drawing_error)?;
    if axes {
        draw_axes(&root, (x0, y0, wi, hi), grey, &font)?;
    }
    if let Some(bar) = bar {
        draw_bar_ticks(&root, bar, &ticks, &font, &frame)?;
    }
    root.present().map_err(drawing_error)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: usize, h: usize, c: [u8; 3]) -> Vec<u8> {
        c.repeat(w * h)
    }

    #[test]
    fn small_or_plain_pictures_stay_bare() {
        let p = annotate(flat(8, 4, [1, 2, 3]), 8, 4, Layout::LatLong, None).unwrap();
        assert_eq!((p.width, p.height, p.image_at), (8, 4, (0, 0)));
        let p = annotate(flat(64, 64, [1, 2, 3]), 64, 64, Layout::Picture, None).unwrap();
        assert_eq!((p.width, p.height), (64, 64));
    }

    #[test]
    fn the_bar_rows_have_the_colours_of_their_labels() {
        let range = Range::new(3.2e-5, Scale::Linear, false, &[]).unwrap();
        let (w, h) = (128, 64);
        let p = annotate(
            flat(w, h, [0, 0, 0]),
            w,
            h,
            Layout::LatLong,
            Some((ColorMap::Viridis, range)),
        )
        .unwrap();
        let (bx, by, bw, bh) = p.bar_at.unwrap();
        assert_eq!(bh, h);
        assert!(p.ticks.len() >= 3, "{:?}", p.ticks);
        for t in &p.ticks {
            // the label is the value, and the bar's colour at its row is the value's colour
            let parsed: f64 = t.label.parse().unwrap();
            assert!((parsed - t.value).abs() <= 1e-3 * range.hi, "{t:?}");
            let want = ColorMap::Viridis.rgb8(range.t(t.value));
            let got = p.get(bx + bw / 2, t.row);
            let near = (0..3).all(|c| (got[c] as i32 - want[c] as i32).abs() <= 8);
            assert!(near, "{t:?}: {got:?} vs {want:?}");
        }
        // top of the bar is hi, bottom is lo
        assert_eq!(
            p.get(bx + 1, by),
            ColorMap::Viridis.rgb8(1.0 - 0.5 / h as f64)
        );
        // the image sits inside, untouched away from the horizon
        let (ix, iy) = p.image_at;
        assert_eq!(p.get(ix + 3, iy + 3), [0, 0, 0]);
        // the horizon is drawn at half height
        let on_line = (0..w).any(|x| p.get(ix + x, iy + h / 2) != [0, 0, 0]);
        assert!(on_line);
        // labels were drawn: dark pixels left of the image (θ) and below it (φ)
        let dark = |x0: usize, x1: usize, y0: usize, y1: usize| {
            (y0..y1).any(|y| (x0..x1).any(|x| p.get(x, y).iter().all(|&c| c < 100)))
        };
        assert!(dark(0, ix - 6, iy, iy + h), "θ labels");
        assert!(dark(ix, ix + w, iy + h + 5, p.height), "φ labels");
        assert!(dark(bx + bw + 6, p.width, by, by + bh), "bar labels");
    }

    #[test]
    fn log_ticks_are_decades_inside_the_range() {
        let range = Range {
            lo: 1e-6,
            hi: 1e-2,
            scale: Scale::Log,
        };
        let t = ticks(&range, 0, 100);
        let v: Vec<f64> = t.iter().map(|t| t.value).collect();
        assert!(v.len() >= 3, "{v:?}");
        for (a, b) in v.iter().zip(&t) {
            assert!((1e-6..=1e-2).contains(a));
            let want = ((1.0 - range.t(*a)) * 100.0 - 0.5).round().clamp(0.0, 99.0) as usize;
            assert_eq!(b.row, want);
        }
    }
}
