//! The plots' one style: the bundled font (DejaVu Sans,
//! `assets/fonts/DejaVu-LICENSE`), registered as plotters' "sans-serif" so
//! that no system font library is needed, and the legend's look.

use plotters::chart::{ChartContext, SeriesLabelPosition};
use plotters::coord::CoordTranslate;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::DrawingBackend;
use plotters::style::{BLACK, Color, WHITE};

use crate::ReportError;

/// Register the bundled font as plotters' "sans-serif" (its ab_glyph
/// backend); call before drawing text.
pub fn register_font() -> Result<(), ReportError> {
    static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
    plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
        .map_err(|_| ReportError::Font)
}

/// Draw the legend of `chart` in the plots' one style (white, framed, the
/// bundled font), at `position`.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
}

/// Draw the plot at `path` by `draw`, its errors (plotters' own, of any
/// backend) as [`ReportError::Plot`] naming the file.
pub(crate) fn drawn(
    path: &std::path::Path,
    draw: impl FnOnce() -> Result<(), Box<dyn std::error::Error>>,
) -> Result<(), ReportError> {
    draw().map_err(|e| ReportError::Plot { path: path.display().to_string(), reason: e.to_string() })
}
