//! The monitor's checks, one family per file, each with its parameters'
//! meaning and its noise band (the derivations are on the
//! [`SafetyParams`](crate::SafetyParams) fields it reads):
//!
//! - [`sensors`]: readings that cannot be true (non-finite, frozen,
//!   impossible jumps, a clock that does not advance);
//! - [`contact`]: a contact failing (its normal force below the smallest);
//! - [`force`]: a normal force above its limit, or changing too fast;
//! - [`friction`]: forces leaning on more friction than the controller's
//!   cone;
//! - [`slip`]: a pad drifting along its link;
//! - [`joints`]: a joint measured past one of the controller's limits;
//! - [`mismatch`]: the controller's predictions going wrong;
//! - [`crate::safety::external_moment`]: a moment the model does not
//!   explain (a person resisting, an obstacle);
//! - [`stability`]: the measured state statically unstable;
//! - [`streak`]: the count of ticks in a row those that debounce share.
//!
//! Stall ([`crate::safety::progress`]) and move time-outs read the task: the
//! supervisor runs them.

pub mod contact;
pub mod force;
pub mod friction;
pub mod joints;
pub mod mismatch;
pub mod sensors;
pub mod slip;
pub mod stability;
pub mod streak;

use crate::Vector;
use crate::safety::event::{EventFamily, SafetyEventKind};

/// What an event is latched by: its family and the contact, joint, limit
/// or sensor channel it is about.
pub type EventKey = (EventFamily, usize);

/// The previous sane reading.
#[derive(Debug, Clone)]
pub struct Previous {
    /// Its time, s.
    pub t_s: f64,
    /// Its joint angles, rad.
    pub q: Vector,
    /// Its contact positions, m.
    pub x: Vector,
    /// Its compressive normal forces, N.
    pub normal: Vec<f64>,
}

/// The events of one tick. Each condition is reported once, on the tick it
/// starts (not among the conditions `active` on the tick before); it is
/// reported again only after it has cleared.
#[derive(Debug)]
pub struct Alarms<'a> {
    active: &'a [EventKey],
    now: Vec<EventKey>,
    events: Vec<SafetyEventKind>,
}

impl<'a> Alarms<'a> {
    /// A tick's alarms, after the conditions `active` on the tick before.
    pub fn new(active: &'a [EventKey]) -> Self {
        Self { active, now: Vec::new(), events: Vec::new() }
    }

    /// The condition `kind` holds at `index` (a contact, joint, limit or
    /// sensor channel): reported if it did not hold on the tick before.
    pub fn raise(&mut self, index: usize, kind: SafetyEventKind) {
        let key = (kind.family(), index);
        if !self.active.contains(&key) {
            self.events.push(kind);
        }
        if !self.now.contains(&key) {
            self.now.push(key);
        }
    }

    /// Keep every condition of the tick before that is not of `family` as
    /// it was (a tick whose readings cannot be trusted decides nothing
    /// about them).
    pub fn keep_all_but(&mut self, family: EventFamily) {
        for key in self.active.iter().filter(|k| k.0 != family) {
            if !self.now.contains(key) {
                self.now.push(*key);
            }
        }
    }

    /// The events reported, in the order raised, and the conditions that
    /// hold now.
    pub fn finish(self) -> (Vec<SafetyEventKind>, Vec<EventKey>) {
        (self.events, self.now)
    }
}
