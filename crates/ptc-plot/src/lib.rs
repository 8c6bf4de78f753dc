//! Figures of prescribed-time control studies: a small data model, its rendering to PNG and SVG
//! with plotters, and the figures of the `ptc` studies built from the library's results
//! ([`figures`]).
//!
//! A [`Figure`] is a grid of [`Panel`]s, each holding [`Series`] (polylines),
//! vertical/horizontal [`Marker`]s and, for x–y panels, [`CircleShape`]s
//! (obstacles). [`render()`] writes a figure as PNG and SVG; [`fig2()`] builds
//! the paper's Fig. 2 layout from simulated runs.
//!
//! Text is drawn with DejaVu Sans embedded in the binary (see [`font`]), so
//! rendering needs no system fonts or font libraries.
//!
//! Data handling: points with a non-finite coordinate are skipped and break
//! the line; empty series are ignored; a lone point is drawn as a dot;
//! everything is clipped to the panel's axis ranges.

#![warn(missing_docs)]

mod fig2;
pub mod figures;
pub mod font;
pub mod geom;
mod render;

pub use fig2::{fig2, Fig2Case};
pub use render::{render, render_png, render_png_bytes, render_rgb, render_svg, render_svg_string};

/// An sRGB colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
}

impl Color {
    /// A colour from its red, green and blue components.
    pub const fn rgb(r: u8, g: u8, b: u8) -> Self {
        Self { r, g, b }
    }
    /// Black.
    pub const BLACK: Color = Color::rgb(0, 0, 0);
    /// Medium gray (ITC disturbed runs in Fig. 2).
    pub const GRAY: Color = Color::rgb(165, 165, 165);
    /// Dark blue (PTC nominal run in Fig. 2).
    pub const DARK_BLUE: Color = Color::rgb(0, 55, 165);
    /// Light blue (PTC disturbed runs in Fig. 2).
    pub const LIGHT_BLUE: Color = Color::rgb(135, 185, 240);
    /// Dark red (prescribed-time marker).
    pub const DARK_RED: Color = Color::rgb(190, 20, 20);
    /// Dark green (switching-time marker).
    pub const DARK_GREEN: Color = Color::rgb(20, 130, 40);
}

/// How a line is stroked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Dash {
    /// A continuous line.
    #[default]
    Solid,
    /// A dashed line.
    Dashed,
}

/// Stroke of a series or marker, and its optional legend label.
#[derive(Clone, Debug, PartialEq)]
pub struct SeriesStyle {
    /// Line colour.
    pub color: Color,
    /// Line width in pixels (of a 1000-pixel-high figure; scaled with it).
    pub width: u32,
    /// Solid or dashed.
    pub dash: Dash,
    /// Legend label. Informational: the figure's legend is
    /// [`Figure::legend`], which [`Figure::collect_legend`] can fill from
    /// these labels.
    pub label: Option<String>,
}

impl SeriesStyle {
    /// A solid line without label.
    pub fn solid(color: Color, width: u32) -> Self {
        Self {
            color,
            width,
            dash: Dash::Solid,
            label: None,
        }
    }
    /// A dashed line without label.
    pub fn dashed(color: Color, width: u32) -> Self {
        Self {
            dash: Dash::Dashed,
            ..Self::solid(color, width)
        }
    }
    /// The same style with a legend label.
    pub fn labelled(mut self, label: impl Into<String>) -> Self {
        self.label = Some(label.into());
        self
    }
}

/// One polyline: `y[i]` over `t[i]` (for [`PanelKind::Xy`] panels `t` is
/// the horizontal coordinate). Only the first `min(t.len(), y.len())`
/// points are used.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Horizontal coordinates (time in a time panel).
    pub t: Vec<f64>,
    /// Vertical coordinates.
    pub y: Vec<f64>,
    /// Stroke.
    pub style: SeriesStyle,
}

