//! Building a [`SpatialWorld`] from its configuration: the leg's bodies
//! and joints, the pads on their impedances, the bed.

use limb_model::LimbParams;

use super::*;

impl SpatialWorld {
    /// The world with the leg at joint coordinates `q0` (4), each pad's face
    /// centre at its contact of `SpatialModel::leg()` and its equilibrium
    /// `x_eq0` (stacked `3n`, m).
    pub fn new(cfg: &SpatialWorldConfig, q0: &Vector, x_eq0: &Vector) -> Result<Self, Sim3dError> {
        cfg.validate()?;
        let model = SpatialModel::leg();
        let n = model.num_contacts();
        model.check_q(q0)?;
        if x_eq0.len() != DIM3 * n || !x_eq0.iter().all(|v| v.is_finite()) {
            return Err(config_err("x_eq0", format!("needs {} finite coordinates", DIM3 * n)));
        }
        let planar = LimbParams::leg();
        let pose = model.pose(q0)?;
        let mut world = PhysicsWorld::new();
        world.gravity = V3::new(0.0, -cfg.gravity_mps2, 0.0);
        world.integration_parameters.dt = cfg.dt_s;
        world.integration_parameters.num_solver_iterations = cfg.solver_iterations;
        let groups = |own, with| InteractionGroups::new(own, with, InteractionTestMode::And);

        // The bed: a fixed slab below the leg's lowest point.
        let lowest = (0..model.num_links())
            .flat_map(|k| [pose.origins[k].y, pose.origins[k + 1].y].map(|y| y - planar.links[k].radius_m))
            .fold(f64::INFINITY, f64::min);
        let bed = world.insert_body(RigidBodyBuilder::fixed().translation(V3::new(
            0.4,
            lowest - cfg.bed_gap_m - 0.05,
            0.0,
        )));
        world.insert_collider(
            ColliderBuilder::cuboid(1.5, 0.05, 0.6).collision_groups(groups(G_BED, G_LEG)),
            Some(bed),
        );

        // The pelvis, fixed: the hip's socket.
        let pelvis = world.insert_body(RigidBodyBuilder::fixed());
        let mut links = Vec::new();
        let mut link_colliders = Vec::new();
        let e = &cfg.effector;
        for (k, l) in model.links().iter().enumerate() {
            let r = planar.links[k].radius_m;
            let m = l.mass_kg * cfg.mass_scale;
            // A solid cylinder's inertia about its centre of mass.
            let along = 0.5 * m * r * r;
            let across = m * (3.0 * r * r + l.length_m * l.length_m) / 12.0;
            let props = MassProperties::new(
                V3::new(l.com_m[0], l.com_m[1], l.com_m[2]),
                m,
                V3::new(along, across, across),
            );
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::from_parts(gl(&pose.origins[k]), to_rot(&pose.rotations[k])))
                    .additional_mass_properties(props)
                    .can_sleep(false),
            );
            let leg = groups(G_LEG, G_BED.union(G_PAD));
            link_colliders.push(
                world.insert_collider(
                    ColliderBuilder::capsule_x(0.5 * l.length_m, r)
                        .translation(V3::new(0.5 * l.length_m, 0.0, 0.0))
                        .density(0.0)
                        .friction(e.friction)
                        .collision_groups(leg),
                    Some(body),
                ),
            );
            // The soft tissue a pad presses flat: a slab under the link as
            // wide as the pad's face, its underside where the capsule's is.
            let t = SLAB_THICKNESS_M;
            link_colliders.push(
                world.insert_collider(
                    ColliderBuilder::cuboid(0.5 * l.length_m, 0.5 * t, 0.5 * cfg.tissue_width_m)
                        .translation(V3::new(0.5 * l.length_m, -r + 0.5 * t, 0.0))
                        .density(0.0)
                        .friction(e.friction)
                        .collision_groups(leg),
                    Some(body),
                ),
            );
            links.push(body);
        }
        let hip = SphericalJointBuilder::new().local_anchor1(V3::ZERO).local_anchor2(V3::ZERO);
        world.insert_impulse_joint(pelvis, links[0], hip);
        let knee = RevoluteJointBuilder::new(V3::Z)
            .local_anchor1(V3::new(model.links()[0].length_m, 0.0, 0.0))
            .local_anchor2(V3::ZERO)
            .limits(cfg.knee_limits_rad);
        world.insert_impulse_joint(links[0], links[1], knee);

        let mut pads = Vec::new();
        for (i, c) in model.contacts().iter().enumerate() {
            let rotation = pose.rotations[c.link];
            let face = pose.origins[c.link] + rotation * Vector3::from(c.point_m);
            let outward = rotation * Vector3::from(c.normal);
            // The box's centre half its height beyond the face, away from the limb.
            let centre = face + outward * (0.5 * e.height_m);
            let body = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(Pose::from_parts(gl(&centre), to_rot(&rotation)))
                    .can_sleep(false),
            );
            let collider = world.insert_collider(
                ColliderBuilder::cuboid(0.5 * e.face_length_m, 0.5 * e.height_m, 0.5 * e.face_width_m)
                    .mass(e.mass_kg)
                    .friction(e.friction)
                    .collision_groups(groups(G_PAD, G_LEG)),
                Some(body),
            );
            pads.push(Pad {
                body,
                collider,
                link: c.link,
                contact_local_m: Vector3::from(c.point_m),
                x_eq: x_eq0.fixed_rows::<3>(DIM3 * i).into_owned(),
                applied_n: Vector3::zeros(),
            });
        }
        Ok(Self {
            cfg: cfg.clone(),
            model,
            world,
            links,
            link_colliders,
            pads,
            history: VecDeque::new(),
            t_s: 0.0,
        })
    }
}
