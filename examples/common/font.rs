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
