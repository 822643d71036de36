//! # limb-cli
//!
//! What the workspace's examples share (`lift_leg`, `evaluate` and the
//! others are front ends of the library; this is their glue, not part of any
//! API):
//! - [`by_name`]: a command-line value read by its serde name;
//! - [`say()`] and [`say!`]: printing that survives a closed pipe;
//! - [`exit_code`]: every front end's exit status, one rule;
//! - [`register_font`] and [`draw_legend`]: the plots' bundled font and
//!   legend style (`limb_report::plot`'s, which the pages' plots use).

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

/// The exit status of a front end's `outcome`: 0 when it did what it was
/// asked, 1 when it ran and its result failed (`Ok(false)`: `lift_leg`'s
/// trial did not succeed), 2 when it could not run, the error written to
/// stderr as `error: ...` (its `Display`, not its `Debug`).
///
/// ```
/// use std::process::ExitCode;
/// assert_eq!(limb_cli::exit_code::<String>(Ok(true)), ExitCode::SUCCESS);
/// assert_eq!(limb_cli::exit_code::<String>(Ok(false)), ExitCode::from(1));
/// assert_eq!(limb_cli::exit_code(Err("no records".to_string())), ExitCode::from(2));
/// ```
pub fn exit_code<E: std::fmt::Display>(outcome: Result<bool, E>) -> std::process::ExitCode {
    match outcome {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

pub use limb_report::plot::{draw_legend, register_font};
