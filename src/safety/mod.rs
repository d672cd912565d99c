//! Safety: stop trajectories, safety zones, stopping strategies and the supervisor (SPEC §8).

pub mod params;
pub mod stop;
pub mod strategies;
pub mod supervisor;
pub mod zones;

pub use params::{DeltaMode, RestartRule, StopEngagement, SupervisorParams};
pub use strategies::{find_strategy, Decision, DecisionContext, StopStrategy, REGISTRY};
pub use supervisor::{Mode, Supervisor, TickRecord};
