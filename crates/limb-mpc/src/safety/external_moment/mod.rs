//! The external-moment check: what the measured forces do to the limb
//! beyond what its model says they must, with a threshold that follows from
//! the sensors' noise, the model's declared uncertainty and the pads'
//! geometry ([`SafetyParams::max_external_moment_change_nm`]).
//!
//! ## The statistic
//!
//! At rest the limb's joint moments balance (Eq. 5-6): `J(q)^T f = g(q) +
//! h(q)`. The residual on the measured state,
//!
//! `tau_ext = J(q, p)^T f - g(q) - h(q)`,
//!
//! with `J(q, p)` the contact Jacobian at the points `p` where the forces
//! act (`LimbModel::contact_jacobian_at`: the measured centres of pressure
//! when the robot gives them, [`crate::Measurement::pressure_centers_m`],
//! else the measured contact positions), is what a person resisting, a push
//! or an obstacle adds, plus the model's error. The check compares the mean
//! of `tau_ext` over the latest [`SafetyParams::external_moment_ticks`]
//! quasi-static ticks with its mean over an *anchor*: the first
//! [`SafetyParams::external_moment_baseline_ticks`] quasi-static ticks of
//! the phase (a phase of the task, a hold or a retreat; the supervisor
//! re-anchors at each start, where the friction forces change direction).
//!
//! ## What the model predicts, and its band
//!
//! The model predicts no change: at every model equilibrium the residual is
//! zero. A limb that differs from the model within its declared uncertainty
//! ([`crate::ModelUncertainty`]) changes it by at most, at joint `j`:
//!
//! - gravity: `g_j = G_j cos q_j` in absolute angles, `G_j` a sum of
//!   masses times lengths, so its error is at most `e_g |G_j|` with `e_g =
//!   (1 + mass)(1 + length) - 1`, and its change at most `e_g |Δg_j|`;
//! - passive moments: `passive_fraction |Δh_j|`;
//! - the model's link lengths in the Jacobian: the distal forces act on
//!   joint `j` through `L_j u_j x F_{>j}`, and the forces on link `j`
//!   about a joint placed by the lengths `L_k, k < j`: `length_fraction`
//!   times the change of each such term;
//! - where a force acts when no centre of pressure is measured: anywhere on
//!   the pad's face, so up to half its width times its normal force at each
//!   end of the comparison, `(w_i / 2)(|f_n,i|_anchor + |f_n,i|_now)` for a
//!   pad on link `j` (only that joint: in absolute angles a force on a
//!   distal link acts on joint `j` through `L_j` alone);
//! - joint damping on a quasi-static tick: at most the damping times twice
//!   the joint speed the reading allows (its measured speed plus its noise
//!   band, within the gate; twice for the two joints of a link moving
//!   apart).
//!
//! ## Noise
//!
//! `tau_ext` is a function of `q`, `p` and `f`; its variance at joint `j`
//! is propagated to first order from [`crate::SensorNoise`]: `sigma_f^2
//! sum_i |J_ij|^2` for the forces, `sigma_x^2 |f_i|^2` for the points of the
//! pads on link `j`, `sigma_q^2 sum_k (d tau_j / d q_k)^2` for the angles
//! (the derivative in closed form, checked against central differences).
//! The difference of a mean over the `w` ticks of the window and one over
//! the `b` of the anchor has the variance `v_w / w + v_b / b`, `v_w` and
//! `v_b` the mean of each one's ticks' variances (the anchor's pose and
//! forces are not the window's); the band is `sigmas` deviations of it.
//!
//! ## Bias
//!
//! A constant bias `b_f` on the force axes and `b_q` on the angles adds
//! `J(q, p)^T b_f + D b_q` to the residual (to first order; `D = d tau_ext
//! / d q`). It cancels in the change only where the limb has not moved:
//! between the anchor and the window the Jacobian turns with the links, so
//! the bias adds `ΔJ_{.j}^T b_f + ΔD_{j.} b_q` at joint `j`, `Δ` the
//! window's mean less the anchor's. With each force axis biased by at most
//! `force_bias_n` and each angle by at most `angle_bias_rad`
//! ([`crate::SensorNoise`]), that is at most `force_bias_n sum_r |ΔJ_rj| +
//! angle_bias_rad sum_k |ΔD_jk|`, which the band adds: an attainable bound
//! (each bias at its limit with the sign of its coefficient's change).
//! At the realistic sensing and the leg lifted by half a radian it is
//! tenths of a newton metre (the module's tests), the size by which healthy
//! lifts' readings passed a band without it.
//!
//! ## The gate
//!
//! A tick is quasi-static when every joint moves slower than
//! [`SafetyParams::quasi_static_speed_rad_per_s`] and every normal force
//! changes slower than [`SafetyParams::quasi_static_force_rate_n_per_s`],
//! each widened by the noise of its rate (`sqrt(2) sigma / dt`; the gate,
//! the `gate` module, is the 3D check's too). Other
//! ticks carry inertial and impact forces the quasistatic balance leaves
//! out: they enter neither the anchor nor the window.
//!
//! The event fires when the change exceeds that bound plus
//! [`SafetyParams::max_external_moment_change_nm`], the smallest external
//! moment worth a stop.

