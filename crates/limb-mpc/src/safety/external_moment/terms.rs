//! The model's quantities the external-moment check reads at one
//! quasi-static tick: the contact Jacobian at the measured points, the
//! per-link force sums, `d tau / d q`, the sample's terms and its noise
//! variance (the parent module's doc says what each term bounds).

use limb_model::{LimbModel, Pose};
use nalgebra::Vector2;

use super::ExternalMomentCheck;
use super::sample::Sample;
use crate::Vector;
use crate::error::MpcError;
use crate::safety::params::SafetyParams;

/// The model's quantities at one tick's pose, in storage kept between ticks.
#[derive(Debug, Clone, Default)]
pub(super) struct Scratch {
    pub(super) jac: crate::Matrix,
    pub(super) g: Vector,
    pub(super) h: Vector,
    pub(super) d: crate::Matrix,
    /// Per link `j`: the sum of the forces on links beyond `j`, and of
    /// those on `j` itself (each summed in contact order).
    pub(super) beyond: Vec<Vector2<f64>>,
    pub(super) on: Vec<Vector2<f64>>,
}

impl Scratch {
    /// What a tick's sample is computed from: `J(q, p)`, the per-link
    /// force sums of `f` and, where `angle_terms`, `d tau / d q`.
    pub(super) fn prepare(
        &mut self,
        model: &LimbModel,
        pose: &Pose,
        p: &Vector,
        f: &Vector,
        angle_terms: bool,
    ) -> Result<(), MpcError> {
        model.contact_jacobian_into(pose, Some(p), &mut self.jac)?;
        self.sum_forces(model, f);
        if angle_terms {
            ExternalMomentCheck::residual_jacobian_into(model, pose, self)?;
        }
        Ok(())
    }

    /// The per-link force sums of `f` into `beyond` and `on`.
    pub(super) fn sum_forces(&mut self, model: &LimbModel, f: &Vector) {
        let contacts = &model.contacts().contacts;
        let force = |i: usize| limb_model::points::point(f, i);
        self.beyond.clear();
        self.on.clear();
        for j in 0..model.num_links() {
            self.beyond.push((0..contacts.len()).filter(|&i| contacts[i].link > j).map(force).sum());
            self.on.push((0..contacts.len()).filter(|&i| contacts[i].link == j).map(force).sum());
        }
    }
}

impl ExternalMomentCheck {
    /// `d tau_ext / d q` (see [`Self::residual_jacobian`]) at a pose, into
    /// `d` (its storage reused).
    pub(super) fn residual_jacobian_into(
        model: &LimbModel,
        pose: &Pose,
        scratch: &mut Scratch,
    ) -> Result<(), MpcError> {
        let links = &model.params().links;
        let d = &mut scratch.d;
        model.passive_jacobian_into(pose, d)?;
        model.add_gravity_jacobian_at(pose, d)?;
        d.neg_mut();
        for (j, (beyond, on)) in scratch.beyond.iter().zip(&scratch.on).enumerate() {
            d[(j, j)] -= links[j].length_m * pose.along(j).dot(beyond);
            for (k, link) in links.iter().enumerate().take(j) {
                d[(j, k)] -= link.length_m * pose.along_deriv(k).perp(on);
            }
        }
        Ok(())
    }

    /// The terms of one tick (see the module doc), into `out`'s vectors;
    /// the scratch is [`Scratch::prepare`]d for the tick.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn sample_into(
        out: &mut Sample,
        model: &LimbModel,
        params: &SafetyParams,
        pose: &Pose,
        scratch: &mut Scratch,
        f: &Vector,
        normal: &[f64],
        pressure_measured: bool,
        angle_terms: bool,
    ) -> Result<(), MpcError> {
        let m = model.num_links();
        model.gravity_into(pose, &mut scratch.g)?;
        model.passive_torque_into(pose, &mut scratch.h)?;
        let (jac, g, h) = (&scratch.jac, &scratch.g, &scratch.h);
        out.tau.clear();
        out.tau.extend((0..m).map(|j| jac.column(j).dot(f) - g[j] - h[j]));
        let links = &model.params().links;
        let contacts = &model.contacts().contacts;
        let dir = |k: usize| pose.along(k);
        let terms = &mut out.terms;
        terms.clear();
        for (j, (beyond, on)) in scratch.beyond.iter().zip(&scratch.on).enumerate() {
            terms.extend([g[j], h[j]]);
            // Distal forces through link j's length.
            terms.push(links[j].length_m * dir(j).perp(beyond));
            // The forces on link j about a joint the proximal lengths place.
            for (k, link) in links.iter().enumerate().take(j) {
                terms.push(link.length_m * dir(k).perp(on));
            }
        }
        out.cop_nm.clear();
        out.cop_nm.resize(m, 0.0);
        if !pressure_measured {
            for (i, c) in contacts.iter().enumerate() {
                out.cop_nm[c.link] += 0.5 * params.pad_face_width(i) * normal[i].abs();
            }
        }
        out.bias.clear();
        for j in 0..m {
            out.bias.extend_from_slice(jac.column(j).as_slice());
            if angle_terms {
                out.bias.extend((0..m).map(|k| scratch.d[(j, k)]));
            } else {
                out.bias.resize(out.bias.len() + m, 0.0);
            }
        }
        Ok(())
    }

    /// Per joint, into `var`: the residual's noise variance at one tick,
    /// N^2 m^2: the forces through the Jacobian's columns, the points of
    /// link `j`'s pads, the angles through [`Self::residual_jacobian`];
    /// the scratch is [`Scratch::prepare`]d for the tick.
    pub(super) fn variance_into(
        var: &mut Vec<f64>,
        model: &LimbModel,
        params: &SafetyParams,
        scratch: &Scratch,
        f: &Vector,
    ) {
        let jac = &scratch.jac;
        let noise = &params.sensor_noise;
        let contacts = &model.contacts().contacts;
        var.clear();
        var.extend((0..model.num_links()).map(|j| noise.force_n.powi(2) * jac.column(j).norm_squared()));
        for (i, c) in contacts.iter().enumerate() {
            var[c.link] += noise.position_m.powi(2) * limb_model::points::point(f, i).norm_squared();
        }
        if noise.angle_rad > 0.0 {
            for (j, v) in var.iter_mut().enumerate() {
                *v += noise.angle_rad.powi(2) * scratch.d.row(j).norm_squared();
            }
        }
    }
}
