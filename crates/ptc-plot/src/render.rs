//! Drawing a [`Figure`] with plotters onto any backend (PNG file, SVG file,
//! in-memory RGB buffer).

use std::path::Path;

use anyhow::Context;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::font::{self, FAMILY};
use super::geom::{self, Rect};
use super::{CircleShape, Color as FigColor, Dash, Figure, Marker, Panel, Series, SeriesStyle};

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Height (pixels) for which the nominal font sizes and line widths hold;
/// other figure sizes scale them by `height / REF_HEIGHT`.
const REF_HEIGHT: f64 = 1000.0;

/// Writes `fig` as a PNG file at `png_path` and as an SVG file at
/// `svg_path`, both of `fig.size` pixels, drawing the two at once on the
/// current rayon pool. Missing parent directories are created.
pub fn render(fig: &Figure, png_path: &Path, svg_path: &Path) -> anyhow::Result<()> {
    font::ensure_registered()?;
    let (png, svg) = rayon::join(|| render_png(fig, png_path), || render_svg(fig, svg_path));
    png.and(svg)
}

/// Writes `fig` as a PNG file of `fig.size` pixels. The file is written under a temporary
/// name and renamed into place, so it is either complete or absent (never torn).
pub fn render_png(fig: &Figure, path: &Path) -> anyhow::Result<()> {
    let bytes = render_png_bytes(fig).with_context(|| format!("drawing {}", path.display()))?;
    write_atomic(path, &bytes)
}

/// Writes `fig` as an SVG file of `fig.size` pixels (text is kept as text,
/// in the generic `sans-serif` family); written like [`render_png`].
pub fn render_svg(fig: &Figure, path: &Path) -> anyhow::Result<()> {
    let text = render_svg_string(fig).with_context(|| format!("drawing {}", path.display()))?;
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to a temporary file next to `path`, syncs it and renames it into place;
/// creates missing parent directories. Errors name the file.
fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    use std::io::Write;
    create_parent(path)?;
    let name = path
        .file_name()
        .with_context(|| format!("{} is not a file name", path.display()))?
        .to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    Ok(())
}

/// Renders `fig` as SVG text in memory (what [`render_svg`] writes).
pub fn render_svg_string(fig: &Figure) -> anyhow::Result<String> {
    font::ensure_registered()?;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size_of(fig)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present()?;
    }
    Ok(out)
}

/// Renders `fig` as a PNG file in memory (what [`render_png`] writes).
pub fn render_png_bytes(fig: &Figure) -> anyhow::Result<Vec<u8>> {
    use image::ImageEncoder;
    let (rgb, (w, h)) = render_rgb(fig)?;
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new(&mut out)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .context("encoding PNG")?;
    Ok(out)
}

/// Renders `fig` into memory: returns the RGB bytes (3 per pixel, row by
/// row) and the `(width, height)` they cover.
pub fn render_rgb(fig: &Figure) -> anyhow::Result<(Vec<u8>, (u32, u32))> {
    font::ensure_registered()?;
    let (w, h) = size_of(fig);
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present()?;
    }
    Ok((buf, (w, h)))
}

fn create_parent(path: &Path) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("creating directory {}", dir.display()))?;
        }
    }
    Ok(())
}

fn size_of(fig: &Figure) -> (u32, u32) {
    (fig.size.0.clamp(200, 20_000), fig.size.1.clamp(150, 20_000))
}

fn rgb(c: FigColor) -> RGBColor {
    RGBColor(c.r, c.g, c.b)
}

/// Pixels for a nominal size, scaled to the figure.
fn px(nominal: f64, s: f64) -> u32 {
    (nominal * s).round().max(1.0) as u32
}

