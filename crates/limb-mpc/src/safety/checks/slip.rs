//! Slip: a pad's drift along its link since the task started beyond
//! [`SafetyParams::max_slip_m`]. A measured slip is compared as it is; an
//! estimated one (from the contact positions and the angles, through the
//! model's kinematics) is widened by its noise ([`SlipCheck::sigma_m`]).

use limb_model::{LimbModel, Pose};

use crate::Vector;
use crate::safety::checks::Alarms;
use crate::safety::event::SafetyEventKind;
use crate::safety::params::SafetyParams;

/// Each contact's position along its link at the task's start (for an
/// estimated slip).
#[derive(Debug, Clone, Default)]
pub struct SlipCheck {
    baseline: Option<Vec<f64>>,
}

/// Each contact's position along its link, m, from the model's kinematics.
fn along_links(model: &LimbModel, pose: &Pose, x: &Vector) -> Vec<f64> {
    let joints = pose.joints();
    model
        .contacts()
        .contacts
        .iter()
        .enumerate()
        .map(|(i, c)| (limb_model::points::point(x, i) - joints[c.link]).dot(&pose.along(c.link)))
        .collect()
}

impl SlipCheck {
    /// Forget the history: slip is measured from the next tick.
    pub fn reset(&mut self) {
        self.baseline = None;
    }

    /// The noise of the slip the monitor estimates, m, per contact: the
    /// contact's position along its link is `(x_i - o_l) . u_l`, so it reads
    /// the position's noise, the link's angle through the contact's offset
    /// from the axis (its radius) and the proximal angles through their
    /// lengths; a drift is the difference of two such readings (`sqrt 2`).
    pub fn sigma_m(model: &LimbModel, p: &SafetyParams) -> Vec<f64> {
        let noise = &p.sensor_noise;
        let links = &model.params().links;
        model
            .contacts()
            .contacts
            .iter()
            .map(|c| {
                let lever2 = links[c.link].radius_m.powi(2)
                    + links.iter().take(c.link).map(|l| l.length_m.powi(2)).sum::<f64>();
                (2.0 * (noise.position_m.powi(2) + noise.angle_rad.powi(2) * lever2)).sqrt()
            })
            .collect()
    }

    /// Each contact's slip this tick, m: `measured` when the robot gives it,
    /// else estimated from the measured angles' pose and the contact
    /// positions `x`; events for those beyond the limit.
    pub fn check(
        &mut self,
        model: &LimbModel,
        measured: Option<&Vector>,
        pose: &Pose,
        x: &Vector,
        p: &SafetyParams,
        alarms: &mut Alarms<'_>,
    ) -> Vec<f64> {
        let estimated = measured.is_none();
        let slip: Vec<f64> = match measured {
            Some(v) => v.iter().copied().collect(),
            None => {
                let along = along_links(model, pose, x);
                let base = self.baseline.get_or_insert_with(|| along.clone());
                along.iter().zip(base.iter()).map(|(a, b)| a - b).collect()
            }
        };
        // An estimate's noise widens the limit; it is computed only for a
        // slip beyond the limit itself.
        let mut noise: Option<Vec<f64>> = None;
        for (i, &d) in slip.iter().enumerate() {
            if d.abs() <= p.max_slip_m {
                continue;
            }
            let sigma = if estimated { noise.get_or_insert_with(|| Self::sigma_m(model, p))[i] } else { 0.0 };
            if d.abs() > p.max_slip_m + p.sensor_noise.sigmas * sigma {
                alarms.raise(i, SafetyEventKind::Slip { contact: i, slip_m: d });
            }
        }
        slip
    }
}
