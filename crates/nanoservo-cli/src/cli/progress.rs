//! The progress bars of the long runs: on standard error when it is a terminal and the output
//! is for a person, hidden otherwise (a log or `--json` gets none).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// A bar of `total` steps, `label {bar} pos/len unit`; hidden unless standard error is a
/// terminal and `shown` (not `--json`).
pub fn bar(label: &str, unit: &str, total: u64, shown: bool) -> ProgressBar {
    if !(shown && std::io::stderr().is_terminal()) {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    let template = format!("{label} {{bar:40}} {{pos}}/{{len}} {unit}");
    b.set_style(ProgressStyle::with_template(&template).expect("valid template"));
    b
}