fn draw_figure<DB>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let (w, h) = root.dim_in_pixel();
    let s = h as f64 / REF_HEIGHT;
    let mut area = root.margin(px(8.0, s), px(8.0, s), px(8.0, s), px(16.0, s));
    if let Some(title) = fig.title.as_deref().filter(|t| !t.is_empty()) {
        area = area.titled(title, (FAMILY, px(30.0, s)).into_font().color(&BLACK))?;
    }
    if !fig.legend.is_empty() {
        let rows = legend_layout(root, &fig.legend, w.saturating_sub(px(40.0, s)), s)?;
        let row_h = px(32.0, s);
        let (strip, rest) = area.split_vertically(row_h * rows.len() as u32 + px(6.0, s));
        draw_legend(&strip, &fig.legend, &rows, row_h, s)?;
        area = rest;
    }
    if fig.rows == 0 || fig.cols == 0 {
        return Ok(());
    }
    let cells = area.split_evenly((fig.rows, fig.cols));
    let n = cells.len().min(fig.panels.len());
    // One y-label width per column, so that the axes of a column line up.
    let mut col_area = vec![0u32; fig.cols];
    let ranges: Vec<_> = fig.panels[..n].iter().map(panel_ranges).collect();
    for (i, r) in ranges.iter().enumerate() {
        let w = y_label_area(root, r.1, s)?;
        col_area[i % fig.cols] = col_area[i % fig.cols].max(w);
    }
    for (i, ((panel, cell), &r)) in fig.panels[..n]
        .iter()
        .zip(cells.iter())
        .zip(&ranges)
        .enumerate()
    {
        draw_panel(cell, panel, r, col_area[i % fig.cols], s)?;
    }
    Ok(())
}

// ---------------------------------------------------------------- legend

const LEGEND_SAMPLE: f64 = 46.0;
const LEGEND_SAMPLE_GAP: f64 = 8.0;
const LEGEND_ENTRY_GAP: f64 = 40.0;

fn legend_font(s: f64) -> FontDesc<'static> {
    (FAMILY, px(19.0, s)).into_font()
}

/// Splits the legend entries into rows that fit `max_w` pixels; each row
/// lists `(entry index, entry width)`.
fn legend_layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[(String, SeriesStyle)],
    max_w: u32,
    s: f64,
) -> anyhow::Result<Vec<Vec<(usize, u32)>>>
where
    DB::ErrorType: 'static,
{
    let font = legend_font(s);
    let fixed = px(LEGEND_SAMPLE + LEGEND_SAMPLE_GAP, s);
    let gap = px(LEGEND_ENTRY_GAP, s);
    let mut rows: Vec<Vec<(usize, u32)>> = vec![Vec::new()];
    let mut row_w = 0u32;
    for (i, (label, _)) in entries.iter().enumerate() {
        let (tw, _) = root.estimate_text_size(label, &font.clone().into())?;
        let ew = fixed + tw;
        let last = rows.last_mut().expect("non-empty");
        if !last.is_empty() && row_w + gap + ew > max_w {
            rows.push(vec![(i, ew)]);
            row_w = ew;
        } else {
            if !last.is_empty() {
                row_w += gap;
            }
            row_w += ew;
            last.push((i, ew));
        }
    }
    Ok(rows)
}

