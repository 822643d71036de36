//! [`SimWorld`]: the Rapier world, the 1 kHz impedance law and sensing.

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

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

/// What the controller can measure, converted to nalgebra.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensed {
    /// Simulated time, s.
    pub t_s: f64,
    /// Absolute thigh and shank angles from the horizontal, rad.
    pub q: [f64; 2],
    /// Contact positions: the centres of the effectors' contact faces, m.
    pub contact_m: [Vector2<f64>; 2],
    /// Where each effector's force acts on the leg: its centre of pressure
    /// on the face (what a force-torque sensor at the pad gives), averaged
    /// like `force_n`, m. A pad turning about an axis behind its face moves
    /// it off the centre by about `(T/N) h/2` for a tangential force `T`.
    pub pressure_center_m: [Vector2<f64>; 2],
    /// Contact forces of the effectors on the leg, read from the contact
    /// solver and averaged over `force_smoothing_steps` steps, N.
    pub force_n: [Vector2<f64>; 2],
    /// The impedance-law force on each effector at the last step, N.
    pub impedance_n: [Vector2<f64>; 2],
    /// Effector poses `[x, y, angle]`, m and rad.
    pub effector_pose: [[f64; 3]; 2],
    /// Current equilibrium positions, m.
    pub x_eq: [Vector2<f64>; 2],
    /// Trunk displacement from its start, m.
    pub trunk_displacement_m: f64,
    /// Largest joint-anchor separation of hip, knee and ankle, m.
    pub joint_anchor_error_m: f64,
    /// Relative joint angles `[hip, knee, ankle]`, rad (hip: thigh relative
    /// to trunk; knee: `q_s - q_t`; ankle: foot relative to shank).
    pub joint_angles_rad: [f64; 3],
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

/// The physics world: platform, trunk, ragdoll leg, two effectors.
pub struct SimWorld {
    cfg: WorldConfig,
    world: PhysicsWorld,
    trunk: RigidBodyHandle,
    thigh: RigidBodyHandle,
    shank: RigidBodyHandle,
    foot: RigidBodyHandle,
    leg_colliders: [ColliderHandle; 3],
    effectors: [RigidBodyHandle; 2],
    /// Each effector's angle less its link's when its face lies on the
    /// link's underside (the taper of the link at the contact), rad.
    effector_offsets_rad: [f64; 2],
    effector_colliders: [ColliderHandle; 2],
    anchors: [JointAnchor; 3],
    trunk_start: V2,
    x_eq: [V2; 2],
    t_s: f64,
    force_hist: std::collections::VecDeque<([Vector2<f64>; 2], [f64; 2])>,
    impedance: [Vector2<f64>; 2],
    loads: LegLoads,
    blocks: Vec<ColliderHandle>,
}