use std::collections::VecDeque;

use limb_model::{LimbModel, Pose};

use crate::Vector;
use crate::error::MpcError;
use crate::safety::params::SafetyParams;

pub(crate) mod gate;
mod sample;
mod terms;

use gate::QuasiStaticGate;
use sample::{Sample, term_offset};
use terms::Scratch;

/// One joint's verdict: the signed change of the residual and the bound it
/// is compared with, N m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MomentChange {
    pub joint: usize,
    pub change_nm: f64,
    pub bound_nm: f64,
}

/// The check's state: the phase's anchor, the latest window and the last
/// reading (for the gate's rates).
#[derive(Debug, Clone, Default)]
pub(crate) struct ExternalMomentCheck {
    /// The phase's first quasi-static ticks, until there are enough.
    anchor: Vec<Sample>,
    /// Their mean, once there are: the anchor is fixed for the phase.
    anchor_mean: Option<Sample>,
    window: VecDeque<Sample>,
    gate: QuasiStaticGate,
    /// The window's mean, the sample that last left the window, and the
    /// tick's Jacobian, gravity, passive moments and residual Jacobian
    /// (kept between ticks only for their storage).
    now: Sample,
    spare: Sample,
    scratch: Scratch,
}

impl ExternalMomentCheck {
    /// Start a new phase: the next quasi-static ticks form the anchor.
    pub(crate) fn re_anchor(&mut self) {
        self.anchor.clear();
        self.anchor_mean = None;
        self.window.clear();
    }

    /// Forget everything (a new task).
    pub(crate) fn reset(&mut self) {
        self.re_anchor();
        self.gate.reset();
    }

    /// Forget the last reading (an insane tick): the gate's next rate is
    /// measured from the next reading.
    pub(crate) fn forget_last(&mut self) {
        self.gate.forget_last();
    }

    /// `J(q, p)^T f - g(q) - h(q)` (what [`Self::sample`] computes, for
    /// the derivative's test).
    #[cfg(test)]
    fn residual(model: &LimbModel, q: &Vector, p: &Vector, f: &Vector) -> Result<Vector, MpcError> {
        Ok(model.contact_jacobian_at(q, p)?.transpose() * f - model.static_load(q)?)
    }

    /// `d tau_ext / d q` with the points and forces held, `m x m` (for the
    /// derivative's test; the check computes it in place): in
    /// absolute angles the distal forces act on joint `j` through `L_j
    /// u'(q_j) . F_{>j}` (derivative `-L_j u(q_j) . F_{>j}`), the forces on
    /// link `j` through `(p - o_j) x f` with `o_j` placed by the proximal
    /// links (derivative `-L_k u'(q_k) x F_{=j}` for `k < j`), less `dg/dq`
    /// and `dh/dq`.
    #[cfg(test)]
    fn residual_jacobian(model: &LimbModel, q: &Vector, f: &Vector) -> Result<crate::Matrix, MpcError> {
        let mut scratch = Scratch::default();
        let pose = model.pose(q)?;
        scratch.sum_forces(model, f);
        Self::residual_jacobian_into(model, &pose, &mut scratch)?;
        Ok(scratch.d)
    }