fn draw_legend<DB>(
    strip: &DrawingArea<DB, Shift>,
    entries: &[(String, SeriesStyle)],
    rows: &[Vec<(usize, u32)>],
    row_h: u32,
    s: f64,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let (w, _) = strip.dim_in_pixel();
    let gap = px(LEGEND_ENTRY_GAP, s) as i32;
    let sample = px(LEGEND_SAMPLE, s) as i32;
    let sample_gap = px(LEGEND_SAMPLE_GAP, s) as i32;
    for (r, row) in rows.iter().enumerate() {
        let total: i32 =
            row.iter().map(|(_, ew)| *ew as i32).sum::<i32>() + gap * (row.len() as i32 - 1).max(0);
        let mut x = (w as i32 - total).max(0) / 2;
        let y = (r as u32 * row_h + row_h / 2) as i32;
        for &(i, ew) in row {
            let (label, style) = &entries[i];
            let width = px(style.width.max(2) as f64, s).max(px(3.0, s));
            let line = rgb(style.color).stroke_width(width);
            let pts = vec![(x, y), (x + sample, y)];
            match style.dash {
                Dash::Solid => strip.draw(&PathElement::new(pts, line))?,
                Dash::Dashed => {
                    strip.draw(&DashedPathElement::new(pts, px(9.0, s), px(6.0, s), line))?
                }
            }
            let font = legend_font(s)
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            strip.draw(&Text::new(
                label.clone(),
                (x + sample + sample_gap, y),
                font,
            ))?;
            x += ew as i32 + gap;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------- panels

fn auto_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let circles_x = p
        .circles
        .iter()
        .filter(|c| c.r.is_finite())
        .flat_map(|c| [c.cx - c.r.abs(), c.cx + c.r.abs()]);
    let circles_y = p
        .circles
        .iter()
        .filter(|c| c.r.is_finite())
        .flat_map(|c| [c.cy - c.r.abs(), c.cy + c.r.abs()]);
    let finite_pairs = |s: &Series| {
        s.t.iter()
            .zip(&s.y)
            .filter(|(t, y)| t.is_finite() && y.is_finite())
            .map(|(t, y)| (*t, *y))
            .collect::<Vec<_>>()
    };
    let pairs: Vec<(f64, f64)> = p.series.iter().flat_map(finite_pairs).collect();
    let rects = p.rects.iter().filter(|r| rect_is_finite(r));
    let rects_x = rects.clone().flat_map(|r| [r.x0, r.x1]);
    let rects_y = rects.flat_map(|r| [r.y0, r.y1]);
    let xs = geom::finite_range(
        pairs
            .iter()
            .map(|q| q.0)
            .chain(circles_x)
            .chain(rects_x)
            .chain(p.vlines.iter().map(|m| m.at)),
    );
    let ys = geom::finite_range(
        pairs
            .iter()
            .map(|q| q.1)
            .chain(circles_y)
            .chain(rects_y)
            .chain(p.hlines.iter().map(|m| m.at)),
    );
    let x = match p.kind {
        // Time axes start and end at the data.
        super::PanelKind::Time => geom::pad(xs, 0.0),
        super::PanelKind::Xy => geom::pad(xs, 0.05),
    };
    (x, geom::pad(ys, 0.05))
}

fn rect_is_finite(r: &super::RectShape) -> bool {
    [r.x0, r.x1, r.y0, r.y1].iter().all(|v| v.is_finite())
}

fn valid_range(r: Option<(f64, f64)>) -> Option<(f64, f64)> {
    r.filter(|(a, b)| a.is_finite() && b.is_finite() && a < b)
}

fn build_chart<'a, 'b, DB>(
    area: &'a DrawingArea<DB, Shift>,
    xr: (f64, f64),
    yr: (f64, f64),
    y_area: u32,
    s: f64,
) -> anyhow::Result<Chart<'b, DB>>
where
    'a: 'b,
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    Ok(ChartBuilder::on(area)
        .margin_top(px(8.0, s))
        .margin_bottom(px(4.0, s))
        .margin_left(px(6.0, s))
        .margin_right(px(22.0, s))
        .x_label_area_size(px(52.0, s))
        .y_label_area_size(y_area)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?)
}

const TICK_FONT: f64 = 16.0;
const DESC_FONT: f64 = 19.0;
const Y_TICKS: usize = 7;
const X_TICKS: usize = 8;

/// Width of the area left of the axes: the widest tick label the range can
/// produce, plus the rotated axis description and some space.
fn y_label_area<DB>(area: &DrawingArea<DB, Shift>, yr: (f64, f64), s: f64) -> anyhow::Result<u32>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let span = yr.1 - yr.0;
    let dec = geom::tick_decimals(span, Y_TICKS);
    let font: TextStyle = (FAMILY, px(TICK_FONT, s)).into_font().into();
    let mut widest = 0;
    for v in [yr.0, yr.1, 0.5 * (yr.0 + yr.1), -span.abs()] {
        let (w, _) = area.estimate_text_size(&geom::format_tick(v, dec, span), &font)?;
        widest = widest.max(w);
    }
    Ok(widest + px(DESC_FONT * 1.3 + 22.0, s))
}

