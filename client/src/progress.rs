//! Progress of a long command (`send --wait`, `demo`, `scenario run --live`, `replay` of a
//! large file), on stderr: a bar redrawn in place (`\r`) only when stderr is a terminal; when
//! it is piped or a file, one plain line per second at most, no escape codes, no `\r`, so logs
//! and scripts read it line by line.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// How often a plain progress line is printed when stderr is not a terminal.
const PLAIN_PERIOD: Duration = Duration::from_secs(1);

/// Width of the terminal bar, characters.
const BAR_WIDTH: usize = 40;

/// Progress drawn on stderr.
pub struct Progress {
    terminal: bool,
    /// When the last plain line was printed.
    last_plain: Option<Instant>,
    /// A bar is on the current terminal line (finish ends it).
    drawn: bool,
}

impl Progress {
    /// Progress on stderr, drawn as a bar when stderr is a terminal.
    pub fn on_stderr() -> Self {
        Self::new(std::io::stderr().is_terminal())
    }

    /// `terminal`: draw a bar in place; else plain periodic lines.
    pub fn new(terminal: bool) -> Self {
        Self {
            terminal,
            last_plain: None,
            drawn: false,
        }
    }

    /// A trajectory `fraction` done with tracking error `error` (rad or m).
    pub fn trajectory(&mut self, fraction: f64, error: f64) {
        if self.terminal {
            self.draw(&bar_line(fraction, error));
        } else if self.plain_due() {
            eprintln!(
                "progress {:5.1} %  tracking error {error:.2e}",
                100.0 * fraction
            );
        }
    }

    /// `read` of `total` bytes of `what` read.
    pub fn bytes(&mut self, what: &str, read: u64, total: u64) {
        let pct = (read * 100).checked_div(total).unwrap_or(100);
        let text = format!(
            "{what}: {pct:3}% ({:.1}/{:.1} MB)",
            read as f64 / 1e6,
            total as f64 / 1e6
        );
        if self.terminal {
            self.draw(&text);
        } else if self.plain_due() {
            eprintln!("{text}");
        }
    }

    /// Ends the bar's line (nothing to do for plain lines).
    pub fn finish(&mut self) {
        if self.drawn {
            eprintln!();
            self.drawn = false;
        }
    }

    fn draw(&mut self, text: &str) {
        eprint!("\r{text}");
        self.drawn = true;
        // A bar that cannot be flushed is only shown late.
        let _ = std::io::stderr().flush();
    }

    fn plain_due(&mut self) -> bool {
        let due = self.last_plain.is_none_or(|t| t.elapsed() >= PLAIN_PERIOD);
        if due {
            self.last_plain = Some(Instant::now());
        }
        due
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The terminal bar: `[####    ]  42.0 %  tracking error 1.00e-3`.
fn bar_line(fraction: f64, error: f64) -> String {
    // A non-finite fraction (never sent by armd) draws an empty bar; clamp keeps NaN.
    let shown = if fraction.is_finite() {
        fraction.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let filled = (shown * BAR_WIDTH as f64).round() as usize;
    format!(
        "[{}{}] {:5.1} %  tracking error {:.2e}",
        "#".repeat(filled),
        " ".repeat(BAR_WIDTH - filled),
        100.0 * fraction,
        error
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bar_is_full_at_one_and_empty_for_nan() {
        assert!(bar_line(1.0, 0.0).starts_with(&format!("[{}]", "#".repeat(BAR_WIDTH))));
        assert!(bar_line(f64::NAN, 0.0).starts_with(&format!("[{}]", " ".repeat(BAR_WIDTH))));
    }

    #[test]
    fn plain_lines_come_at_most_once_per_period() {
        let mut p = Progress::new(false);
        assert!(p.plain_due());
        assert!(!p.plain_due());
    }
}
