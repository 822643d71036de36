//! [`Streak`]: the count of ticks in a row on which a condition held, the
//! debounce of every check that trips on a condition held for a number of
//! ticks (contact lost, friction ratio, measured instability).

/// Ticks in a row on which a condition held.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Streak(usize);

impl Streak {
    /// Count this tick: one more if `holds`, else back to none. Returns
    /// whether the streak has reached `ticks`.
    pub fn count(&mut self, holds: bool, ticks: usize) -> bool {
        self.0 = if holds { self.0 + 1 } else { 0 };
        self.0 >= ticks
    }

    /// Back to none.
    pub fn reset(&mut self) {
        self.0 = 0;
    }

    /// The ticks in a row so far.
    pub fn ticks(self) -> usize {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::Streak;

    #[test]
    fn a_streak_trips_on_its_nth_tick_in_a_row_and_restarts_when_broken() {
        let mut s = Streak::default();
        assert!(!s.count(true, 3) && !s.count(true, 3));
        assert!(s.count(true, 3) && s.count(true, 3), "held: stays tripped");
        assert!(!s.count(false, 3) && s.ticks() == 0);
        assert!(!s.count(true, 3) && !s.count(true, 3) && s.count(true, 3));
        s.reset();
        assert_eq!(s.ticks(), 0);
    }
}
