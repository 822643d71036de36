//! # limb-cli
//!
//! What the workspace's examples share (`lift_leg`, `evaluate` and the
//! others are front ends of the library; this is their glue, not part of any
//! API):
//! - [`by_name`]: a command-line value read by its serde name;
//! - [`say()`] and [`say!`]: printing that survives a closed pipe;
//! - [`register_font`] and [`draw_legend`]: the plots' bundled font and
//!   legend style.

use std::io::Write;

/// `text` as the unit variant of `T` it names (the one text form of the
/// library's enums, `limb_sim::Stiffness`, `limb_mpc::Preset`, so that a CLI
/// does not list their variants again); the error lists the names.
///
/// ```
/// #[derive(serde::Deserialize, Debug, PartialEq)]
/// #[serde(rename_all = "snake_case")]
/// enum Kind { Paper, Recommended }
/// assert_eq!(limb_cli::by_name::<Kind>("paper"), Ok(Kind::Paper));
/// assert!(limb_cli::by_name::<Kind>("other").unwrap_err().contains("recommended"));
/// ```
pub fn by_name<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(text.into())).map_err(|e| e.to_string())
}

/// Write one line to stdout; a failed write (a closed pipe, as in `lift_leg
/// | head -1`) is dropped instead of panicking, so the example still writes
/// its files and exits with its own status.
pub fn say(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_fmt(args).and_then(|_| out.write_all(b"\n"));
}

/// `println!` without the panic on a closed pipe ([`say()`]).
#[macro_export]
macro_rules! say {
    () => { $crate::say(format_args!("")) };
    ($($t:tt)*) => { $crate::say(format_args!($($t)*)) };
}

/// Register the bundled font (DejaVu Sans, `assets/fonts/DejaVu-LICENSE`) as
/// plotters' "sans-serif" for its ab_glyph backend, so that no system font
/// library is needed.
pub fn register_font() -> Result<(), Box<dyn std::error::Error>> {
    static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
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
