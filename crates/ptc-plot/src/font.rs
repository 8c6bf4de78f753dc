//! The embedded font.
//!
//! Figures must render on machines without system fonts or font libraries
//! (no fontconfig, no freetype). plotters is built with its `ab_glyph`
//! feature, which looks fonts up in a process-wide table filled by
//! [`plotters::style::register_font`]; we put DejaVu Sans (bundled in
//! `crates/ptc-plot/assets/`, see `LICENSE-DejaVu.txt` there) into that table
//! under the family name [`FAMILY`] exactly once.

use std::sync::OnceLock;

use plotters::style::FontStyle;

/// The font family name every text element of a figure uses.
pub const FAMILY: &str = "sans-serif";

/// DejaVu Sans 2.37, embedded into the binary.
static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded font with plotters (only the first call does any
/// work; later calls return the first call's outcome).
///
/// Only the normal style is registered: plotters falls back to it for bold
/// and italic requests.
pub fn ensure_registered() -> anyhow::Result<()> {
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS)
                .map_err(|_| "the embedded DejaVu Sans font could not be parsed".to_string())
        })
        .clone()
        .map_err(anyhow::Error::msg)
}

#[cfg(test)]
mod tests {
    #[test]
    fn registers_and_is_idempotent() {
        super::ensure_registered().unwrap();
        super::ensure_registered().unwrap();
    }
}
