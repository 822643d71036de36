//! [`SimWorld`]: the Rapier world of a [`WorldConfig`]: its state (the
//! limb's bodies, one `Effector` struct per effector) and, in its own
//! files, how it is built (`build`), what it is told (`inputs`: equilibrium
//! positions, loads, obstacles), how it is stepped at 1 kHz (`step`) and
//! sensed (`sense`).

use nalgebra::Vector2;
use rapier2d_f64::prelude::*;

use crate::chain::Chain;
use crate::config::WorldConfig;
use crate::error::{SimError, config_err};

mod build;
mod inputs;
mod sense;
mod step;

use build::{insert_effectors, insert_joints, insert_limb, insert_platforms};
pub use sense::flat;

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
    trunk_start: V2,
    limb: Limb,
    /// Every joint from the base out (the distal segment's last).
    anchors: Vec<JointAnchor>,
    effectors: Vec<Effector>,
    t_s: f64,
    /// The last `force_smoothing_steps` physics steps' contact forces on
    /// the limb and their moments about the faces' centres, per effector.
    force_hist: std::collections::VecDeque<(Vec<Vector2<f64>>, Vec<f64>)>,
    loads: LimbLoads,
    blocks: Vec<ColliderHandle>,
}

/// The limb's bodies as the world built them.
struct Limb {
    /// The chain's links, from the base out.
    links: Vec<RigidBodyHandle>,
    link_lengths_m: Vec<f64>,
    /// The segment hanging from the last link (the foot), and its rest angle.
    distal: Option<(RigidBodyHandle, f64)>,
    /// Every collider of the limb (the links', then the distal segment's).
    colliders: Vec<ColliderHandle>,
    /// The joints' passive moments and the factor on them.
    passive: (limb_model::PassiveModel, f64),
}

/// One effector as the world runs it.
struct Effector {
    /// The link it holds.
    link: usize,
    /// Its face width and impedance law.
    law: PadLaw,
    body: RigidBodyHandle,
    collider: ColliderHandle,
    /// Its angle less its link's when its face lies on the link's
    /// underside (the taper of the link at the contact), rad.
    offset_rad: f64,
    /// The equilibrium position of its face, m.
    x_eq: V2,
    /// Its impedance force at the last step (without the gravity
    /// compensation), N.
    impedance_n: Vector2<f64>,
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
        f.debug_struct("SimWorld").field("t_s", &self.t_s).field("x_eq", &self.equilibrium()).finish()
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
        let chain = Chain::of(&cfg.ragdoll, cfg.limb.as_ref());
        if q0.len() != chain.num_links() || !q0.iter().all(|v| v.is_finite()) {
            return Err(config_err(
                "q0",
                format!("needs one finite angle per link ({}), got {q0:?}", chain.num_links()),
            ));
        }
        cfg.check_contact_distances(contact_distances_m)?;
        let mut world = PhysicsWorld::new();
        world.gravity = V2::new(0.0, -cfg.gravity_mps2);
        world.integration_parameters.dt = cfg.dt_s;
        world.integration_parameters.num_solver_iterations = cfg.solver_iterations;
        world.integration_parameters.contact_recycling = cfg.contact_recycling;
        // The order of insertion is the solver's order: platforms, trunk,
        // links, the distal segment, their colliders, joints, effectors.
        insert_platforms(&mut world, cfg);
        let trunk_half = V2::new(0.3, chain.base_height_m);
        // Trunk: a free body resting on the platform, the base joint at its
        // distal end.
        let trunk_pos = V2::new(-trunk_half.x - 0.02, 0.0);
        let trunk = world.insert_body(RigidBodyBuilder::dynamic().translation(trunk_pos).can_sleep(false));
        world.insert_collider(
            ColliderBuilder::cuboid(trunk_half.x, trunk_half.y)
                .mass(cfg.ragdoll.trunk_mass_kg)
                .collision_groups(InteractionGroups::new(G_TRUNK, G_ENV, InteractionTestMode::And))
                .friction(0.8),
            Some(trunk),
        );
        // The links' proximal joints by forward kinematics, the distal end last.
        let mut joints_at = vec![V2::ZERO];
        for (l, &q) in chain.links.iter().zip(q0) {
            let last = joints_at[joints_at.len() - 1];
            joints_at.push(last + V2::new(l.length_m * q.cos(), l.length_m * q.sin()));
        }
        let limb = insert_limb(&mut world, cfg, &chain, q0, &joints_at)?;
        let base_anchor = V2::new(trunk_half.x + 0.02, 0.0);
        let anchors = insert_joints(&mut world, cfg, &chain, (trunk, base_anchor), &limb, q0)?;
        let effectors = insert_effectors(&mut world, cfg, &chain, q0, &joints_at, contact_distances_m);
        Ok(Self {
            cfg: cfg.clone(),
            world,
            trunk,
            trunk_start: trunk_pos,
            limb,
            anchors,
            effectors,
            t_s: 0.0,
            force_hist: std::collections::VecDeque::new(),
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
        self.limb.links.len()
    }

    /// Number of effectors `n`.
    pub fn num_effectors(&self) -> usize {
        self.effectors.len()
    }

    /// The link each effector holds.
    pub fn pad_links(&self) -> Vec<usize> {
        self.effectors.iter().map(|e| e.link).collect()
    }

    /// Each link's length, proximal to distal joint, m.
    pub fn link_lengths_m(&self) -> &[f64] {
        &self.limb.link_lengths_m
    }

    /// How many of [`SimWorld::outlines`] are the limb's (the rest are the
    /// effectors').
    pub fn limb_outline_count(&self) -> usize {
        self.limb.colliders.len()
    }

    /// Where on effector `i`'s face the force `f` with moment `m` about the
    /// face's centre acts (the centre of pressure), kept on the face; the
    /// centre when the force has no component across the face.
    fn pressure_center(&self, i: usize, f: Vector2<f64>, m: f64) -> Vector2<f64> {
        let body = &self.world.bodies[self.effectors[i].body];
        let a = body.rotation().angle();
        let (c, u) = (na(self.face_center(i)), Vector2::new(a.cos(), a.sin()));
        // cross(s u, f) = m along the face's direction u.
        let arm = u.perp(&f);
        let half = 0.5 * self.effectors[i].law.face_width_m;
        if arm.abs() < 1e-9 {
            return c;
        }
        c + u * (m / arm).clamp(-half, half)
    }

    fn face_center(&self, i: usize) -> V2 {
        let body = &self.world.bodies[self.effectors[i].body];
        body.position().transform_point(V2::new(0.0, 0.5 * self.cfg.effector.height_m))
    }
}
