//! Printing that survives a closed pipe (`lift_leg | head -1`): a failed
//! write to stdout is dropped instead of panicking, so the example still
//! writes its files and exits with its own status.

use std::io::Write;

/// Write one line to stdout; errors (a closed pipe) are ignored.
pub fn say(args: std::fmt::Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_fmt(args).and_then(|_| out.write_all(b"\n"));
}

/// `println!` without the panic on a closed pipe.
#[macro_export]
macro_rules! say {
    () => { $crate::out::say(format_args!("")) };
    ($($t:tt)*) => { $crate::out::say(format_args!($($t)*)) };
}
