//! Building the world's bodies, colliders and joints from its plan
//! ([`Chain`]), in the order the solver sees them.

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use super::{Effector, G_EFF, G_ENV, G_LEG, G_TRUNK, JointAnchor, Limb, PadLaw, Underside, V2, polygon};
use crate::chain::Chain;
use crate::config::{EffectorRotation, JointKind, WorldConfig};
use crate::error::SimError;

/// The platform under the trunk (its top the base height below the base
/// joint, -0.1 m for the default ragdoll) and the one under the limb.
pub(super) fn insert_platforms(world: &mut PhysicsWorld, cfg: &WorldConfig) {
    let env = InteractionGroups::new(G_ENV, G_LEG | G_TRUNK, InteractionTestMode::And);
    for (b, friction) in [(cfg.trunk_platform(), 0.8), (cfg.leg_platform(), 0.5)] {
        world.insert_collider(
            ColliderBuilder::cuboid(b.half_m[0], b.half_m[1])
                .translation(V2::new(b.center_m[0], b.center_m[1]))
                .collision_groups(env)
                .friction(friction),
            None,
        );
    }
}

/// The limb's bodies at the absolute angles `q0`, their proximal joints at
/// `joints_at` (the distal end last): each link a rod with its own centre
/// of mass, the distal segment (the foot: toes up, its frame turned from
/// the last link's by its rest angle), then their colliders (each link's
/// tapered underside and top, the distal segment's outline).
pub(super) fn insert_limb(
    world: &mut PhysicsWorld,
    cfg: &WorldConfig,
    chain: &Chain,
    q0: &[f64],
    joints_at: &[V2],
) -> Result<Limb, SimError> {
    let leg = InteractionGroups::new(G_LEG, G_ENV | G_EFF, InteractionTestMode::And);
    let links: Vec<RigidBodyHandle> = chain
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| {
            // Rod inertia about the centre of mass.
            let inertia = l.mass_kg * l.length_m * l.length_m / 12.0;
            world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(joints_at[i])
                    .rotation(q0[i])
                    .can_sleep(false)
                    .additional_mass_properties(MassProperties::new(
                        V2::new(l.com_m[0], l.com_m[1]),
                        l.mass_kg,
                        inertia,
                    )),
            )
        })
        .collect();
    let last_q = q0[q0.len() - 1];
    let end = joints_at[chain.num_links()];
    let distal = chain.distal.as_ref().map(|d| {
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(end)
                .rotation(last_q + d.rest_rad)
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(
                    V2::new(d.com_m[0], d.com_m[1]),
                    d.mass_kg,
                    d.inertia_kgm2,
                )),
        );
        (body, d)
    });
    let friction = cfg.effector.friction;
    let mut colliders = Vec::new();
    for (l, &body) in chain.links.iter().zip(&links) {
        let [r0, r1] = l.radius_m;
        let shape = polygon(&[
            V2::new(0.0, -r0),
            V2::new(l.length_m, -r1),
            V2::new(l.length_m, r1),
            V2::new(0.0, r0),
        ])?;
        colliders.push(
            world.insert_collider(shape.density(0.0).collision_groups(leg).friction(friction), Some(body)),
        );
    }
    if let Some((body, d)) = &distal
        && let Some(outline) = &d.outline_m
    {
        let points: Vec<V2> = outline.iter().map(|p| V2::new(p[0], p[1])).collect();
        colliders.push(world.insert_collider(
            polygon(&points)?.density(0.0).collision_groups(leg).friction(friction),
            Some(*body),
        ));
    }
    Ok(Limb {
        links,
        link_lengths_m: chain.links.iter().map(|l| l.length_m).collect(),
        distal: distal.map(|(b, d)| (b, d.rest_rad)),
        colliders,
        passive: chain.passive,
    })
}

