//! [`SimWorld`]: the Rapier world, the 1 kHz impedance law and sensing.

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use crate::chain::Chain;
use crate::config::{EffectorRotation, JointKind, WorldConfig};
use crate::error::{SimError, config_err};

/// Rapier's 2-vector (glam).
type V2 = rapier2d_f64::math::Vector;

fn na(v: V2) -> Vector2<f64> {
    Vector2::new(v.x, v.y)
}

fn gl(v: Vector2<f64>) -> V2 {
    V2::new(v.x, v.y)
}

/// Collision groups: the platform (1), the leg (2), the effectors (3), the
/// trunk (4). The trunk touches only the platform (the hip joint holds it to
/// the thigh), the effectors only the leg.
const G_ENV: Group = Group::GROUP_1;
const G_LEG: Group = Group::GROUP_2;
const G_EFF: Group = Group::GROUP_3;
const G_TRUNK: Group = Group::GROUP_4;

/// What the controller can measure, converted to nalgebra. Per link
/// (`m`, the limb's) and per effector (`n`, one per contact).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensed {
    /// Simulated time, s.
    pub t_s: f64,
    /// Absolute link angles from the horizontal, rad (`m`; the leg's thigh
    /// and shank).
    pub q: Vec<f64>,
    /// Contact positions: the centres of the effectors' contact faces, m.
    pub contact_m: Vec<Vector2<f64>>,
    /// Where each effector's force acts on the limb: its centre of pressure
    /// on the face (what a force-torque sensor at the pad gives), averaged
    /// like `force_n`, m. A pad turning about an axis behind its face moves
    /// it off the centre by about `(T/N) h/2` for a tangential force `T`.
    pub pressure_center_m: Vec<Vector2<f64>>,
    /// Contact forces of the effectors on the limb, read from the contact
    /// solver and averaged over `force_smoothing_steps` steps, N.
    pub force_n: Vec<Vector2<f64>>,
    /// The impedance-law force on each effector at the last step, N.
    pub impedance_n: Vec<Vector2<f64>>,
    /// Effector poses `[x, y, angle]`, m and rad.
    pub effector_pose: Vec<[f64; 3]>,
    /// Current equilibrium positions, m.
    pub x_eq: Vec<Vector2<f64>>,
    /// Trunk displacement from its start, m.
    pub trunk_displacement_m: f64,
    /// Largest joint-anchor separation of the limb's joints, m.
    pub joint_anchor_error_m: f64,
    /// Relative joint angles, rad: link 0 relative to the trunk, link `i`
    /// relative to link `i - 1`, then the distal segment's from its rest
    /// angle if there is one (the leg's `[hip, knee, ankle]`).
    pub joint_angles_rad: Vec<f64>,
}

/// Handles of one ragdoll joint, for measuring its anchors.
#[derive(Debug, Clone, Copy)]
struct JointAnchor {
    body1: RigidBodyHandle,
    body2: RigidBodyHandle,
    local1: V2,
    local2: V2,
}

/// One link's underside: the contact surface the effector sits on.
#[derive(Debug, Clone, Copy)]
struct Underside {
    length_m: f64,
    radius_m: [f64; 2],
}

impl Underside {
    /// Point on the underside at distance `d` from the proximal joint and the
    /// surface angle relative to the link axis (the taper), in link coordinates.
    fn at(&self, d: f64) -> (V2, f64) {
        let [r0, r1] = self.radius_m;
        let p = V2::new(d, -(r0 + (r1 - r0) * d / self.length_m));
        (p, ((r0 - r1) / self.length_m).atan())
    }
}

/// One effector's face width and impedance law: its own
/// (`limb_model::EffectorDescription`) or the world's
/// ([`crate::EffectorConfig`]).
#[derive(Debug, Clone, Copy)]
struct PadLaw {
    face_width_m: f64,
    stiffness_n_per_m: f64,
    damping_ns_per_m: f64,
}

impl PadLaw {
    fn of(pad: &limb_model::EffectorDescription, e: &crate::EffectorConfig) -> Self {
        Self {
            face_width_m: pad.face_width_m.unwrap_or(e.face_width_m),
            stiffness_n_per_m: pad.stiffness_n_per_m.unwrap_or(e.stiffness_n_per_m),
            damping_ns_per_m: pad.damping_ns_per_m.unwrap_or(e.damping_ns_per_m),
        }
    }
}

