//! The one way bbm's tools print (`println!` and `eprintln!` panic when a write fails, so
//! the library does not use them; clippy enforces it, see `clippy.toml`).
//!
//! - Results go to standard output through [`Stdout`]: a failed write is an error
//!   ([`Error::Io`] on "standard output", exit code 2), except a closed pipe
//!   (`bbm eval ... | head`), after which the rest of the output is dropped quietly.
//! - Progress, summaries, warnings and error messages go to standard error through
//!   [`note`]: a failed write there never fails a run. Every line is passed through
//!   [`crate::text::sanitize`] first.

use crate::error::{Error, Result};
use std::io::{self, BufWriter, Write};

/// The name used in messages about standard output.
pub const STDOUT_NAME: &str = "standard output";

/// Buffered standard output that reports failed writes as errors and treats a closed pipe
/// as the end of the output.
pub struct Stdout {
    inner: BufWriter<Box<dyn Write>>,
    closed: bool,
}

impl Default for Stdout {
    fn default() -> Self {
        Stdout::new()
    }
}

impl Stdout {
    /// Standard output of the process.
    pub fn new() -> Stdout {
        Stdout::to(Box::new(io::stdout()))
    }

    /// Any writer treated like standard output (for tests).
    pub fn to(w: Box<dyn Write>) -> Stdout {
        Stdout {
            inner: BufWriter::new(w),
            closed: false,
        }
    }

    /// Whether the reader has gone (a write failed with a broken pipe).
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Write text (nothing once the pipe is closed).
    pub fn print(&mut self, text: &str) -> Result<()> {
        settle(self.write_all(text.as_bytes()))
    }

    /// Write a line.
    pub fn line(&mut self, text: impl std::fmt::Display) -> Result<()> {
        settle(writeln!(self, "{text}"))
    }

    /// Flush what is buffered; the run has failed if this fails.
    pub fn finish(mut self) -> Result<()> {
        settle(self.flush())
    }

    fn track<T>(&mut self, r: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &r {
            if e.kind() == io::ErrorKind::BrokenPipe {
                self.closed = true;
            }
        }
        r
    }
}

/// A write result as the run sees it: a closed pipe is no error, any other failure is.
fn settle(r: io::Result<()>) -> Result<()> {
    match r {
        Err(e) if e.kind() != io::ErrorKind::BrokenPipe => Err(output_error(e)),
        _ => Ok(()),
    }
}

/// The error of a failed write to standard output.
pub fn output_error(e: io::Error) -> Error {
    Error::io(STDOUT_NAME, e)
}

/// Whether an error is a write to standard output whose reader has gone.
pub fn is_closed_pipe(e: &Error) -> bool {
    matches!(e, Error::Io { path, source }
        if source.kind() == io::ErrorKind::BrokenPipe && path.as_os_str() == STDOUT_NAME)
}

/// The `Write` side reports a closed pipe as `BrokenPipe`, so that a streaming loop stops;
/// [`Stdout::print`], [`Stdout::line`] and [`Stdout::finish`] treat it as the end.
impl Write for Stdout {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.closed {
            return Err(io::ErrorKind::BrokenPipe.into());
        }
        let r = self.inner.write(buf);
        self.track(r)
    }
    fn flush(&mut self) -> io::Result<()> {
        if self.closed {
            return Ok(());
        }
        let r = self.inner.flush();
        self.track(r)
    }
}

impl Drop for Stdout {
    fn drop(&mut self) {
        // An error is being reported already, or `finish` was called.
        if self.closed {
            // Drop what is buffered: writing it would fail again.
            let old = std::mem::replace(&mut self.inner, BufWriter::new(Box::new(io::sink())));
            let _ = old.into_parts();
        }
    }
}

/// Print text to standard error as it is (it ends with its own newline), sanitized; a failed
/// write is ignored.
pub fn note_text(text: &str) {
    let _ = io::stderr().write_all(crate::text::sanitize(text).as_bytes());
}

/// Print a line to standard error (progress, summaries, warnings); a failed write is
/// ignored.
pub fn note(line: impl std::fmt::Display) {
    note_text(&format!("{line}\n"));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that fails every write with the given kind.
    struct Failing(io::ErrorKind);
    impl Write for Failing {
        fn write(&mut self, _: &[u8]) -> io::Result<usize> {
            Err(self.0.into())
        }
        fn flush(&mut self) -> io::Result<()> {
            Err(self.0.into())
        }
    }

    #[test]
    fn a_full_disk_is_an_error_on_standard_output() {
        let mut out = Stdout::to(Box::new(Failing(io::ErrorKind::StorageFull)));
        // buffered: the failure shows at the latest when flushing
        let r = out.line("x").and_then(|_| out.finish());
        let e = r.unwrap_err();
        assert!(e.to_string().starts_with("standard output: "), "{e}");
        assert!(!is_closed_pipe(&e));
    }

    #[test]
    fn a_closed_pipe_ends_the_output_quietly() {
        let mut out = Stdout::to(Box::new(Failing(io::ErrorKind::BrokenPipe)));
        out.print(&"y".repeat(100_000)).unwrap();
        assert!(out.is_closed());
        out.line("more").unwrap();
        // the Write side says so, for loops that should stop
        assert_eq!(
            out.write(b"z").unwrap_err().kind(),
            io::ErrorKind::BrokenPipe
        );
        out.finish().unwrap();
        let e = output_error(io::ErrorKind::BrokenPipe.into());
        assert!(is_closed_pipe(&e));
    }

    #[test]
    fn output_reaches_the_writer() {
        #[derive(Clone, Default)]
        struct Shared(std::sync::Arc<std::sync::Mutex<Vec<u8>>>);
        impl Write for Shared {
            fn write(&mut self, b: &[u8]) -> io::Result<usize> {
                self.0.lock().unwrap().extend_from_slice(b);
                Ok(b.len())
            }
            fn flush(&mut self) -> io::Result<()> {
                Ok(())
            }
        }
        let sink = Shared::default();
        let mut out = Stdout::to(Box::new(sink.clone()));
        out.line("a").unwrap();
        out.print("b\n").unwrap();
        out.finish().unwrap();
        assert_eq!(&*sink.0.lock().unwrap(), b"a\nb\n");
    }
}