/// The limb's revolute joints from the base out, each with its limits and
/// its damping (a velocity motor held at 0): the base joint on the trunk at
/// `base` (the trunk's body and the anchor on it), each link on the last
/// one's distal end, the distal segment on the last link (its limits about
/// its rest angle). With multibody joints the
/// coordinates are set to the start angles `q0`. Returns the joints'
/// anchors.
pub(super) fn insert_joints(
    world: &mut PhysicsWorld,
    cfg: &WorldConfig,
    chain: &Chain,
    base: (RigidBodyHandle, V2),
    limb: &Limb,
    q0: &[f64],
) -> Result<Vec<JointAnchor>, SimError> {
    let links = &limb.links;
    let revolute = |a1: V2, lim: Option<[f64; 2]>, damping: f64| {
        let j = RevoluteJointBuilder::new()
            .local_anchor1(a1)
            .local_anchor2(V2::ZERO)
            .contacts_enabled(false)
            .motor_model(MotorModel::ForceBased)
            .motor_velocity(0.0, damping);
        match lim {
            Some(lim) => j.limits(lim),
            None => j,
        }
    };
    // (parent, child, anchor on the parent, limits, damping) from the
    // base out.
    let first = &chain.links[0];
    let mut joint_list = vec![(base.0, links[0], base.1, Some(first.limits_rad), first.damping_nms_per_rad)];
    for i in 1..chain.num_links() {
        joint_list.push((
            links[i - 1],
            links[i],
            V2::new(chain.links[i - 1].length_m, 0.0),
            Some(chain.links[i].limits_rad),
            chain.links[i].damping_nms_per_rad,
        ));
    }
    let distal = limb.distal.zip(chain.distal.as_ref());
    if let Some(((body, rest), d)) = distal {
        // Its relative angle is measured from the rest angle.
        let lim = d.limits_rad.map(|[lo, hi]| [lo + rest, hi + rest]);
        let last = chain.num_links() - 1;
        joint_list.push((
            links[last],
            body,
            V2::new(chain.links[last].length_m, 0.0),
            lim,
            d.damping_nms_per_rad,
        ));
    }
    let mut last_mb = None;
    for &(b1, b2, a1, lim, damping) in &joint_list {
        let j = revolute(a1, lim, damping);
        match cfg.joints {
            JointKind::Multibody => {
                last_mb = Some(
                    world
                        .insert_multibody_joint(b1, b2, j)
                        .ok_or_else(|| SimError::Simulation("invalid multibody chain".into()))?,
                );
            }
            JointKind::Impulse => {
                world.insert_impulse_joint(b1, b2, j);
            }
        }
    }
    // A multibody starts with every joint coordinate at 0 and places its
    // links from them: set the start angles as coordinates, then place
    // the bodies by forward kinematics.
    if let Some(h) = last_mb {
        let PhysicsWorld { multibody_joints, bodies, .. } = world;
        let (mb, _) =
            multibody_joints.get_mut(h).ok_or_else(|| SimError::Simulation("multibody not found".into()))?;
        let mut disp = vec![0.0; mb.ndofs()];
        let mut rel: Vec<(RigidBodyHandle, f64)> = links
            .iter()
            .enumerate()
            .map(|(i, &b)| (b, if i == 0 { q0[0] } else { q0[i] - q0[i - 1] }))
            .collect();
        if let Some((body, rest)) = limb.distal {
            rel.push((body, rest));
        }
        for (body, angle) in rel {
            let id = mb
                .links()
                .find(|l| l.rigid_body_handle() == body)
                .map(|l| l.assembly_id())
                .ok_or_else(|| SimError::Simulation("multibody link not found".into()))?;
            disp[id] = angle;
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, false);
    }
    Ok(joint_list
        .iter()
        .map(|&(body1, body2, local1, _, _)| JointAnchor { body1, body2, local1, local2: V2::ZERO })
        .collect())
}

/// The effectors: under each link at its contact distance, flush with the
/// underside, their contact face on top (local +y), their equilibrium at
/// the face (no force).
pub(super) fn insert_effectors(
    world: &mut PhysicsWorld,
    cfg: &WorldConfig,
    chain: &Chain,
    q0: &[f64],
    joints_at: &[V2],
    contact_distances_m: &[f64],
) -> Vec<Effector> {
    let e = &cfg.effector;
    let eff = InteractionGroups::new(G_EFF, G_LEG, InteractionTestMode::And);
    let mut effectors = Vec::with_capacity(chain.num_effectors());
    for ((&link, &d), pad) in chain.pad_links.iter().zip(contact_distances_m).zip(&chain.pads) {
        let law = PadLaw::of(pad, e);
        let l = &chain.links[link];
        let u = Underside { length_m: l.length_m, radius_m: l.radius_m };
        let (origin, angle) = (joints_at[link], q0[link]);
        let (p_local, taper) = u.at(d);
        let rot = Rotation::new(angle);
        let face = origin + rot * p_local;
        let eff_angle = angle + taper;
        let down = Rotation::new(eff_angle) * V2::new(0.0, -0.5 * e.height_m);
        // The rotational damper tau = -d theta_dot (Eq. 24, sign corrected)
        // is applied as Rapier's implicit angular damping, c = d / I: an
        // explicit torque is unstable at 1 kHz (d dt / I = 7.2 > 2 for the
        // 1 kg box, I = m (w^2 + h^2) / 12 = 2.8e-3 kg m^2).
        let inertia = e.mass_kg * (law.face_width_m.powi(2) + e.height_m.powi(2)) / 12.0;
        let damping = match e.rotation {
            EffectorRotation::Passive => e.rotational_damping_nms_per_rad / inertia,
            EffectorRotation::Servo { .. } => 0.0,
        };
        let body = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(face + down)
                .rotation(eff_angle)
                .angular_damping(damping)
                .can_sleep(false),
        );
        let collider = world.insert_collider(
            ColliderBuilder::cuboid(0.5 * law.face_width_m, 0.5 * e.height_m)
                .mass(e.mass_kg)
                .friction(e.friction)
                .collision_groups(eff),
            Some(body),
        );
        effectors.push(Effector {
            link,
            law,
            body,
            collider,
            offset_rad: taper,
            x_eq: face,
            impedance_n: Vector2::zeros(),
        });
    }
    effectors
}
