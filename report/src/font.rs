//! The font of every picture: Inconsolata (SIL Open Font License 1.0), embedded from
//! `assets/fonts/Inconsolata.otf` (licence in `assets/fonts/Inconsolata-COPYRIGHT.txt`), so
//! pictures render the same on any machine with no system fonts.

use plotters::style::FontStyle;

/// The embedded font.
static FONT: &[u8] = include_bytes!("../../assets/fonts/Inconsolata.otf");

/// Family name the font is registered under (use it in plotters text styles).
pub const FAMILY: &str = "inconsolata";

/// Registers the font with plotters (idempotent). Call before drawing text.
pub fn register() -> Result<(), String> {
    plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
        .map_err(|_| "the embedded font is invalid".to_string())
}
