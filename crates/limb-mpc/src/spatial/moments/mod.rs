//! The external-moment check in three dimensions ([`SpatialMomentCheck`]):
//! the planar check's statistic, gate, anchor and rule
//! (`crate::safety::external_moment`, whose module doc derives each term in
//! the plane) on the spatial chain, reporting
//! [`crate::SafetyEventKind::ExternalMoment`].
//!
//! ## The statistic
//!
//! At rest `J(q)^T f = G(q)` ([`SpatialModel::gravity`]); the residual on
//! the measured state, `tau_ext = J(q)^T f - G(q)` (the contact points'
//! forces `f`, a patch's points splitting its pad's force at the measured
//! centre of pressure across the face), is what a person resisting, a push
//! or an obstacle adds, plus the model's error. The mean of `tau_ext` over
//! the latest [`SafetyParams::external_moment_ticks`] quasi-static ticks is
//! compared with its mean over the phase's anchor, its first
//! [`SafetyParams::external_moment_baseline_ticks`] quasi-static ticks (the
//! supervisor re-anchors at each phase, [`SpatialMomentCheck::re_anchor`]).
//!
//! ## Its band
//!
//! The model predicts no change; a leg within the model's declared
//! uncertainty ([`crate::ModelUncertainty`]) changes it, at coordinate `j`,
//! by at most the sum of:
//!
//! - gravity: each link's share `G_k` ([`SpatialModel::link_gravity`]) is a
//!   mass times lengths, so its error is at most `e_g |G_k|` with `e_g =
//!   (1 + mass)(1 + length) - 1`; the change's, `e_g sum_k |ΔG_kj|` (the
//!   shares can differ in sign in space, so each is bounded alone);
//! - lengths: `J^T f` at coordinate `j` is `sum_i a_j . ((p_i - o_j) x
//!   f_i)`, the lever `p_i - o_j` from the coordinate's joint to point `i` a
//!   sum of segments, each link's length between the joint and the point's
//!   link, then the point's place on its link; each is off by at most
//!   `length_fraction`, so the change is off by at most that times `sum_i
//!   sum_s |Δ(a_j . (s x f_i))|` over the segments `s`;
//! - where along its link a pad's force acts (its centre of pressure
//!   across the face is measured; along the link it is not): anywhere on
//!   the face, within half its width `w_e / 2`
//!   ([`SafetyParams::pad_face_width`]) of the centre; where an F/T sensor
//!   gives it (`SpatialMeasurement::pressure_along_m`), the force is moved
//!   there and the reach is the reading's noise band (`sigmas` times
//!   `SensorNoise::position_m`). Its force `F_e`
//!   acting `d_e` further along the link's direction `t_e` adds `d_e v_e`
//!   to the residual, `v_e,j = a_j . (t_e x F_e)` at every coordinate
//!   proximal to the pad: one direction per pad, not a box, so the check
//!   asks whether any `|d_e| <= w_e / 2` at each end of the comparison
//!   explains the change within the rest of the band (a linear programme
//!   in four unknowns for two pads, solved by Clarabel: the smallest `t`
//!   with `|change_j - sum_e (d_e v_e,j now - d'_e v_e,j then)| <= t
//!   r_j` at every `j`, `r_j` the band's other terms plus the margin); the
//!   event fires when `t > 1`, its coordinate the one that needs the
//!   largest `t`, and its bound `|change_j| / t`;
//! - joint damping on a quasi-static tick: the damping times twice the
//!   joint speed the reading allows, as in the plane;
//! - the sensors' biases: `force_bias_n sum_r |ΔJ_rj| + angle_bias_rad
//!   sum_k |ΔD_jk|` with `D = d tau_ext / dq =
//!   d(J^T f)/dq - dG/dq` ([`SpatialModel::jacobian_transpose_derivative`],
//!   [`SpatialModel::gravity_jacobian`]), as in the plane.
//!
//! ## Noise
//!
//! To first order the variance of `tau_ext` at coordinate `j` is
//! `sigma_f^2 sum_r J_rj^2 + sigma_q^2 sum_k D_jk^2` (each point's force
//! axis read with the force sensor's noise: a patch's points share their
//! pad's reading, so this counts its noise in full at each point, a bound);
//! the change of a mean over `w` window ticks from one over `b` anchor
//! ticks has the variance `v_w / w + v_b / b`, and the band adds `sigmas`
//! of its deviations.
//!
//! ## The gate and the rule
//!
//! A tick is quasi-static when every coordinate moves slower than
//! [`SafetyParams::quasi_static_speed_rad_per_s`] and every pad's normal
//! force changes slower than
//! [`SafetyParams::quasi_static_force_rate_n_per_s`], each widened by its
//! rate's noise (the planar check's gate); other ticks enter neither the anchor nor the window. The
//! event fires when the change exceeds the band plus
//! [`SafetyParams::max_external_moment_change_nm`].

use std::collections::VecDeque;

use lp::explained;
use sample::{Sample, sample};

use limb_model::SpatialModel;
use limb_model::spatial::DIM3;
use nalgebra::Vector3;

use crate::Vector;
use crate::error::MpcError;
use crate::safety::SafetyParams;
use crate::safety::external_moment::gate::QuasiStaticGate;

/// One coordinate's verdict: the signed change of the residual and the
/// bound it is compared with, N m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MomentChange {
    pub joint: usize,
    pub change_nm: f64,
    pub bound_nm: f64,
}

