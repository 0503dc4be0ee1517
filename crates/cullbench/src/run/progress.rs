//! Progress on a terminal (a bar with the current cell and an ETA), plain lines otherwise. Every
//! message names meshes and files, so it is shown through `results::escape::terminal`.

use crate::results::escape::terminal;
use std::io::IsTerminal;

pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    pub fn new(total: u64) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} renders, ETA {eta}  {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Progress { bar }
    }

    /// A phase: on the bar, or as a line.
    pub fn msg(&self, s: String) {
        let s = terminal(&s).into_owned();
        match &self.bar {
            Some(b) => b.set_message(s),
            None => eprintln!("cullbench: {s}"),
        }
    }

    /// Shown on the bar only (plain output prints phases, not every render).
    pub fn detail(&self, s: String) {
        if let Some(b) = &self.bar {
            b.set_message(terminal(&s).into_owned());
        }
    }

    pub fn inc(&self) {
        if let Some(b) = &self.bar {
            b.inc(1);
        }
    }

    pub fn warn(&self, s: &str) {
        // One line: a name with a line break in it cannot forge a line of its own.
        let s = crate::results::escape::one_line(s);
        match &self.bar {
            Some(b) => b.println(format!("cullbench: warning: {s}")),
            None => eprintln!("cullbench: warning: {s}"),
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
