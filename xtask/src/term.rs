//! The terminal's side of [`omninav_lab::Progress`]: indicatif bars with live metrics,
//! and each note printed on its own line above them.

use indicatif::{ProgressBar, ProgressStyle};
use omninav_lab::{Progress, Task};

/// Progress bars on stderr, notes on stdout.
#[derive(Clone, Copy, Debug, Default)]
pub struct Terminal;

struct Bar(ProgressBar);

impl Task for Bar {
    fn inc(&self, n: u64) {
        self.0.inc(n);
    }
    fn set_position(&self, pos: u64) {
        self.0.set_position(pos);
    }
    fn set_message(&self, msg: String) {
        self.0.set_message(msg);
    }
    fn finish(&self) {
        self.0.finish();
    }
}

fn bar(len: u64, template: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(ProgressStyle::with_template(template).expect("valid template"));
    bar
}

impl Progress for Terminal {
    fn episodes(&self, label: &str, len: u64) -> Box<dyn Task> {
        let b = bar(
            len,
            "{spinner} {prefix:28} [{elapsed_precise}] {bar:30} {pos}/{len} episodes  {msg}",
        );
        b.set_prefix(label.to_string());
        Box::new(Bar(b))
    }

    fn updates(&self, len: u64) -> Box<dyn Task> {
        Box::new(Bar(bar(
            len,
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} updates  {msg}",
        )))
    }

    fn note(&self, line: &str) {
        println!("{line}");
    }
}