/// What the check reads of one pad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PadReading {
    /// Its resultant force on the limb, N.
    pub force: Vector3<f64>,
    /// Its compressive normal force, N.
    pub normal_n: f64,
    /// The link it holds.
    pub link: usize,
    /// Where along the link its force acts, from the model's point of the
    /// pad (its patch's centre), m, when a sensor gives it; none: anywhere
    /// on the face.
    pub along_m: Option<f64>,
}

/// The check's state: the phase's anchor, the latest window and the last
/// reading (for the gate's rates).
#[derive(Debug, Clone, Default)]
pub(crate) struct SpatialMomentCheck {
    anchor: Vec<Sample>,
    anchor_mean: Option<Sample>,
    window: VecDeque<Sample>,
    gate: QuasiStaticGate,
}

impl SpatialMomentCheck {
    /// Start a new phase: the next quasi-static ticks form the anchor.
    pub(crate) fn re_anchor(&mut self) {
        self.anchor.clear();
        self.anchor_mean = None;
        self.window.clear();
    }

    /// Forget everything.
    pub(crate) fn reset(&mut self) {
        self.re_anchor();
        self.gate.reset();
    }

    /// Forget the last reading (an insane tick).
    pub(crate) fn forget_last(&mut self) {
        self.gate.forget_last();
    }

    /// Read one sane tick: the angles `q`, the contact points' forces `f`
    /// (`3n`) and what each pad reads.
    /// Returns the coordinate whose change is largest against its bound,
    /// once the anchor and the window are full.
    pub(crate) fn update(
        &mut self,
        model: &SpatialModel,
        p: &SafetyParams,
        t_s: f64,
        q: &Vector,
        f: &Vector,
        pads: &[PadReading],
    ) -> Result<Option<MomentChange>, MpcError> {
        let normal: Vec<f64> = pads.iter().map(|r| r.normal_n).collect();
        if !self.gate.read(p, t_s, q, &normal) {
            return Ok(None);
        }
        let s = sample(model, p, q, f, pads)?;
        if self.anchor_mean.is_none() {
            self.anchor.push(s);
            if self.anchor.len() >= p.external_moment_baseline_ticks {
                let mut mean = Sample::default();
                mean.mean_of(self.anchor.iter());
                self.anchor_mean = Some(mean);
            }
            return Ok(None);
        }
        self.window.push_back(s);
        while self.window.len() > p.external_moment_ticks {
            self.window.pop_front();
        }
        if self.window.len() < p.external_moment_ticks {
            return Ok(None);
        }
        Ok(self.compare(p, model.num_dofs(), model.num_links(), model.num_contacts()))
    }

    /// The change of the window's mean from the anchor's, and its bound,
    /// at the coordinate where the change is largest against its bound.
    fn compare(&self, p: &SafetyParams, m: usize, links: usize, n: usize) -> Option<MomentChange> {
        let then = self.anchor_mean.as_ref()?;
        let mut now = Sample::default();
        now.mean_of(self.window.iter());
        let u = &p.model_uncertainty;
        let noise = &p.sensor_noise;
        let (w, b) = (self.window.len().max(1) as f64, self.anchor.len().max(1) as f64);
        let damping = p.joint_damping_nms_per_rad * 2.0 * self.gate.speed_bound();
        let delta = |a: &[f64], c: &[f64], r: std::ops::Range<usize>| -> f64 {
            r.map(|k| (a.get(k).unwrap_or(&0.0) - c.get(k).unwrap_or(&0.0)).abs()).sum()
        };
        let terms = n * links;
        let mut change = Vec::with_capacity(m);
        let mut rest = Vec::with_capacity(m);
        for j in 0..m {
            change.push(now.tau[j] - then.tau[j]);
            let mut band =
                u.gravity_fraction() * delta(&now.gravity, &then.gravity, j * links..(j + 1) * links);
            band += u.length_fraction * delta(&now.levers, &then.levers, j * terms..(j + 1) * terms);
            let jac = j * DIM3 * n..(j + 1) * DIM3 * n;
            let d = m * DIM3 * n + j * m..m * DIM3 * n + (j + 1) * m;
            band += noise.force_bias_n * delta(&now.bias, &then.bias, jac)
                + noise.angle_bias_rad * delta(&now.bias, &then.bias, d);
            let sigma = (now.var[j] / w + then.var[j] / b).sqrt();
            rest.push(
                p.max_external_moment_change_nm.unwrap_or(f64::INFINITY)
                    + band
                    + noise.sigmas * sigma
                    + damping,
            );
        }
        let pads = now.cop.len() / m.max(1);
        // The shifts' moments: `d_e` now, `d'_e` then (subtracted).
        let shift = |j: usize, k: usize| {
            if k < pads { now.cop[j * pads + k] } else { -then.cop[j * pads + k - pads] }
        };
        let reach = |k: usize| if k < pads { now.reach[k] } else { then.reach[k - pads] };
        let (t, d) = explained(&change, &rest, 2 * pads, shift, reach)?;
        let unexplained =
            |j: usize| (change[j] - (0..2 * pads).map(|k| d[k] * shift(j, k)).sum::<f64>()).abs() / rest[j];
        let joint = (0..m).max_by(|&a, &b| unexplained(a).total_cmp(&unexplained(b)))?;
        let bound = if t > 0.0 { change[joint].abs() / t } else { f64::INFINITY };
        Some(MomentChange { joint, change_nm: change[joint], bound_nm: bound })
    }
}

mod lp;
mod sample;
#[cfg(test)]
mod tests;