/// A vertical (at an x value) or horizontal (at a y value) line across a
/// panel, with a text label drawn next to it (empty label: none).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Position on the axis the line crosses.
    pub at: f64,
    /// Text drawn next to the line.
    pub label: String,
    /// Stroke.
    pub style: SeriesStyle,
}

/// Fill and outline of a [`CircleShape`].
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeStyle {
    /// Colour of fill and outline.
    pub color: Color,
    /// Fill opacity in `[0, 1]`; `0` means outline only.
    pub fill_opacity: f64,
    /// Outline width in pixels; `0` means no outline.
    pub outline_width: u32,
}

/// A circle in data coordinates (e.g. an obstacle in the workspace).
#[derive(Clone, Debug, PartialEq)]
pub struct CircleShape {
    /// Centre x.
    pub cx: f64,
    /// Centre y.
    pub cy: f64,
    /// Radius (data units).
    pub r: f64,
    /// Fill and outline.
    pub style: ShapeStyle,
}

/// A filled axis-aligned rectangle in data coordinates, `[x0, x1] × [y0, y1]` (e.g. a cell of a
/// heat map). Rectangles with a non-finite corner are skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct RectShape {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y0: f64,
    /// Top edge.
    pub y1: f64,
    /// Fill colour (opaque).
    pub color: Color,
}

/// What the horizontal axis of a panel is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PanelKind {
    /// Signals over time.
    #[default]
    Time,
    /// A path in a plane (e.g. end-effector position); may use equal aspect.
    Xy,
}

/// One set of axes.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Panel {
    /// Time or x–y panel.
    pub kind: PanelKind,
    /// Caption above the axes (empty: none).
    pub title: String,
    /// Horizontal axis label, with unit.
    pub x_label: String,
    /// Vertical axis label, with unit.
    pub y_label: String,
    /// Lines, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Vertical markers (e.g. the prescribed time τ).
    pub vlines: Vec<Marker>,
    /// Horizontal markers (e.g. a target value).
    pub hlines: Vec<Marker>,
    /// Circles, drawn below the series.
    pub circles: Vec<CircleShape>,
    /// Filled rectangles, drawn first (below everything else).
    pub rects: Vec<RectShape>,
    /// Fixed horizontal range; `None`: all finite data, markers and circles.
    pub x_range: Option<(f64, f64)>,
    /// Fixed vertical range; `None`: all finite data (5 % margin),
    /// markers and circles.
    pub y_range: Option<(f64, f64)>,
    /// Same data units per pixel on both axes (ranges are widened to fit).
    pub equal_aspect: bool,
}

/// A grid of panels with an optional title and a legend strip at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Title above everything (`None`: no title).
    pub title: Option<String>,
    /// Number of panel rows.
    pub rows: usize,
    /// Number of panel columns.
    pub cols: usize,
    /// Panels in row-major order; extra panels beyond `rows × cols` are not drawn.
    pub panels: Vec<Panel>,
    /// Legend entries, drawn in one strip between title and panels.
    pub legend: Vec<(String, SeriesStyle)>,
    /// Size in pixels of the PNG (and SVG) output.
    pub size: (u32, u32),
}

impl Default for Figure {
    fn default() -> Self {
        Self {
            title: None,
            rows: 1,
            cols: 1,
            panels: Vec::new(),
            legend: Vec::new(),
            size: (1800, 1000),
        }
    }
}

impl Figure {
    /// Fills [`Figure::legend`] with the distinct labelled styles of all
    /// series and markers, in order of first appearance.
    pub fn collect_legend(&mut self) {
        let mut seen: Vec<(String, SeriesStyle)> = Vec::new();
        for p in &self.panels {
            let styles = p
                .series
                .iter()
                .map(|s| &s.style)
                .chain(p.vlines.iter().chain(&p.hlines).map(|m| &m.style));
            for st in styles {
                if let Some(l) = &st.label {
                    if !seen.iter().any(|(sl, _)| sl == l) {
                        seen.push((l.clone(), st.clone()));
                    }
                }
            }
        }
        self.legend = seen;
    }
}

#[cfg(test)]
mod tests;
