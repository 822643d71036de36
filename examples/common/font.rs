//! The bundled font (DejaVu Sans, `assets/fonts/DejaVu-LICENSE`), registered
//! for plotters' ab_glyph backend so that no system font library is needed.
//! Shared by the examples through `#[path]`.

/// Register the bundled font as plotters' "sans-serif".
pub fn register_font() -> Result<(), Box<dyn std::error::Error>> {
    static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
    plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
        .map_err(|_| "cannot load the bundled font")?;
    Ok(())
}

/// Draw the legend of `chart` in the examples' one style (white, framed,
/// the bundled font), at `position`.
pub fn draw_legend<'a, DB, CT>(
    chart: &mut plotters::chart::ChartContext<'a, DB, CT>,
    position: plotters::chart::SeriesLabelPosition,
) -> Result<(), Box<dyn std::error::Error>>
where
    DB: plotters::prelude::DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: plotters::coord::CoordTranslate,
{
    use plotters::style::{BLACK, Color, WHITE};
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}
