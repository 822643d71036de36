//! The terms of the external-moment check's statistic at one tick, and
//! their means over the anchor and the window.

/// The terms of one quasi-static tick that the band compares, or their mean
/// over several ticks. Flat, joint after joint; a sample leaving the window
/// lends its vectors to the next (the window is not reallocated each tick).
#[derive(Debug, Clone, Default)]
pub(super) struct Sample {
    pub(super) tau: Vec<f64>,
    /// Per joint `j`, at [`term_offset`]`(j)`: the `3 + j` terms whose error
    /// is a fraction of their change: gravity, passive, the distal forces
    /// through link `j`'s length, then the forces on link `j` through each
    /// proximal length.
    pub(super) terms: Vec<f64>,
    /// Per joint: the centre-of-pressure bound at this tick, N m.
    pub(super) cop_nm: Vec<f64>,
    /// Per joint `j`, at `j` times [`Sample::bias_width`]: what a constant
    /// sensor bias adds to `tau_j` per unit of each bias, the contact
    /// Jacobian's column `j` (one entry per force axis) then row `j` of
    /// `d tau / d q` (one per joint angle).
    pub(super) bias: Vec<f64>,
    /// Per joint: the noise variance of `tau` at this tick, N^2 m^2 (a
    /// mean's: the mean of its ticks' variances).
    pub(super) var: Vec<f64>,
}

/// Where joint `j`'s terms start in [`Sample::terms`].
pub(super) fn term_offset(j: usize) -> usize {
    3 * j + j * j.saturating_sub(1) / 2
}

impl Sample {
    /// Add `other` into `self` with weight `w` (a running mean).
    fn accumulate(&mut self, other: &Sample, w: f64) {
        let add = |a: &mut Vec<f64>, b: &[f64]| {
            a.resize(b.len(), 0.0);
            a.iter_mut().zip(b).for_each(|(x, y)| *x += w * y);
        };
        add(&mut self.tau, &other.tau);
        add(&mut self.terms, &other.terms);
        add(&mut self.cop_nm, &other.cop_nm);
        add(&mut self.bias, &other.bias);
        add(&mut self.var, &other.var);
    }

    /// How many entries of [`Sample::bias`] each joint has: a limb of `m`
    /// joints held at `n` contacts, `2 n` force axes and `m` angles.
    pub(super) fn bias_width(m: usize, n: usize) -> usize {
        2 * n + m
    }

    /// `self` becomes the mean of `samples` (none: the empty sample),
    /// keeping its vectors.
    pub(super) fn mean_of<'a>(&mut self, samples: impl ExactSizeIterator<Item = &'a Sample>) {
        let w = 1.0 / samples.len().max(1) as f64;
        self.tau.clear();
        self.terms.clear();
        self.cop_nm.clear();
        self.bias.clear();
        self.var.clear();
        for s in samples {
            self.accumulate(s, w);
        }
    }
}
