//! Outputs for people: plots (plotters with an embedded DejaVu font, no system libraries).

pub mod human_plot;
pub mod plot;
