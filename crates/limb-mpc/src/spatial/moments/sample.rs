//! One quasi-static tick's terms of the 3D external-moment check
//! ([`Sample`], built by [`sample`]), and their mean over ticks: the
//! statistic, its band's terms and its variance, each as the module doc of
//! [`super`] derives them.

use limb_model::SpatialModel;
use limb_model::spatial::DIM3;
use nalgebra::Vector3;

use super::PadReading;
use crate::error::MpcError;
use crate::safety::SafetyParams;
use crate::{Matrix, Vector};

/// One quasi-static tick's terms, or their mean over several ticks; each
/// flat, coordinate after coordinate.
#[derive(Debug, Clone, Default)]
pub(super) struct Sample {
    /// `tau_ext`, per coordinate.
    pub tau: Vec<f64>,
    /// Each link's gravity share, per coordinate (`j * links + k`).
    pub gravity: Vec<f64>,
    /// Each point's moment through each lever segment, per coordinate
    /// (`j * n * links + i * links + s`).
    pub levers: Vec<f64>,
    /// Each pad's `v_e` (its force's moment per metre along its link), per
    /// coordinate (`j * pads + e`), N.
    pub cop: Vec<f64>,
    /// `J`'s column of each coordinate (`j * 3n + r`), then `D`'s row
    /// (`j * m + k`) after all of them.
    pub bias: Vec<f64>,
    /// The variance of `tau_ext`, per coordinate, N^2 m^2.
    pub var: Vec<f64>,
    /// How far each pad's force may act from where the statistic puts it,
    /// along its link, m: half its face unmeasured, the reading's noise
    /// band measured.
    pub reach: Vec<f64>,
}

impl Sample {
    fn fields(&mut self) -> [&mut Vec<f64>; 7] {
        [
            &mut self.tau,
            &mut self.gravity,
            &mut self.levers,
            &mut self.cop,
            &mut self.bias,
            &mut self.var,
            &mut self.reach,
        ]
    }

    fn fields_of(&self) -> [&Vec<f64>; 7] {
        [&self.tau, &self.gravity, &self.levers, &self.cop, &self.bias, &self.var, &self.reach]
    }

    /// `self` becomes the mean of `samples`.
    pub fn mean_of<'a>(&mut self, samples: impl ExactSizeIterator<Item = &'a Sample>) {
        let w = 1.0 / samples.len().max(1) as f64;
        for v in self.fields() {
            v.clear();
        }
        for s in samples {
            for (a, b) in self.fields().into_iter().zip(s.fields_of()) {
                a.resize(b.len(), 0.0);
                a.iter_mut().zip(b.iter()).for_each(|(x, y)| *x += w * y);
            }
        }
    }
}

/// The terms of one tick (see the module doc).
pub(super) fn sample(
    model: &SpatialModel,
    p: &SafetyParams,
    q: &Vector,
    f: &Vector,
    pads: &[PadReading],
) -> Result<Sample, MpcError> {
    let (m, links) = (model.num_dofs(), model.num_links());
    let pose = model.pose(q)?;
    let jac = model.contact_jacobian(q)?;
    let d: Matrix = model.jacobian_transpose_derivative(q, f)? - model.gravity_jacobian(q)?;
    let tau: Vector = jac.tr_mul(f) - model.gravity(q)?;
    let shares = (0..links).map(|k| model.link_gravity(q, k)).collect::<Result<Vec<_>, _>>()?;
    let points = model.contact_positions(q)?;
    let of_link = model.coordinate_links();
    let noise = &p.sensor_noise;
    let mut s = Sample { tau: tau.as_slice().to_vec(), ..Sample::default() };
    for j in 0..m {
        let lj = of_link[j];
        let axis = pose.axes[j];
        s.gravity.extend(shares.iter().map(|g| g[j]));
        for (i, c) in model.contacts().iter().enumerate() {
            let fi: Vector3<f64> = f.fixed_rows::<3>(DIM3 * i).into_owned();
            let pi: Vector3<f64> = points.fixed_rows::<3>(DIM3 * i).into_owned();
            for k in 0..links {
                let segment = if k < lj || k > c.link {
                    Vector3::zeros()
                } else if k < c.link {
                    pose.origins[k + 1] - pose.origins[k]
                } else {
                    pi - pose.origins[k]
                };
                s.levers.push(axis.dot(&segment.cross(&fi)));
            }
        }
        for pad in pads {
            let along = match pose.origins.get(pad.link + 1) {
                Some(tip) if pad.link >= lj => (tip - pose.origins[pad.link]).normalize(),
                _ => Vector3::zeros(),
            };
            let v = axis.dot(&along.cross(&pad.force));
            // A measured centre of pressure moves the force there.
            s.tau[j] += pad.along_m.unwrap_or(0.0) * v;
            s.cop.push(v);
        }
        let col = jac.column(j);
        s.var.push(
            noise.force_n.powi(2) * col.norm_squared() + noise.angle_rad.powi(2) * d.row(j).norm_squared(),
        );
        s.bias.extend(col.iter());
    }
    for j in 0..m {
        s.bias.extend(d.row(j).iter());
    }
    s.reach = pads
        .iter()
        .enumerate()
        .map(|(e, pad)| match pad.along_m {
            Some(_) => noise.sigmas * noise.position_m,
            None => 0.5 * p.pad_face_width(e),
        })
        .collect();
    Ok(s)
}