/// The physics world: platform, trunk, the limb (the ragdoll leg, or the
/// limb of `WorldConfig::limb`), one effector per contact.
pub struct SimWorld {
    cfg: WorldConfig,
    world: PhysicsWorld,
    trunk: RigidBodyHandle,
    /// The chain's links, from the base out.
    links: Vec<RigidBodyHandle>,
    link_lengths_m: Vec<f64>,
    /// The segment hanging from the last link (the foot), and its rest angle.
    distal: Option<(RigidBodyHandle, f64)>,
    limb_colliders: Vec<ColliderHandle>,
    /// The link each effector holds.
    pad_links: Vec<usize>,
    /// Each effector's face width and impedance law.
    pads: Vec<PadLaw>,
    effectors: Vec<RigidBodyHandle>,
    /// Each effector's angle less its link's when its face lies on the
    /// link's underside (the taper of the link at the contact), rad.
    effector_offsets_rad: Vec<f64>,
    effector_colliders: Vec<ColliderHandle>,
    anchors: Vec<JointAnchor>,
    trunk_start: V2,
    x_eq: Vec<V2>,
    t_s: f64,
    force_hist: std::collections::VecDeque<(Vec<Vector2<f64>>, Vec<f64>)>,
    impedance: Vec<Vector2<f64>>,
    loads: LimbLoads,
    blocks: Vec<ColliderHandle>,
}

/// External loads on the limb (fault injection): applied at every physics
/// step until changed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimbLoads {
    /// A force (world frame, N) on a link (0 the thigh, 1 the shank), at a
    /// distance along it from its proximal joint, m: `(link, distance, force)`.
    pub push: Option<(usize, f64, [f64; 2])>,
    /// A moment at joint 1 (the knee), N m: `+` on link 1, `-` on link 0.
    pub knee_torque_nm: f64,
}

impl std::fmt::Debug for SimWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimWorld").field("t_s", &self.t_s).field("x_eq", &self.x_eq).finish()
    }
}

fn polygon(points: &[V2]) -> Result<ColliderBuilder, SimError> {
    ColliderBuilder::convex_hull(points).ok_or_else(|| SimError::Simulation("degenerate link shape".into()))
}