/// The panel's ranges before any equal-aspect widening.
fn panel_ranges(p: &Panel) -> ((f64, f64), (f64, f64)) {
    match (valid_range(p.x_range), valid_range(p.y_range)) {
        (Some(x), Some(y)) => (x, y),
        // the data's ranges only where the panel gives none (they read every point)
        (x, y) => {
            let (ax, ay) = auto_ranges(p);
            (x.unwrap_or(ax), y.unwrap_or(ay))
        }
    }
}

/// Draws panel `p` into `cell` over `ranges` (its [`panel_ranges`]).
fn draw_panel<DB>(
    cell: &DrawingArea<DB, Shift>,
    p: &Panel,
    ranges: ((f64, f64), (f64, f64)),
    y_area: u32,
    s: f64,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let area = if p.title.is_empty() {
        cell.clone()
    } else {
        cell.titled(&p.title, (FAMILY, px(22.0, s)).into_font().color(&BLACK))?
    };
    let (mut xr, mut yr) = ranges;
    let mut chart = build_chart(&area, xr, yr, y_area, s)?;
    if p.equal_aspect {
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        if pw > 0 && ph > 0 {
            let ux = (xr.1 - xr.0) / pw as f64;
            let uy = (yr.1 - yr.0) / ph as f64;
            let u = ux.max(uy);
            let widen = |r: (f64, f64), n: u32| {
                let c = 0.5 * (r.0 + r.1);
                let half = 0.5 * u * n as f64;
                (c - half, c + half)
            };
            xr = widen(xr, pw);
            yr = widen(yr, ph);
            chart = build_chart(&area, xr, yr, y_area, s)?;
        }
    }

    let (x_dec, y_dec) = (
        geom::tick_decimals(xr.1 - xr.0, X_TICKS),
        geom::tick_decimals(yr.1 - yr.0, Y_TICKS),
    );
    let (xspan, yspan) = (xr.1 - xr.0, yr.1 - yr.0);
    let xf = move |v: &f64| geom::format_tick(*v, x_dec, xspan);
    let yf = move |v: &f64| geom::format_tick(*v, y_dec, yspan);
    chart
        .configure_mesh()
        .x_labels(X_TICKS)
        .y_labels(Y_TICKS)
        .x_label_formatter(&xf)
        .y_label_formatter(&yf)
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style((FAMILY, px(TICK_FONT, s)).into_font().color(&BLACK))
        .axis_desc_style((FAMILY, px(DESC_FONT, s)).into_font().color(&BLACK))
        .bold_line_style(RGBColor(222, 222, 222).stroke_width(1))
        .light_line_style(RGBColor(244, 244, 244).stroke_width(1))
        .axis_style(RGBColor(90, 90, 90).stroke_width(1))
        .x_label_offset(0)
        .set_all_tick_mark_size(px(5.0, s))
        .draw()?;

    let rect = Rect {
        x0: xr.0,
        x1: xr.1,
        y0: yr.0,
        y1: yr.1,
    };
    for r in p.rects.iter().filter(|r| rect_is_finite(r)) {
        let (x0, x1) = (r.x0.min(r.x1).max(xr.0), r.x0.max(r.x1).min(xr.1));
        let (y0, y1) = (r.y0.min(r.y1).max(yr.0), r.y0.max(r.y1).min(yr.1));
        if x0 < x1 && y0 < y1 {
            chart
                .plotting_area()
                .draw(&Rectangle::new([(x0, y0), (x1, y1)], rgb(r.color).filled()))?;
        }
    }
    for c in &p.circles {
        draw_circle(&mut chart, c, &rect, s)?;
    }
    for m in &p.hlines {
        draw_line(
            &mut chart,
            &[m.at_x(xr), m.at_x_end(xr)],
            &m.style,
            &rect,
            s,
        )?;
    }
    for m in &p.vlines {
        draw_line(
            &mut chart,
            &[m.at_y(yr), m.at_y_end(yr)],
            &m.style,
            &rect,
            s,
        )?;
    }
    for series in &p.series {
        let pieces = geom::clip_polyline(&series.t, &series.y, &rect);
        for piece in pieces {
            draw_piece(&mut chart, piece, &series.style, s)?;
        }
    }
    draw_marker_labels(&chart, p, &rect, s)?;
    Ok(())
}

