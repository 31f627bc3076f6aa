//! What the commands report: statistics over frame times, plots, and image errors against
//! a truth (FLIP, RMSE, popping).

pub mod image_metrics;
pub mod plot;
pub mod progress;
pub mod stats;
