//! [`Controller::build_qp`]: the QP of Fig. 2 at a measured state (the
//! linear model of Eq. 14-19 at the state, the contact frames, the
//! stability gradient and the normal-force reserve), and the layout of its
//! rows.

use limb_model::{ContactFrames, ContactSet, LimbModel, LinearModel};

use super::{Controller, MpcState};
use crate::error::{MpcError, check_vec};
use crate::params::MpcParams;
use crate::qp::{ConstraintRow, QpData, QpInputs};
use crate::reserve::NormalForceReserve;
use crate::{Matrix, Vector};

impl Controller {
    pub(super) fn row_layout(params: &MpcParams, m: usize, n: usize) -> Vec<ConstraintRow> {
        let nd = 2 * n;
        let z = Vector::zeros(nd);
        let q = Vector::zeros(m);
        let linear = LinearModel {
            dq_dxeq: Matrix::zeros(m, nd),
            df_dxeq: Matrix::zeros(nd, nd),
            jacobian: Matrix::zeros(nd, m),
            system: Matrix::zeros(m, m),
        };
        let frames = ContactFrames { normals: z.clone(), tangents: z.clone(), links: vec![0; n] };
        let inputs = QpInputs {
            q: q.clone(),
            dq_des: q,
            f: z,
            linear,
            frames,
            stability: None,
            force_reserve: NormalForceReserve::NONE,
        };
        QpData::build(inputs, params).rows
    }

    fn check_state(&self, state: &MpcState, dq_des: &Vector) -> Result<(), MpcError> {
        let m = self.model.num_links();
        let nd = 2 * self.model.num_contacts();
        for (what, v, len) in [
            ("q", &state.q, m),
            ("x", &state.x, nd),
            ("f", &state.f, nd),
            ("x_eq", &state.x_eq, nd),
            ("dq_des", dq_des, m),
        ] {
            check_vec(what, v, len)?;
        }
        Ok(())
    }

    /// The model with each contact moved to where it is measured: the
    /// projection of `x_i` on its link's axis, clamped to the link.
    fn model_at_contacts(&self, state: &MpcState) -> Result<LimbModel, MpcError> {
        let joints = self.model.joint_positions(&state.q)?;
        let mut contacts: ContactSet = self.model.contacts().clone();
        for (i, c) in contacts.contacts.iter_mut().enumerate() {
            let a = state.q[c.link];
            let rel = limb_model::points::point(&state.x, i) - joints[c.link];
            let d = rel.dot(&nalgebra::Vector2::new(a.cos(), a.sin()));
            c.distance_m = d.clamp(0.0, self.model.params().links[c.link].length_m);
        }
        Ok(self.model.with_contacts(contacts)?)
    }

    /// Build the QP of Fig. 2 at `state` for the desired change `dq_des`
    /// (rad) without solving it.
    pub fn build_qp(&self, state: &MpcState, dq_des: &Vector) -> Result<QpData, MpcError> {
        self.check_state(state, dq_des)?;
        let estimated;
        let model = if self.params.estimate_contacts {
            estimated = self.model_at_contacts(state)?;
            &estimated
        } else {
            &self.model
        };
        let lin = model.linearize(&state.q, &self.stiffness, &state.f, self.params.linearization)?;
        let (q, f) = if self.params.predict_settling {
            // Pending displacement p = x_eq - x - K^-1 f, and the state the
            // limb settles to: q + Q p, f + F p.
            let pending = &state.x_eq - &state.x - self.stiffness.compliance()? * &state.f;
            (&state.q + &lin.dq_dxeq * &pending, &state.f + &lin.df_dxeq * &pending)
        } else {
            (state.q.clone(), state.f.clone())
        };
        let frames = model.contact_frames(&q)?;
        let stability = match self.params.min_stability_nm_per_rad {
            Some(_) => Some(model.stability(&q, &self.stiffness, &f)?),
            None => None,
        };
        Ok(QpData::build(
            QpInputs {
                dq_des: dq_des - (&q - &state.q),
                q,
                f,
                linear: lin,
                frames,
                stability,
                force_reserve: self.force_reserve,
            },
            &self.params,
        ))
    }
}
