//! What the commands report: statistics over frame times, plots, and image errors against
//! a truth (FLIP, RMSE, popping), and the process's memory.

pub mod image_metrics;
pub mod memory;
pub mod plot;
pub mod progress;
pub mod stats;