impl SimWorld {
    /// Build the world with the limb at absolute angles `q0` (rad, one per
    /// link) and the effectors under it at `contact_distances_m` along
    /// their links (one per effector), their equilibrium positions at their
    /// contact faces (no force).
    ///
    /// # Examples
    ///
    /// The default ragdoll left on its effectors for a tenth of a second:
    /// it sinks into their springs but stays where it was built.
    ///
    /// ```
    /// use limb_sim::{SimWorld, WorldConfig};
    ///
    /// let mut world = SimWorld::new(&WorldConfig::default(), &[0.2, -0.1], &[0.2, 0.198])?;
    /// world.step_n(100)?;
    /// let s = world.sense();
    /// assert!((s.q[0] - 0.2).abs() < 0.05 && (s.q[1] + 0.1).abs() < 0.05, "{:?}", s.q);
    /// assert!(world.limb_mass_kg() > 15.0);
    /// # Ok::<(), limb_sim::SimError>(())
    /// ```
    pub fn new(cfg: &WorldConfig, q0: &[f64], contact_distances_m: &[f64]) -> Result<Self, SimError> {
        cfg.validate()?;
        let chain = Chain::of(cfg);
        if q0.len() != chain.num_links() || !q0.iter().all(|v| v.is_finite()) {
            return Err(config_err(
                "q0",
                format!("needs one finite angle per link ({}), got {q0:?}", chain.num_links()),
            ));
        }
        cfg.check_contact_distances(contact_distances_m)?;
        let r = &cfg.ragdoll;
        let e = &cfg.effector;
        let mut world = PhysicsWorld::new();
        world.gravity = V2::new(0.0, -cfg.gravity_mps2);
        world.integration_parameters.dt = cfg.dt_s;
        world.integration_parameters.num_solver_iterations = cfg.solver_iterations;
        world.integration_parameters.contact_recycling = cfg.contact_recycling;
        let env = InteractionGroups::new(G_ENV, G_LEG | G_TRUNK, InteractionTestMode::And);
        let trunk_groups = InteractionGroups::new(G_TRUNK, G_ENV, InteractionTestMode::And);
        let leg = InteractionGroups::new(G_LEG, G_ENV | G_EFF, InteractionTestMode::And);
        let eff = InteractionGroups::new(G_EFF, G_LEG, InteractionTestMode::And);

        // Platform: under the trunk (its top the base height below the base
        // joint, -0.1 m for the default ragdoll) and under the limb.
        let trunk_half = V2::new(0.3, chain.base_height_m);
        let under_trunk = cfg.trunk_platform();
        world.insert_collider(
            ColliderBuilder::cuboid(under_trunk.half_m[0], under_trunk.half_m[1])
                .translation(V2::new(under_trunk.center_m[0], under_trunk.center_m[1]))
                .collision_groups(env)
                .friction(0.8),
            None,
        );
        let platform = cfg.leg_platform();
        world.insert_collider(
            ColliderBuilder::cuboid(platform.half_m[0], platform.half_m[1])
                .translation(V2::new(platform.center_m[0], platform.center_m[1]))
                .collision_groups(env)
                .friction(0.5),
            None,
        );
        // Trunk: a free body resting on the platform, the base joint at its
        // distal end.
        let trunk_pos = V2::new(-trunk_half.x - 0.02, 0.0);
        let trunk = world.insert_body(RigidBodyBuilder::dynamic().translation(trunk_pos).can_sleep(false));
        world.insert_collider(
            ColliderBuilder::cuboid(trunk_half.x, trunk_half.y)
                .mass(r.trunk_mass_kg)
                .collision_groups(trunk_groups)
                .friction(0.8),
            Some(trunk),
        );

        // The links' proximal joints by forward kinematics, the distal end last.
        let mut joints_at = vec![V2::ZERO];
        for (l, &q) in chain.links.iter().zip(q0) {
            let last = joints_at[joints_at.len() - 1];
            joints_at.push(last + V2::new(l.length_m * q.cos(), l.length_m * q.sin()));
        }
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
        // The distal segment (the foot: toes up, its frame turned a quarter
        // turn from the shank's).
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
        let mut limb_colliders = Vec::new();
        for (l, &body) in chain.links.iter().zip(&links) {
            let [r0, r1] = l.radius_m;
            let shape = polygon(&[
                V2::new(0.0, -r0),
                V2::new(l.length_m, -r1),
                V2::new(l.length_m, r1),
                V2::new(0.0, r0),
            ])?;
            limb_colliders.push(
                world.insert_collider(
                    shape.density(0.0).collision_groups(leg).friction(e.friction),
                    Some(body),
                ),
            );
        }
        if let Some((body, d)) = &distal
            && let Some(outline) = &d.outline_m
        {
            let points: Vec<V2> = outline.iter().map(|p| V2::new(p[0], p[1])).collect();
            limb_colliders.push(world.insert_collider(
                polygon(&points)?.density(0.0).collision_groups(leg).friction(e.friction),
                Some(*body),
            ));
        }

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
        let mut joint_list = vec![(
            trunk,
            links[0],
            V2::new(trunk_half.x + 0.02, 0.0),
            Some(first.limits_rad),
            first.damping_nms_per_rad,
        )];
        for i in 1..chain.num_links() {
            joint_list.push((
                links[i - 1],
                links[i],
                V2::new(chain.links[i - 1].length_m, 0.0),
                Some(chain.links[i].limits_rad),
                chain.links[i].damping_nms_per_rad,
            ));
        }
        if let Some((body, d)) = &distal {
            // Its relative angle is measured from the rest angle.
            let lim = d.limits_rad.map(|[lo, hi]| [lo + d.rest_rad, hi + d.rest_rad]);
            let last = chain.num_links() - 1;
            joint_list.push((
                links[last],
                *body,
                V2::new(chain.links[last].length_m, 0.0),
                lim,
                r.joint_damping_nms_per_rad,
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
            let PhysicsWorld { multibody_joints, bodies, .. } = &mut world;
            let (mb, _) = multibody_joints
                .get_mut(h)
                .ok_or_else(|| SimError::Simulation("multibody not found".into()))?;
            let mut disp = vec![0.0; mb.ndofs()];
            let mut rel: Vec<(RigidBodyHandle, f64)> = links
                .iter()
                .enumerate()
                .map(|(i, &b)| (b, if i == 0 { q0[0] } else { q0[i] - q0[i - 1] }))
                .collect();
            if let Some((body, d)) = &distal {
                rel.push((*body, d.rest_rad));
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
        let anchors = joint_list
            .iter()
            .map(|&(body1, body2, local1, _, _)| JointAnchor { body1, body2, local1, local2: V2::ZERO })
            .collect();

        // Effectors: under each link at the contact distance, flush with the
        // underside, their contact face on top (local +y).
        let n = chain.num_effectors();
        let mut effectors = Vec::with_capacity(n);
        let mut effector_offsets_rad = Vec::with_capacity(n);
        let mut effector_colliders = Vec::with_capacity(n);
        let mut x_eq = Vec::with_capacity(n);
        let pads: Vec<PadLaw> = chain.pads.iter().map(|p| PadLaw::of(p, e)).collect();
        for ((&link, &d), pad) in chain.pad_links.iter().zip(contact_distances_m).zip(&pads) {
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
            let inertia = e.mass_kg * (pad.face_width_m.powi(2) + e.height_m.powi(2)) / 12.0;
            let damping = match e.rotation {
                EffectorRotation::Passive => e.rotational_damping_nms_per_rad / inertia,
                EffectorRotation::Servo { .. } => 0.0,
            };
            effector_offsets_rad.push(taper);
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(face + down)
                    .rotation(eff_angle)
                    .angular_damping(damping)
                    .can_sleep(false),
            );
            let col = world.insert_collider(
                ColliderBuilder::cuboid(0.5 * pad.face_width_m, 0.5 * e.height_m)
                    .mass(e.mass_kg)
                    .friction(e.friction)
                    .collision_groups(eff),
                Some(body),
            );
            effectors.push(body);
            effector_colliders.push(col);
            x_eq.push(face);
        }
        Ok(Self {
            cfg: cfg.clone(),
            world,
            trunk,
            distal: distal.map(|(b, d)| (b, d.rest_rad)),
            links,
            link_lengths_m: chain.links.iter().map(|l| l.length_m).collect(),
            limb_colliders,
            pad_links: chain.pad_links,
            pads,
            effectors,
            effector_offsets_rad,
            effector_colliders,
            anchors,
            trunk_start: trunk_pos,
            x_eq,
            t_s: 0.0,
            force_hist: std::collections::VecDeque::new(),
            impedance: vec![Vector2::zeros(); n],
            loads: LimbLoads::default(),
            blocks: Vec::new(),
        })
    }

    /// The configuration the world was built with.
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Number of links `m` of the limb.
    pub fn num_links(&self) -> usize {
        self.links.len()
    }

    /// Number of effectors `n`.
    pub fn num_effectors(&self) -> usize {
        self.effectors.len()
    }

    /// The link each effector holds.
    pub fn pad_links(&self) -> &[usize] {
        &self.pad_links
    }

    /// Each link's length, proximal to distal joint, m.
    pub fn link_lengths_m(&self) -> &[f64] {
        &self.link_lengths_m
    }

    /// How many of [`SimWorld::outlines`] are the limb's (the rest are the
    /// effectors').
    pub fn limb_outline_count(&self) -> usize {
        self.limb_colliders.len()
    }

    /// Set the effectors' equilibrium positions (of their contact faces) from
    /// their stacked vector `[x0, y0, x1, y1, ...]` (the controller's
    /// `x_eq`), m.
    pub fn set_equilibrium_stacked(&mut self, x_eq: &limb_model::Vector) -> Result<(), SimError> {
        self.set_equilibrium(&limb_model::points::unstack("x_eq", x_eq)?)
    }

    /// Set the effectors' equilibrium positions (of their contact faces), m:
    /// one per effector.
    pub fn set_equilibrium(&mut self, x_eq: &[Vector2<f64>]) -> Result<(), SimError> {
        if x_eq.len() != self.effectors.len() {
            return Err(config_err(
                "x_eq",
                format!("needs one point per effector ({}), got {}", self.effectors.len(), x_eq.len()),
            ));
        }
        if !x_eq.iter().all(|v| v.iter().all(|c| c.is_finite())) {
            return Err(SimError::Simulation("x_eq contains NaN or an infinity".into()));
        }
        self.x_eq = x_eq.iter().map(|&p| gl(p)).collect();
        Ok(())
    }

    /// The current equilibrium positions, m.
    pub fn equilibrium(&self) -> Vec<Vector2<f64>> {
        self.x_eq.iter().map(|&p| na(p)).collect()
    }

    /// Put a raised block on the leg's platform (an obstacle): centred at
    /// world `x_m`, `width_m` wide, `height_m` above the platform's top.
    pub fn add_platform_block(&mut self, x_m: f64, width_m: f64, height_m: f64) -> Result<(), SimError> {
        if !(x_m.is_finite()
            && width_m.is_finite()
            && height_m.is_finite()
            && width_m > 0.0
            && height_m > 0.0)
        {
            return Err(config_err("block", "needs finite x_m and positive width_m, height_m"));
        }
        let env = InteractionGroups::new(G_ENV, G_LEG | G_TRUNK, InteractionTestMode::And);
        let handle = self.world.insert_collider(
            ColliderBuilder::cuboid(0.5 * width_m, 0.5 * height_m)
                .translation(V2::new(x_m, self.cfg.leg_platform_top_m + 0.5 * height_m))
                .collision_groups(env)
                .friction(0.5),
            None,
        );
        self.blocks.push(handle);
        Ok(())
    }

    /// The force the blocks of [`SimWorld::add_platform_block`] exert on the
    /// leg at the last step (the magnitude of the sum of the contact
    /// solver's impulses over `dt`), N; 0 without blocks.
    pub fn obstacle_force_n(&self) -> f64 {
        let mut total = V2::ZERO;
        for &b in &self.blocks {
            for &leg in &self.limb_colliders {
                let Some(pair) = self.world.narrow_phase.contact_pair(b, leg) else { continue };
                for m in pair.solver_manifolds() {
                    let n = m.data.normal;
                    let t = V2::new(-n.y, n.x);
                    for p in &m.points {
                        total += n * p.data.impulse + t * p.data.tangent_impulse[0];
                    }
                }
            }
        }
        total.length() / self.cfg.dt_s
    }

    /// Set the external loads on the leg (see [`LimbLoads`]).
    pub fn set_loads(&mut self, loads: LimbLoads) -> Result<(), SimError> {
        let m = self.links.len();
        let finite = loads.knee_torque_nm.is_finite()
            && (loads.knee_torque_nm == 0.0 || m >= 2)
            && loads.push.is_none_or(|(l, d, f)| l < m && d.is_finite() && f.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(config_err(
                "loads",
                format!(
                    "needs a link below {m}, a knee (joint 1) for a moment, and finite values, got {loads:?}"
                ),
            ));
        }
        self.loads = loads;
        Ok(())
    }

    /// Where on effector `i`'s face the force `f` with moment `m` about the
    /// face's centre acts (the centre of pressure), kept on the face; the
    /// centre when the force has no component across the face.
    fn pressure_center(&self, i: usize, f: Vector2<f64>, m: f64) -> Vector2<f64> {
        let body = &self.world.bodies[self.effectors[i]];
        let a = body.rotation().angle();
        let (c, u) = (na(self.face_center(i)), Vector2::new(a.cos(), a.sin()));
        // cross(s u, f) = m along the face's direction u.
        let arm = u.perp(&f);
        let half = 0.5 * self.pads[i].face_width_m;
        if arm.abs() < 1e-9 {
            return c;
        }
        c + u * (m / arm).clamp(-half, half)
    }

    fn face_center(&self, i: usize) -> V2 {
        let body = &self.world.bodies[self.effectors[i]];
        body.position().transform_point(V2::new(0.0, 0.5 * self.cfg.effector.height_m))
    }

    /// Advance one physics step: the impedance law (Eq. 23 with the damping
    /// sign corrected: damping opposes motion; the rotational damper of Eq. 24
    /// is the body's implicit angular damping), then Rapier, then the
    /// contact-force reading.
    pub fn step(&mut self) -> Result<(), SimError> {
        let e = &self.cfg.effector;
        let g = self.cfg.gravity_mps2;
        for i in 0..self.effectors.len() {
            let x = self.face_center(i);
            let body = &mut self.world.bodies[self.effectors[i]];
            let v = body.linvel();
            // f = K (x_eq - x) - D x_dot + G_hat, G_hat = m g upward.
            let pad = &self.pads[i];
            let f = (self.x_eq[i] - x) * pad.stiffness_n_per_m - v * pad.damping_ns_per_m
                + V2::new(0.0, body.mass() * g);
            body.reset_forces(true);
            body.add_force(f, true);
            self.impedance[i] = na(f - V2::new(0.0, body.mass() * g));
        }
        if let EffectorRotation::Servo { rate_per_s } = e.rotation {
            for (i, &link) in self.pad_links.iter().enumerate() {
                let target =
                    self.world.bodies[self.links[link]].rotation().angle() + self.effector_offsets_rad[i];
                let body = &mut self.world.bodies[self.effectors[i]];
                let err = (target - body.rotation().angle() + std::f64::consts::PI)
                    .rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                body.set_angvel(rate_per_s * err, true);
            }
        }
        for &h in &self.links {
            let b = &mut self.world.bodies[h];
            b.reset_forces(true);
            b.reset_torques(true);
        }
        let tau = self.loads.knee_torque_nm;
        if self.links.len() >= 2 {
            self.world.bodies[self.links[1]].add_torque(tau, true);
            self.world.bodies[self.links[0]].add_torque(-tau, true);
        }
        self.apply_passive_moments();
        if let Some((link, d, f)) = self.loads.push {
            let b = &mut self.world.bodies[self.links[link]];
            let point = b.position().transform_point(V2::new(d, 0.0));
            b.add_force_at_point(V2::new(f[0], f[1]), point, true);
        }
        self.world.step();
        self.t_s += self.cfg.dt_s;
        // The window holds at most `force_smoothing_steps` readings; once it
        // is full the oldest one's buffers hold this step's (no allocation
        // per physics step).
        let (mut raw, mut moments) = if self.force_hist.len() >= self.cfg.force_smoothing_steps {
            self.force_hist.pop_front().unwrap_or_default()
        } else {
            (Vec::with_capacity(self.effectors.len()), Vec::with_capacity(self.effectors.len()))
        };
        raw.clear();
        moments.clear();
        for i in 0..self.effectors.len() {
            let (f, m) = self.contact_force_on_leg(i);
            raw.push(f);
            moments.push(m);
        }
        if !(raw.iter().all(|f| f.iter().all(|c| c.is_finite())) && moments.iter().all(|m| m.is_finite())) {
            return Err(SimError::Simulation(format!("non-finite contact force at t = {:.3} s", self.t_s)));
        }
        self.force_hist.push_back((raw, moments));
        Ok(())
    }

    /// The limb's passive joint moments (`RagdollConfig::passive`, or the
    /// limb's `passive`) as body torques: with `h` the model's `h(q)` at
    /// the link angles relative to the trunk, joint `j` carries the moment
    /// `M_j = -(h_j + ... + h_{m-1})`, on link `j` as `+M_j` and on its
    /// parent (the trunk for joint 0) as `-M_j`, so that link `j` feels
    /// `M_j - M_{j+1} = -h_j` (`limb_model::PassiveModel`; the leg's hip
    /// `M_H = -(h_t + h_s)` and knee flexion moment `-M_1 = h_s`).
    fn apply_passive_moments(&mut self) {
        let (passive, scale) = match &self.cfg.limb {
            Some(limb) => (limb.passive, limb.passive_scale),
            None => (self.cfg.ragdoll.passive, self.cfg.ragdoll.passive_scale),
        };
        if passive == limb_model::PassiveModel::None {
            return;
        }
        let angle = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        let trunk = angle(self.trunk);
        let q =
            limb_model::Vector::from_iterator(self.links.len(), self.links.iter().map(|&l| angle(l) - trunk));
        let h = passive.torque(&q) * scale;
        // Sums from the distal end: s_j = h_j + s_{j+1}, M_j = -s_j.
        let m = self.links.len();
        let mut sums = vec![0.0; m];
        for j in (0..m).rev() {
            sums[j] = if j + 1 < m { h[j] + sums[j + 1] } else { h[j] };
        }
        let bodies = &mut self.world.bodies;
        for j in 0..m {
            // M_j - M_{j+1} = -s_j + s_{j+1}.
            let torque = if j + 1 < m { -sums[j] + sums[j + 1] } else { -sums[j] };
            bodies[self.links[j]].add_torque(torque, true);
        }
        let t = &mut bodies[self.trunk];
        t.reset_torques(true);
        t.add_torque(sums[0], true);
    }

    /// Each effector's compressive normal force on the limb at the last
    /// physics step (the contact solver's, unsmoothed), in the frame of the
    /// link it holds, into `out`.
    pub(crate) fn observe_last_step(&self, out: &mut crate::interface::Interval) {
        let Some((raw, _)) = self.force_hist.back() else { return };
        for (i, (&link, f)) in self.pad_links.iter().zip(raw).enumerate() {
            let a = self.world.bodies[self.links[link]].rotation().angle();
            out.observe(i, -Vector2::new(a.sin(), -a.cos()).dot(f));
        }
    }

    /// Advance `n` physics steps.
    pub fn step_n(&mut self, n: usize) -> Result<(), SimError> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// The force effector `i` applies to the leg at the last step, from the
    /// contact solver's impulses: for each solver contact point, the normal
    /// impulse along the manifold normal plus the friction impulse along its
    /// tangent `[-n_y, n_x]` (Rapier's 2-D basis), divided by `dt`. The
    /// impulses act on collider 1 of the pair, along `-normal`. With it, the
    /// moment of those forces about the face's centre, N m.
    fn contact_force_on_leg(&self, i: usize) -> (Vector2<f64>, f64) {
        let eff = self.effector_colliders[i];
        let face = self.face_center(i);
        let (mut total, mut moment) = (V2::ZERO, 0.0);
        for &leg in &self.limb_colliders {
            let Some(pair) = self.world.narrow_phase.contact_pair(eff, leg) else { continue };
            // Sign: +1 if the leg is collider 1 of the pair.
            let sign = if pair.collider1 == leg { 1.0 } else { -1.0 };
            let pos1 = self.world.colliders[pair.collider1].position();
            for m in pair.solver_manifolds() {
                let n = m.data.normal;
                let t = V2::new(-n.y, n.x);
                for p in &m.points {
                    let f = (n * p.data.impulse + t * p.data.tangent_impulse[0]) * (-sign);
                    total += f;
                    moment += (pos1.transform_point(p.local_p1) - face).perp_dot(f);
                }
            }
        }
        (na(total / self.cfg.dt_s), moment / self.cfg.dt_s)
    }

    /// Relative joint angles, rad (see [`Sensed::joint_angles_rad`]).
    fn joint_angles(&self) -> Vec<f64> {
        let a = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        let wrap =
            |x: f64| (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        let mut out = Vec::with_capacity(self.links.len() + 1);
        let mut parent = self.trunk;
        for &l in &self.links {
            out.push(wrap(a(l) - a(parent)));
            parent = l;
        }
        if let Some((d, rest)) = self.distal {
            out.push(wrap(a(d) - a(parent) - rest));
        }
        out
    }

    /// Everything the controller and the logs need, at the current time.
    pub fn sense(&self) -> Sensed {
        let body = |h: RigidBodyHandle| &self.world.bodies[h];
        let q = self.links.iter().map(|&l| body(l).rotation().angle()).collect();
        let n = self.effectors.len();
        let count = self.force_hist.len().max(1) as f64;
        let (mut avg, mut moment) = (vec![Vector2::zeros(); n], vec![0.0; n]);
        for (f, m) in &self.force_hist {
            for i in 0..n {
                avg[i] += f[i] / count;
                moment[i] += m[i] / count;
            }
        }
        let pose = |i: usize| {
            let b = body(self.effectors[i]);
            let t = b.translation();
            [t.x, t.y, b.rotation().angle()]
        };
        let anchor_error = self
            .anchors
            .iter()
            .map(|a| {
                let p1 = body(a.body1).position().transform_point(a.local1);
                let p2 = body(a.body2).position().transform_point(a.local2);
                (p1 - p2).length()
            })
            .fold(0.0, f64::max);
        Sensed {
            t_s: self.t_s,
            q,
            contact_m: (0..n).map(|i| na(self.face_center(i))).collect(),
            pressure_center_m: (0..n).map(|i| self.pressure_center(i, avg[i], moment[i])).collect(),
            force_n: avg,
            impedance_n: self.impedance.clone(),
            effector_pose: (0..n).map(pose).collect(),
            x_eq: self.equilibrium(),
            trunk_displacement_m: (body(self.trunk).translation() - self.trunk_start).length(),
            joint_anchor_error_m: anchor_error,
            joint_angles_rad: self.joint_angles(),
        }
    }

    /// Mass (kg) and world centre of mass (m) of each segment of the limb:
    /// its links from the base out, then the distal segment (the leg's
    /// thigh, shank and foot).
    pub fn segments(&self) -> Vec<(f64, Vector2<f64>)> {
        self.links
            .iter()
            .chain(self.distal.as_ref().map(|(d, _)| d))
            .map(|&h| {
                let b = &self.world.bodies[h];
                (b.mass(), na(b.center_of_mass()))
            })
            .collect()
    }

    /// The limb's true gravity moments at the current pose, `[along, across]`
    /// per link, N m, in the form the planar model and
    /// `limb_mpc::GravityEstimator` use: the gravity torque on link `j` in
    /// absolute angles is `G_j cos q_j + G'_j sin q_j`. Computed from the
    /// bodies' masses and centres of mass as Rapier holds them: for link `j`
    /// its own segment and everything beyond it at its distal joint, for the
    /// last link the distal segment where it hangs now (the leg's foot
    /// against its ankle limit loads the shank with its offset too, which the
    /// model's lumped foot leaves out).
    pub fn gravity_moments_nm(&self) -> Vec<[f64; 2]> {
        let g = self.cfg.gravity_mps2;
        let segs = self.segments();
        let joints = self.joint_positions();
        let m = self.links.len();
        let angle = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        // Along and across link j's axis, for a mass at `c` measured from
        // the joint `o`: G += g m (c - o).u, G' -= g m (c - o).n.
        let moment = |q: f64, o: Vector2<f64>, parts: &[(f64, Vector2<f64>)]| {
            let (u, n) = (Vector2::new(q.cos(), q.sin()), Vector2::new(-q.sin(), q.cos()));
            parts
                .iter()
                .fold([0.0, 0.0], |[a, b], (m, c)| [a + g * m * (c - o).dot(&u), b - g * m * (c - o).dot(&n)])
        };
        (0..m)
            .map(|j| {
                let parts: Vec<(f64, Vector2<f64>)> = if j + 1 < m {
                    let beyond = segs[j + 1..].iter().skip(1).fold(segs[j + 1].0, |acc, s| acc + s.0);
                    vec![segs[j], (beyond, joints[j + 1])]
                } else {
                    segs[j..].to_vec()
                };
                moment(angle(self.links[j]), joints[j], &parts)
            })
            .collect()
    }

    /// World position of each link's proximal joint (the leg's hip and
    /// knee), m.
    pub fn joint_positions(&self) -> Vec<Vector2<f64>> {
        self.links.iter().map(|&l| na(self.world.bodies[l].translation())).collect()
    }

    /// Total mass of the limb (its links and the distal segment), kg.
    pub fn limb_mass_kg(&self) -> f64 {
        self.segments().iter().map(|s| s.0).sum()
    }

    /// World-frame outline of the limb's segments and of the effectors, for
    /// drawing.
    pub fn outlines(&self) -> Vec<Vec<Vector2<f64>>> {
        let mut out = Vec::new();
        for &c in self.limb_colliders.iter().chain(self.effector_colliders.iter()) {
            let col = &self.world.colliders[c];
            let pos = col.position();
            let pts: Vec<Vector2<f64>> = if let Some(poly) = col.shape().as_convex_polygon() {
                poly.points().iter().map(|p| na(pos.transform_point(*p))).collect()
            } else if let Some(cub) = col.shape().as_cuboid() {
                let h = cub.half_extents;
                [V2::new(-h.x, -h.y), V2::new(h.x, -h.y), V2::new(h.x, h.y), V2::new(-h.x, h.y)]
                    .iter()
                    .map(|p| na(pos.transform_point(*p)))
                    .collect()
            } else {
                Vec::new()
            };
            out.push(pts);
        }
        out
    }
}

impl From<&Sensed> for limb_mpc::MpcState {
    /// The controller's view of the sensed state: the stacked vectors of
    /// Eq. 1 (`limb_model::points::stack`).
    fn from(s: &Sensed) -> Self {
        use limb_model::points::stack;
        limb_mpc::MpcState {
            q: limb_model::Vector::from_column_slice(&s.q),
            x: stack(&s.contact_m),
            f: stack(&s.force_n),
            x_eq: stack(&s.x_eq),
        }
    }
}

/// Points as the flat row `[x0, y0, x1, y1, ...]` of a record or an
/// observation.
pub fn flat(points: &[Vector2<f64>]) -> Vec<f64> {
    points.iter().flat_map(|p| [p.x, p.y]).collect()
}
