//! Metrics: per-run fluency metrics from a trace, and pure statistics.

pub mod fluency;
pub mod paired;
pub mod stats;

pub use fluency::{run_metrics, MetricsSpec, RmsTicks, RunMetrics, IDLE_SPEED_RADPS};