impl Marker {
    fn at_y(&self, yr: (f64, f64)) -> (f64, f64) {
        (self.at, yr.0)
    }
    fn at_y_end(&self, yr: (f64, f64)) -> (f64, f64) {
        (self.at, yr.1)
    }
    fn at_x(&self, xr: (f64, f64)) -> (f64, f64) {
        (xr.0, self.at)
    }
    fn at_x_end(&self, xr: (f64, f64)) -> (f64, f64) {
        (xr.1, self.at)
    }
}

fn draw_line<DB>(
    chart: &mut Chart<'_, DB>,
    pts: &[(f64, f64)],
    style: &SeriesStyle,
    rect: &Rect,
    s: f64,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
    let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
    for piece in geom::clip_polyline(&x, &y, rect) {
        if piece.len() > 1 {
            draw_piece(chart, piece, style, s)?;
        }
    }
    Ok(())
}

fn draw_piece<DB>(
    chart: &mut Chart<'_, DB>,
    piece: Vec<(f64, f64)>,
    style: &SeriesStyle,
    s: f64,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let width = px(style.width.max(1) as f64, s);
    let line = rgb(style.color).stroke_width(width);
    let runs = pixel_runs(chart, &piece);
    let area = chart.plotting_area();
    for run in runs {
        match (run.len(), style.dash) {
            (0, _) => {}
            (1, _) => area.draw(&Circle::new(
                run[0],
                width.div_ceil(2) + px(1.0, s),
                rgb(style.color).filled(),
            ))?,
            (_, Dash::Solid) => area.draw(&PathElement::new(run, line))?,
            (_, Dash::Dashed) => {
                area.draw(&DashedPathElement::new(run, px(9.0, s), px(6.0, s), line))?
            }
        }
    }
    Ok(())
}

