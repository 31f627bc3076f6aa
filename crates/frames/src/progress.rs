//! Progress of the engine's long steps (building a far field over every stream cell): the
//! application shows it as it likes (a bar on a terminal); by default nothing is shown.

use std::sync::OnceLock;

/// One long step's progress, advanced from any thread.
pub trait Progress: Send + Sync {
    /// `n` more of the step's units done.
    fn inc(&self, n: u64);
    /// The step is over (its display, if any, is cleared).
    fn finish(&self);
}

/// Makes a [`Progress`] for a step named `label` of `total` units.
pub type ProgressFactory = dyn Fn(&str, u64) -> Box<dyn Progress> + Send + Sync;

static FACTORY: OnceLock<Box<ProgressFactory>> = OnceLock::new();

/// Sets how every long step of this process shows its progress (once; later calls are
/// ignored and return false).
pub fn set_progress(factory: Box<ProgressFactory>) -> bool {
    FACTORY.set(factory).is_ok()
}

struct Silent;

impl Progress for Silent {
    fn inc(&self, _: u64) {}
    fn finish(&self) {}
}

/// The progress of a new step of `total` units named `label`.
pub(crate) fn start(label: &str, total: u64) -> Box<dyn Progress> {
    match FACTORY.get() {
        Some(f) => f(label, total),
        None => Box::new(Silent),
    }
}
