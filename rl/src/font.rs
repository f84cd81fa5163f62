//! The font of every picture the workspace draws (training curves here, the report's plots and
//! pictures): Inconsolata (SIL Open Font License 1.0), embedded from
//! `assets/fonts/Inconsolata.otf` (licence in `assets/fonts/Inconsolata-COPYRIGHT.txt`), so
//! pictures render the same on any machine with no system fonts.

use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// The embedded font.
static FONT: &[u8] = include_bytes!("../../assets/fonts/Inconsolata.otf");

/// Family name the font is registered under (use it in plotters text styles).
pub const FAMILY: &str = "inconsolata";

/// Registers the font with plotters (idempotent: registering again replaces the family by the
/// same font). Call before drawing text.
pub fn register() -> Result<(), String> {
    plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
        .map_err(|_| "the embedded font is invalid".to_string())
}

/// Draws the legend of `chart`'s labelled series at `position`: the font at 14 px on white of
/// opacity `opacity`, with a black border.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    opacity: f64,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .label_font((FAMILY, 14))
        .background_style(WHITE.mix(opacity))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(|e| e.to_string())
}