/// Prepares a clipped polyline for plotters' stroker: drops points that
/// fall on the same pixel as the previous kept one (dense samples cost time
/// and SVG size for nothing) and splits the line at turns sharper than 120°,
/// where plotters' unlimited miter joins of wide lines would shoot spikes
/// far out of the plot. The pieces share their end points.
fn pixel_runs<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    piece: &[(f64, f64)],
) -> Vec<Vec<(f64, f64)>> {
    let mut kept: Vec<((f64, f64), (i32, i32))> = Vec::with_capacity(piece.len());
    for &p in piece {
        let b = chart.backend_coord(&p);
        if kept.last().is_none_or(|k| k.1 != b) {
            kept.push((p, b));
        }
    }
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (j, &(p, b)) in kept.iter().enumerate() {
        cur.push(p);
        if j == 0 || j + 1 == kept.len() {
            continue;
        }
        let a = kept[j - 1].1;
        let c = kept[j + 1].1;
        let u = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
        let v = ((c.0 - b.0) as f64, (c.1 - b.1) as f64);
        let cos = (u.0 * v.0 + u.1 * v.1) / (u.0.hypot(u.1) * v.0.hypot(v.1));
        if cos < -0.5 {
            runs.push(std::mem::replace(&mut cur, vec![p]));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

fn draw_circle<DB>(
    chart: &mut Chart<'_, DB>,
    c: &CircleShape,
    rect: &Rect,
    s: f64,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    if !(c.cx.is_finite() && c.cy.is_finite() && c.r.is_finite() && c.r > 0.0) {
        return Ok(());
    }
    const N: usize = 128;
    let ring: Vec<(f64, f64)> = (0..=N)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / N as f64;
            (c.cx + c.r * a.cos(), c.cy + c.r * a.sin())
        })
        .collect();
    let opacity = if c.style.fill_opacity.is_finite() {
        c.style.fill_opacity.clamp(0.0, 1.0)
    } else {
        0.0
    };
    if opacity > 0.0 {
        let poly = geom::clip_polygon(&ring[..N], rect);
        if poly.len() >= 3 {
            chart.plotting_area().draw(&Polygon::new(
                poly,
                rgb(c.style.color).mix(opacity).filled(),
            ))?;
        }
    }
    if c.style.outline_width > 0 {
        let x: Vec<f64> = ring.iter().map(|p| p.0).collect();
        let y: Vec<f64> = ring.iter().map(|p| p.1).collect();
        let style = SeriesStyle::solid(c.style.color, c.style.outline_width);
        for piece in geom::clip_polyline(&x, &y, rect) {
            draw_piece(chart, piece, &style, s)?;
        }
    }
    Ok(())
}

/// Labels of vertical markers go at the top of their line (stacked when
/// several lines are close), labels of horizontal markers at the right end.
fn draw_marker_labels<DB>(
    chart: &Chart<'_, DB>,
    p: &Panel,
    rect: &Rect,
    s: f64,
) -> anyhow::Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
{
    let area = chart.plotting_area();
    let (xpix, _) = area.get_pixel_range();
    let font_px = px(17.0, s);
    let pad = px(5.0, s) as i32;
    let near = px(70.0, s) as i32;
    let room = px(60.0, s) as i32;
    let mut shown: Vec<(i32, &Marker)> = p
        .vlines
        .iter()
        .filter(|m| !m.label.is_empty() && m.at >= rect.x0 && m.at <= rect.x1)
        .map(|m| (chart.backend_coord(&(m.at, rect.y1)).0, m))
        .collect();
    shown.sort_by_key(|(x, _)| *x);
    // Label to the right of its line, unless the next line is close or the
    // panel ends: then to the left. Labels still in conflict are stacked.
    let mut placed: Vec<(i32, bool, i32)> = Vec::new(); // (x pixel, right side, row)
    for (i, &(bx, m)) in shown.iter().enumerate() {
        let next_close = shown.get(i + 1).is_some_and(|(nx, _)| nx - bx < near);
        let prev_close = i > 0 && bx - shown[i - 1].0 < near;
        let right = (!next_close || prev_close) && bx + room <= xpix.end || bx - room < xpix.start;
        let row = placed
            .iter()
            .filter(|(x, r, _)| *r == right && (x - bx).abs() < near)
            .map(|(_, _, row)| row + 1)
            .max()
            .unwrap_or(0);
        placed.push((bx, right, row));
        let (h, dx) = if right {
            (HPos::Left, pad)
        } else {
            (HPos::Right, -pad)
        };
        let dy = pad + row * (font_px as i32 + pad);
        let font = (FAMILY, font_px)
            .into_font()
            .color(&rgb(m.style.color))
            .pos(Pos::new(h, VPos::Top));
        area.draw(
            &(EmptyElement::at((m.at, rect.y1)) + Text::new(m.label.clone(), (dx, dy), font)),
        )?;
    }
    for m in &p.hlines {
        if m.label.is_empty() || !(m.at >= rect.y0 && m.at <= rect.y1) {
            continue;
        }
        let font = (FAMILY, font_px)
            .into_font()
            .color(&rgb(m.style.color))
            .pos(Pos::new(HPos::Right, VPos::Bottom));
        area.draw(
            &(EmptyElement::at((rect.x1, m.at)) + Text::new(m.label.clone(), (-pad, -pad), font)),
        )?;
    }
    Ok(())
}