    /// Read one sane measurement: the pose of its angles, the points `p`
    /// where the forces act, the forces `f` and the contacts' normal forces.
    /// Returns the joint whose change is largest relative to its bound, once
    /// the anchor and the window are full.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn update(
        &mut self,
        model: &LimbModel,
        params: &SafetyParams,
        t_s: f64,
        pose: &Pose,
        p: &Vector,
        f: &Vector,
        normal: &[f64],
        pressure_measured: bool,
    ) -> Result<Option<MomentChange>, MpcError> {
        let q = pose.q();
        if !self.gate.read(params, t_s, q, normal) {
            return Ok(None);
        }
        let noise = &params.sensor_noise;
        let angle_terms = noise.angle_rad > 0.0 || noise.angle_bias_rad > 0.0;
        self.scratch.prepare(model, pose, p, f, angle_terms)?;
        let ticks = params.external_moment_ticks;
        let mut s = std::mem::take(&mut self.spare);
        Self::sample_into(
            &mut s,
            model,
            params,
            pose,
            &mut self.scratch,
            f,
            normal,
            pressure_measured,
            angle_terms,
        )?;
        Self::variance_into(&mut s.var, model, params, &self.scratch, f);
        if self.anchor_mean.is_none() {
            self.anchor.push(s);
            if self.anchor.len() >= params.external_moment_baseline_ticks {
                let mut mean = Sample::default();
                mean.mean_of(self.anchor.iter());
                self.anchor_mean = Some(mean);
            }
            return Ok(None);
        }
        self.window.push_back(s);
        while self.window.len() > ticks {
            self.spare = self.window.pop_front().unwrap_or_default();
        }
        if self.window.len() < ticks {
            return Ok(None);
        }
        Ok(self.compare(params, model.num_links(), model.num_contacts()))
    }

    /// The change of the window's mean from the anchor's, and its bound,
    /// at the joint where the change is largest relative to the bound, for
    /// a limb of `m` joints at `n` contacts.
    fn compare(&mut self, params: &SafetyParams, m: usize, n: usize) -> Option<MomentChange> {
        // A window of one tick is its own mean.
        let now = match self.window.front() {
            Some(only) if self.window.len() == 1 => only,
            _ => {
                self.now.mean_of(self.window.iter());
                &self.now
            }
        };
        let then = self.anchor_mean.as_ref()?;
        let u = &params.model_uncertainty;
        let noise = &params.sensor_noise;
        let (w, b) = (self.window.len().max(1) as f64, self.anchor.len().max(1) as f64);
        let damping = params.joint_damping_nms_per_rad * 2.0 * self.gate.speed_bound();
        let mut worst: Option<(f64, MomentChange)> = None;
        for j in 0..m {
            let change = now.tau[j] - then.tau[j];
            let (start, end) = (term_offset(j), term_offset(j + 1));
            let delta = |r: usize| (now.terms[r] - then.terms[r]).abs();
            let mut band = u.gravity_fraction() * delta(start) + u.passive_fraction * delta(start + 1);
            band += u.length_fraction * (start + 2..end).map(delta).sum::<f64>();
            band += now.cop_nm[j] + then.cop_nm[j];
            band += Self::bias_band(noise, then, now, j, m, n);
            let var = |s: &Sample| s.var.get(j).copied().unwrap_or(0.0);
            let sigma = (var(now) / w + var(then) / b).sqrt();
            let bound = params.max_external_moment_change_nm.unwrap_or(f64::INFINITY)
                + band
                + noise.sigmas * sigma
                + damping;
            let ratio = change.abs() / bound;
            if worst.as_ref().is_none_or(|(r, _)| ratio > *r) {
                worst = Some((ratio, MomentChange { joint: j, change_nm: change, bound_nm: bound }));
            }
        }
        worst.map(|(_, c)| c)
    }

    /// The most a constant sensor bias adds to joint `j`'s change between
    /// `then` and `now` (see the module doc, "Bias"), N m, for a limb of
    /// `m` joints at `n` contacts.
    fn bias_band(
        noise: &crate::SensorNoise,
        then: &Sample,
        now: &Sample,
        j: usize,
        m: usize,
        n: usize,
    ) -> f64 {
        let width = Sample::bias_width(m, n);
        let at = |s: &Sample, r: usize| s.bias.get(j * width + r).copied().unwrap_or(0.0);
        let change = |r: usize| (at(now, r) - at(then, r)).abs();
        noise.force_bias_n * (0..2 * n).map(change).sum::<f64>()
            + noise.angle_bias_rad * (2 * n..width).map(change).sum::<f64>()
    }
}

#[cfg(test)]
mod tests;
