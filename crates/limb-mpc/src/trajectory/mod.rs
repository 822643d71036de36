//! Trajectory generation and following (Section IV-B):
//!
//! - `follower`: [`FollowerParams`], the waypoints of one move
//!   ([`Trajectory`]) and the [`WaypointFollower`] along them;
//! - `task`: a [`Task`] of moves and holds, and the command it gives each
//!   tick ([`TaskCommand`]).

mod follower;
mod task;

pub use follower::{Advance, FollowerOutput, FollowerParams, MAX_WAYPOINTS, Trajectory, WaypointFollower};
pub use task::{Task, TaskCommand, TaskPhase};