/// External loads on the leg (fault injection): applied at every physics
/// step until changed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegLoads {
    /// A force (world frame, N) on link 0 (thigh) or 1 (shank), at a
    /// distance along it from its proximal joint, m: `(link, distance, force)`.
    pub push: Option<(usize, f64, [f64; 2])>,
    /// A moment at the knee, N m: `+` on the shank, `-` on the thigh.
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
    /// Build the world with the leg at absolute angles `q0` (rad) and the
    /// effectors under the leg at `contact_distances_m` along the thigh and
    /// shank, their equilibrium positions at their contact faces (no force).
    ///
    /// # Examples
    ///
    /// The default ragdoll left on its effectors for a tenth of a second:
    /// it sinks into their springs but stays where it was built.
    ///
    /// ```
    /// use limb_sim::{SimWorld, WorldConfig};
    ///
    /// let mut world = SimWorld::new(&WorldConfig::default(), [0.2, -0.1], [0.2, 0.198])?;
    /// world.step_n(100)?;
    /// let s = world.sense();
    /// assert!((s.q[0] - 0.2).abs() < 0.05 && (s.q[1] + 0.1).abs() < 0.05, "{:?}", s.q);
    /// assert!(world.leg_mass_kg() > 15.0);
    /// # Ok::<(), limb_sim::SimError>(())
    /// ```
    pub fn new(cfg: &WorldConfig, q0: [f64; 2], contact_distances_m: [f64; 2]) -> Result<Self, SimError> {
        cfg.validate()?;
        if !q0.iter().all(|v| v.is_finite()) {
            return Err(config_err("q0", "must be finite"));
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

        // Platform: under the trunk (its top the hip height below the hip,
        // -0.1 m for the default ragdoll) and under the leg.
        let hip_height = r.hip_height_m();
        let trunk_half = V2::new(0.3, hip_height);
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
        // Trunk: a free body resting on the platform, the hip at its distal end.
        let trunk_pos = V2::new(-trunk_half.x - 0.02, 0.0);
        let trunk = world.insert_body(RigidBodyBuilder::dynamic().translation(trunk_pos).can_sleep(false));
        world.insert_collider(
            ColliderBuilder::cuboid(trunk_half.x, trunk_half.y)
                .mass(r.trunk_mass_kg)
                .collision_groups(trunk_groups)
                .friction(0.8),
            Some(trunk),
        );

        let thigh_u = Underside { length_m: r.thigh_length_m, radius_m: r.thigh_radius_m };
        let shank_u = Underside { length_m: r.shank_length_m, radius_m: r.shank_radius_m };
        let link_shape = |u: &Underside| {
            let [r0, r1] = u.radius_m;
            polygon(&[V2::new(0.0, -r0), V2::new(u.length_m, -r1), V2::new(u.length_m, r1), V2::new(0.0, r0)])
        };
        let (qt, qs) = (q0[0], q0[1]);
        let knee = V2::new(r.thigh_length_m * qt.cos(), r.thigh_length_m * qt.sin());
        let ankle = knee + V2::new(r.shank_length_m * qs.cos(), r.shank_length_m * qs.sin());
        let link_body = |pos: V2, angle: f64, mass: f64, com: V2, len: f64| {
            // Rod inertia about the centre of mass.
            let inertia = mass * len * len / 12.0;
            RigidBodyBuilder::dynamic()
                .translation(pos)
                .rotation(angle)
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(com, mass, inertia))
        };
        let thigh = world.insert_body(link_body(
            V2::ZERO,
            qt,
            r.thigh_mass_kg,
            V2::new(r.thigh_com_fraction * r.thigh_length_m, r.com_across_m[0]),
            r.thigh_length_m,
        ));
        let shank = world.insert_body(link_body(
            knee,
            qs,
            r.shank_mass_kg,
            V2::new(r.shank_com_fraction * r.shank_length_m, r.com_across_m[1]),
            r.shank_length_m,
        ));
        // Foot: toes up (supine), its frame turned a quarter turn from the shank's.
        let foot = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(ankle)
                .rotation(qs + std::f64::consts::FRAC_PI_2)
                .can_sleep(false)
                .additional_mass_properties(MassProperties::new(
                    V2::new(r.foot_com_m[0], r.foot_com_m[1]),
                    r.foot_mass_kg,
                    0.006,
                )),
        );
        let c_thigh = world.insert_collider(
            link_shape(&thigh_u)?.density(0.0).collision_groups(leg).friction(e.friction),
            Some(thigh),
        );
        let c_shank = world.insert_collider(
            link_shape(&shank_u)?.density(0.0).collision_groups(leg).friction(e.friction),
            Some(shank),
        );
        let c_foot = world.insert_collider(
            polygon(&[V2::new(-0.03, -0.04), V2::new(0.2, -0.03), V2::new(0.2, 0.03), V2::new(-0.03, 0.05)])?
                .density(0.0)
                .collision_groups(leg)
                .friction(e.friction),
            Some(foot),
        );

        let damping = r.joint_damping_nms_per_rad;
        let revolute = |a1: V2, lim: [f64; 2]| {
            RevoluteJointBuilder::new()
                .local_anchor1(a1)
                .local_anchor2(V2::ZERO)
                .limits(lim)
                .contacts_enabled(false)
                .motor_model(MotorModel::ForceBased)
                .motor_velocity(0.0, damping)
        };
        let hip_a = V2::new(trunk_half.x + 0.02, 0.0);
        let knee_a = V2::new(r.thigh_length_m, 0.0);
        let ankle_a = V2::new(r.shank_length_m, 0.0);
        let hip_lim = r.hip_limits_rad;
        let knee_lim = r.knee_limits_rad;
        // The ankle's relative angle is measured from the foot's quarter turn.
        let ankle_lim = [
            r.ankle_limits_rad[0] + std::f64::consts::FRAC_PI_2,
            r.ankle_limits_rad[1] + std::f64::consts::FRAC_PI_2,
        ];
        let joints = [
            (trunk, thigh, revolute(hip_a, hip_lim)),
            (thigh, shank, revolute(knee_a, knee_lim)),
            (shank, foot, revolute(ankle_a, ankle_lim)),
        ];
        let mut last_mb = None;
        for (b1, b2, j) in joints {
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
            let rel = [qt, qs - qt, std::f64::consts::FRAC_PI_2];
            for (k, body) in [thigh, shank, foot].iter().enumerate() {
                let id = mb
                    .links()
                    .find(|l| l.rigid_body_handle() == *body)
                    .map(|l| l.assembly_id())
                    .ok_or_else(|| SimError::Simulation("multibody link not found".into()))?;
                disp[id] = rel[k];
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(bodies, true);
            mb.update_rigid_bodies(bodies, false);
        }
        let anchors = [
            JointAnchor { body1: trunk, body2: thigh, local1: hip_a, local2: V2::ZERO },
            JointAnchor { body1: thigh, body2: shank, local1: knee_a, local2: V2::ZERO },
            JointAnchor { body1: shank, body2: foot, local1: ankle_a, local2: V2::ZERO },
        ];

        // Effectors: under each link at the contact distance, flush with the
        // underside, their contact face on top (local +y).
        let mut effectors = Vec::new();
        let mut effector_offsets_rad = [0.0; 2];
        let mut effector_colliders = Vec::new();
        let mut x_eq = [V2::ZERO; 2];
        for (i, (u, origin, angle)) in [(thigh_u, V2::ZERO, qt), (shank_u, knee, qs)].into_iter().enumerate()
        {
            let (p_local, taper) = u.at(contact_distances_m[i]);
            let rot = Rotation::new(angle);
            let face = origin + rot * p_local;
            let eff_angle = angle + taper;
            let down = Rotation::new(eff_angle) * V2::new(0.0, -0.5 * e.height_m);
            // The rotational damper tau = -d theta_dot (Eq. 24, sign corrected)
            // is applied as Rapier's implicit angular damping, c = d / I: an
            // explicit torque is unstable at 1 kHz (d dt / I = 7.2 > 2 for the
            // 1 kg box, I = m (w^2 + h^2) / 12 = 2.8e-3 kg m^2).
            let inertia = e.mass_kg * (e.face_width_m.powi(2) + e.height_m.powi(2)) / 12.0;
            let damping = match e.rotation {
                EffectorRotation::Passive => e.rotational_damping_nms_per_rad / inertia,
                EffectorRotation::Servo { .. } => 0.0,
            };
            effector_offsets_rad[i] = taper;
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .translation(face + down)
                    .rotation(eff_angle)
                    .angular_damping(damping)
                    .can_sleep(false),
            );
            let col = world.insert_collider(
                ColliderBuilder::cuboid(0.5 * e.face_width_m, 0.5 * e.height_m)
                    .mass(e.mass_kg)
                    .friction(e.friction)
                    .collision_groups(eff),
                Some(body),
            );
            effectors.push(body);
            effector_colliders.push(col);
            x_eq[i] = face;
        }
        let trunk_start = trunk_pos;
        Ok(Self {
            cfg: cfg.clone(),
            world,
            trunk,
            thigh,
            shank,
            foot,
            leg_colliders: [c_thigh, c_shank, c_foot],
            effectors: [effectors[0], effectors[1]],
            effector_offsets_rad,
            effector_colliders: [effector_colliders[0], effector_colliders[1]],
            anchors,
            trunk_start,
            x_eq,
            t_s: 0.0,
            force_hist: std::collections::VecDeque::new(),
            impedance: [Vector2::zeros(); 2],
            loads: LegLoads::default(),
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

    /// Set the effectors' equilibrium positions (of their contact faces) from
    /// their stacked vector `[x0, y0, x1, y1]` (the controller's `x_eq`), m.
    pub fn set_equilibrium_stacked(&mut self, x_eq: &limb_model::Vector) -> Result<(), SimError> {
        self.set_equilibrium(limb_model::points::unstack_array("x_eq", x_eq)?)
    }

    /// Set the effectors' equilibrium positions (of their contact faces), m.
    pub fn set_equilibrium(&mut self, x_eq: [Vector2<f64>; 2]) -> Result<(), SimError> {
        if !x_eq.iter().all(|v| v.iter().all(|c| c.is_finite())) {
            return Err(SimError::Simulation("x_eq contains NaN or an infinity".into()));
        }
        self.x_eq = [gl(x_eq[0]), gl(x_eq[1])];
        Ok(())
    }

    /// The current equilibrium positions, m.
    pub fn equilibrium(&self) -> [Vector2<f64>; 2] {
        [na(self.x_eq[0]), na(self.x_eq[1])]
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
            for &leg in &self.leg_colliders {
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

    /// Set the external loads on the leg (see [`LegLoads`]).
    pub fn set_leg_loads(&mut self, loads: LegLoads) -> Result<(), SimError> {
        let finite = loads.knee_torque_nm.is_finite()
            && loads.push.is_none_or(|(l, d, f)| l <= 1 && d.is_finite() && f.iter().all(|v| v.is_finite()));
        if !finite {
            return Err(config_err("loads", format!("needs link 0 or 1 and finite values, got {loads:?}")));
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
        let half = 0.5 * self.cfg.effector.face_width_m;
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
    /// sign corrected, method-notes item 4; the rotational damper of Eq. 24
    /// is the body's implicit angular damping), then Rapier, then the
    /// contact-force reading.
    pub fn step(&mut self) -> Result<(), SimError> {
        let e = &self.cfg.effector;
        let g = self.cfg.gravity_mps2;
        for i in 0..2 {
            let x = self.face_center(i);
            let body = &mut self.world.bodies[self.effectors[i]];
            let v = body.linvel();
            // f = K (x_eq - x) - D x_dot + G_hat, G_hat = m g upward.
            let f = (self.x_eq[i] - x) * e.stiffness_n_per_m - v * e.damping_ns_per_m
                + V2::new(0.0, body.mass() * g);
            body.reset_forces(true);
            body.add_force(f, true);
            self.impedance[i] = na(f - V2::new(0.0, body.mass() * g));
        }
        let links = [self.thigh, self.shank];
        if let EffectorRotation::Servo { rate_per_s } = e.rotation {
            for (i, link) in links.iter().enumerate() {
                let target = self.world.bodies[*link].rotation().angle() + self.effector_offsets_rad[i];
                let body = &mut self.world.bodies[self.effectors[i]];
                let err = (target - body.rotation().angle() + std::f64::consts::PI)
                    .rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                body.set_angvel(rate_per_s * err, true);
            }
        }
        for h in links {
            let b = &mut self.world.bodies[h];
            b.reset_forces(true);
            b.reset_torques(true);
        }
        let tau = self.loads.knee_torque_nm;
        self.world.bodies[self.shank].add_torque(tau, true);
        self.world.bodies[self.thigh].add_torque(-tau, true);
        self.apply_passive_moments();
        if let Some((link, d, f)) = self.loads.push {
            let b = &mut self.world.bodies[links[link]];
            let point = b.position().transform_point(V2::new(d, 0.0));
            b.add_force_at_point(V2::new(f[0], f[1]), point, true);
        }
        self.world.step();
        self.t_s += self.cfg.dt_s;
        let (r0, r1) = (self.contact_force_on_leg(0), self.contact_force_on_leg(1));
        let raw = [r0.0, r1.0];
        if !(raw.iter().all(|f| f.iter().all(|c| c.is_finite())) && r0.1.is_finite() && r1.1.is_finite()) {
            return Err(SimError::Simulation(format!("non-finite contact force at t = {:.3} s", self.t_s)));
        }
        self.force_hist.push_back((raw, [r0.1, r1.1]));
        while self.force_hist.len() > self.cfg.force_smoothing_steps {
            self.force_hist.pop_front();
        }
        Ok(())
    }

    /// The ragdoll's passive hip and knee moments (`RagdollConfig::passive`)
    /// as body torques: with `h` the model's `h(q)` at the link angles
    /// relative to the trunk, the knee flexion moment `M_K = h_s` acts on
    /// the shank as `-M_K` and on the thigh as `+M_K`, the hip's
    /// `M_H = -(h_t + h_s)` on the thigh as `+M_H` and on the trunk as
    /// `-M_H` (`limb_model::PassiveModel`: `tau_t = M_H + M_K = -h_t`,
    /// `tau_s = -M_K = -h_s`).
    fn apply_passive_moments(&mut self) {
        let r = &self.cfg.ragdoll;
        if r.passive == limb_model::PassiveModel::None {
            return;
        }
        let angle = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        let trunk = angle(self.trunk);
        let q = limb_model::Vector::from_vec(vec![angle(self.thigh) - trunk, angle(self.shank) - trunk]);
        let h = r.passive.torque(&q) * r.passive_scale;
        let (m_k, m_h) = (h[1], -(h[0] + h[1]));
        let bodies = &mut self.world.bodies;
        bodies[self.thigh].add_torque(m_h + m_k, true);
        bodies[self.shank].add_torque(-m_k, true);
        let t = &mut bodies[self.trunk];
        t.reset_torques(true);
        t.add_torque(-m_h, true);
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
        for &leg in &self.leg_colliders {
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

    /// Relative joint angles `[hip, knee, ankle]`, rad.
    fn joint_angles(&self) -> [f64; 3] {
        let a = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        let wrap =
            |x: f64| (x + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        [
            wrap(a(self.thigh) - a(self.trunk)),
            wrap(a(self.shank) - a(self.thigh)),
            wrap(a(self.foot) - a(self.shank) - std::f64::consts::FRAC_PI_2),
        ]
    }

    /// Everything the controller and the logs need, at the current time.
    pub fn sense(&self) -> Sensed {
        let body = |h: RigidBodyHandle| &self.world.bodies[h];
        let q = [body(self.thigh).rotation().angle(), body(self.shank).rotation().angle()];
        let n = self.force_hist.len().max(1) as f64;
        let (mut avg, mut moment) = ([Vector2::zeros(); 2], [0.0; 2]);
        for (f, m) in &self.force_hist {
            for i in 0..2 {
                avg[i] += f[i] / n;
                moment[i] += m[i] / n;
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
            contact_m: [na(self.face_center(0)), na(self.face_center(1))],
            pressure_center_m: [0, 1].map(|i| self.pressure_center(i, avg[i], moment[i])),
            force_n: avg,
            impedance_n: self.impedance,
            effector_pose: [pose(0), pose(1)],
            x_eq: self.equilibrium(),
            trunk_displacement_m: (body(self.trunk).translation() - self.trunk_start).length(),
            joint_anchor_error_m: anchor_error,
            joint_angles_rad: self.joint_angles(),
        }
    }

    /// Mass (kg) and world centre of mass (m) of the thigh, shank and foot.
    pub fn leg_segments(&self) -> [(f64, Vector2<f64>); 3] {
        [self.thigh, self.shank, self.foot].map(|h| {
            let b = &self.world.bodies[h];
            (b.mass(), na(b.center_of_mass()))
        })
    }

    /// The leg's true gravity moments at the current pose, `[along, across]`
    /// per link (thigh, shank), N m, in the form the planar model and
    /// `limb_mpc::GravityEstimator` use: the gravity torque on link `j` in
    /// absolute angles is `G_j cos q_j + G'_j sin q_j`. Computed from the
    /// bodies' masses and centres of mass as Rapier holds them, the foot
    /// where it hangs now (against its ankle limit it loads the shank with
    /// its offset too, which the model's lumped foot leaves out).
    pub fn gravity_moments_nm(&self) -> [[f64; 2]; 2] {
        let g = self.cfg.gravity_mps2;
        let [thigh, shank, foot] = self.leg_segments();
        let [hip, knee] = self.hip_and_knee();
        let angle = |h: RigidBodyHandle| self.world.bodies[h].rotation().angle();
        // Along and across link j's axis, for a mass at `c` measured from
        // the joint `o`: G += g m (c - o).u, G' -= g m (c - o).n.
        let moment = |q: f64, o: Vector2<f64>, parts: &[(f64, Vector2<f64>)]| {
            let (u, n) = (Vector2::new(q.cos(), q.sin()), Vector2::new(-q.sin(), q.cos()));
            parts
                .iter()
                .fold([0.0, 0.0], |[a, b], (m, c)| [a + g * m * (c - o).dot(&u), b - g * m * (c - o).dot(&n)])
        };
        let distal = shank.0 + foot.0;
        [
            moment(angle(self.thigh), hip, &[thigh, (distal, knee)]),
            moment(angle(self.shank), knee, &[shank, foot]),
        ]
    }

    /// World position of the hip and the knee (the joints' anchors on the
    /// thigh and shank), m.
    pub fn hip_and_knee(&self) -> [Vector2<f64>; 2] {
        [na(self.world.bodies[self.thigh].translation()), na(self.world.bodies[self.shank].translation())]
    }

    /// Total mass of the leg (thigh, shank, foot), kg.
    pub fn leg_mass_kg(&self) -> f64 {
        [self.thigh, self.shank, self.foot].iter().map(|&h| self.world.bodies[h].mass()).sum()
    }

    /// World-frame outline of the thigh, shank and foot and of the two
    /// effectors, for drawing.
    pub fn outlines(&self) -> Vec<Vec<Vector2<f64>>> {
        let mut out = Vec::new();
        for &c in self.leg_colliders.iter().chain(self.effector_colliders.iter()) {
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

/// Two points as the fixed row `[x0, y0, x1, y1]` of a record or an
/// observation.
pub fn flat(points: &[Vector2<f64>; 2]) -> [f64; 4] {
    [points[0].x, points[0].y, points[1].x, points[1].y]
}
