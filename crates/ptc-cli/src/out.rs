//! Standard output without panics: `say!` writes like `print!` and returns an error (a full
//! device: "cannot write to standard output: No space left on device") instead of panicking.
//! A closed pipe (`ptc run | head`) is no error: what follows is not printed, the command goes
//! on (its files are written) and exits as it would have.

use anyhow::{Context, Result};
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `args` to standard output and flushes it.
pub fn emit(args: std::fmt::Arguments<'_>) -> Result<()> {
    if CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_fmt(args).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        r => r.context("cannot write to standard output"),
    }
}

/// `print!` that returns `anyhow::Result<()>` (see the module documentation).
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::out::emit(format_args!($($arg)*))
    };
}

/// `println!` that returns `anyhow::Result<()>`.
macro_rules! sayln {
    () => {
        $crate::out::emit(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::out::emit(format_args!("{}\n", format_args!($($arg)*)))
    };
}

pub(crate) use {say, sayln};
