//! Progress bars on the terminal for the frame engine's long steps.

use sylva_frames::progress::Progress;

struct Bar(indicatif::ProgressBar);

impl Progress for Bar {
    fn inc(&self, n: u64) {
        self.0.inc(n);
    }

    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// Shows the engine's long steps (a far field's build) as bars on standard error.
pub fn show_engine_progress() {
    sylva_frames::progress::set_progress(Box::new(|label: &str, total: u64| -> Box<dyn Progress> {
        let style = indicatif::ProgressStyle::with_template(&format!(
            "{label} {{bar:40}} {{pos}}/{{len}} {{elapsed_precise}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
        Box::new(Bar(indicatif::ProgressBar::new(total).with_style(style)))
    }));
}
