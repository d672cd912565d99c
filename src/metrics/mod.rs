//! Metrics: per-run fluency metrics from a trace, and pure statistics.

pub mod columns;
pub mod fluency;
pub mod paired;
pub mod rank;
pub mod stats;

pub use columns::{Metric, N_METRICS};
pub use fluency::{beta_falling_edges, run_metrics, MetricsSpec, RmsTicks, RunMetrics, StopCount, IDLE_SPEED_RADPS};
