//! One trial in the 3D world ([`run_spatial_trial`]): the planar trial's
//! protocol (place, settle, lift, hold, return) with the supervised 3D
//! controller (`limb_mpc::spatial::SpatialSupervisor`) at the control rate
//! and the effectors at the physics rate, and what it measured
//! ([`SpatialTrialSummary`]).

use limb_model::{SpatialModel, Vector};
use limb_mpc::spatial::{
    SpatialEffectors, SpatialFriction, SpatialMeasurement, SpatialQpParams, SpatialReadings, patch_forces,
    pending_settling_m,
};
use limb_mpc::{Mode, Outcome, QpSolverUsed, Response};
use nalgebra::Vector3;

use crate::error::Sim3dError;
use crate::interface::World;
use crate::rig::{SpatialRig, holding_equilibrium};
use crate::sensing::WithSensorErrors;
use crate::spec::check;
pub use crate::spec::{CONTROLLER_MU, STABILITY_MARGIN_NM_PER_RAD, SpatialTrialConfig};
use crate::world::SpatialWorld;

pub use crate::summary::{ConeComparison, SpatialTrialSummary};

/// A pad counts as off the limb while its normal force is below this, N:
/// the pads press with at least the QP's `f_break` (5 N by default), and a
/// tenth of that is no hold.
pub const CONTACT_LOST_BELOW_N: f64 = 0.5;

/// ... for this many physics steps in a row (50 ms: longer than a contact's
/// bounce at 1 kHz, shorter than one control period).
pub const CONTACT_LOST_STEPS: usize = 50;

/// Each pad's outward unit normal at `q`: the mean of its points'.
fn pad_normals(
    model: &SpatialModel,
    effectors: &SpatialEffectors,
    q: &Vector,
) -> Result<Vec<Vector3<f64>>, Sim3dError> {
    let normals = model.normals(q)?;
    Ok((0..effectors.num_effectors())
        .map(|e| effectors.contacts_of(e).map(|i| normals[i]).sum::<Vector3<f64>>().normalize())
        .collect())
}

/// One physics step's part of the summary: the normal forces' extremes,
/// slip, contacts lost (`low` counts each pad's steps in a row off the
/// limb).
fn record(normal_n: &[f64], slip_m: &[f64], s: &mut SpatialTrialSummary, low: &mut [usize]) {
    let mut lost_now = 0;
    for ((low_i, &normal), &slip) in low.iter_mut().zip(normal_n).zip(slip_m) {
        s.max_normal_force_n = s.max_normal_force_n.max(normal);
        s.min_normal_force_n = Some(s.min_normal_force_n.map_or(normal, |m| m.min(normal)));
        s.max_slip_m = s.max_slip_m.max(slip);
        *low_i = if normal < CONTACT_LOST_BELOW_N { *low_i + 1 } else { 0 };
        if *low_i >= CONTACT_LOST_STEPS {
            s.contact_lost = true;
            lost_now += 1;
        }
    }
    s.dropped |= lost_now == low.len();
}

/// Advance `world` by `duration_s`, every physics step of it recorded
/// (the joints' excursion past `ranges_rad` too, where the world gives its
/// joint coordinates per step).
fn advance<W: World>(
    world: &mut W,
    duration_s: f64,
    ranges_rad: &[[f64; 2]],
    s: &mut SpatialTrialSummary,
    low: &mut [usize],
) -> Result<(), Sim3dError> {
    let interval = world.advance(duration_s)?;
    let dofs = world.joint_angles().len();
    interval.check(low.len(), dofs)?;
    for k in 0..interval.steps() {
        let (normal, slip) = interval.step(k);
        record(normal, slip, s, low);
        if let Some(q) = interval.joint_angles(k, dofs) {
            let excess = range_excess_rad(q, ranges_rad);
            s.joint_range_excess_rad = s.joint_range_excess_rad.map(|e| e.max(excess));
        }
    }
    Ok(())
}

/// Run one trial in the Rapier 3D world ([`run_spatial_trial_in`] over a
/// [`SpatialWorld`] built at the start, the pads where they hold the leg
/// there by the model's statics).
pub fn run_spatial_trial(cfg: &SpatialTrialConfig) -> Result<SpatialTrialSummary, Sim3dError> {
    check(cfg)?;
    let start = Vector::from_column_slice(&cfg.q_start_rad);
    let x_eq = holding_equilibrium(&SpatialModel::leg(), &start, cfg.world.effector.stiffness_n_per_m)?;
    run_spatial_trial_in(cfg, SpatialWorld::new(&cfg.world, &start, &x_eq)?)
}

/// Run one trial in `world`, its limb placed on its pads at the start:
/// the supervisor refuses a task whose start or goal the limb cannot rest
/// at (`limb_mpc::spatial::first_unreachable`; the trial then ends at its
/// first tick, the limb never taken); settle, lift to
/// the goal, hold, return, every tick through `SpatialSupervisor`; on a
/// safety event (the monitor's, a move that stalls, the solver failing) its
/// response (a hold, the retreat), then the effectors held and the end.
/// The pads' stiffness the controller assumes is `cfg.world`'s; with
/// `cfg.sensing` the controller and the supervisor read `world` through
/// those sensors from the lift on ([`WithSensorErrors`]), the metrics the
/// world's own truth.
pub fn run_spatial_trial_in<W: World>(
    cfg: &SpatialTrialConfig,
    mut world: W,
) -> Result<SpatialTrialSummary, Sim3dError> {
    check(cfg)?;
    let x_eq = world.sense()?.x_eq;
    let rig = SpatialRig::of(cfg)?;
    let pyramid = match cfg.compare_pyramid_facets {
        Some(facets) => {
            let qp = SpatialQpParams { friction: SpatialFriction::Pyramid { facets }, ..cfg.qp.clone() };
            Some(rig.controller(qp)?)
        }
        None => None,
    };
    let supervisor = rig.supervisor(cfg, x_eq.clone())?;
    if *supervisor.outcome() != Outcome::Refused {
        world.advance(cfg.settle_s)?;
    }
    let parts = Parts { rig, supervisor, pyramid, x_eq };
    match &cfg.sensing {
        Some(sensing) => lift(cfg, WithSensorErrors::new(world, sensing)?, parts),
        None => lift(cfg, world, parts),
    }
}

/// What the lift starts with: the controller's side, the supervisor, the
/// pyramid's controller when compared, the equilibrium positions.
struct Parts {
    rig: SpatialRig,
    supervisor: limb_mpc::spatial::SpatialSupervisor,
    pyramid: Option<limb_mpc::spatial::SpatialController>,
    x_eq: Vector,
}

/// The trial from the settled start on (the goal refused, or lifted, held
/// and returned), `world` as the controller reads it.
fn lift<W: World>(
    cfg: &SpatialTrialConfig,
    mut world: W,
    parts: Parts,
) -> Result<SpatialTrialSummary, Sim3dError> {
    let Parts { rig, mut supervisor, mut pyramid, mut x_eq } = parts;
    let n = SpatialModel::leg().num_contacts();
    let k = cfg.world.effector.stiffness_n_per_m;
    let start = Vector::from_column_slice(&cfg.q_start_rad);
    let goal = Vector::from_column_slice(&cfg.q_goal_rad);
    let h = cfg.patch_half_width_m;
    let period_s = 1.0 / cfg.control_rate_hz;
    let t0 = world.time_s();
    let mut s = SpatialTrialSummary {
        joint_range_excess_rad: Some(0.0),
        pyramid: cfg.compare_pyramid_facets.map(|_| ConeComparison::default()),
        ..SpatialTrialSummary::default()
    };
    let mut low = vec![0usize; n];
    let (mut phase, mut phase_start) = (0usize, t0);
    // A bound on the whole trial, however the supervisor's responses go:
    // every move's time-out, the hold, and as long again for a retreat.
    let budget_s = 2.0 * (2.0 * cfg.move_timeout_s + cfg.hold_s);
    // ... and in ticks, twice the budget's at the control rate: a world
    // whose clock stands still or is not finite ends too.
    let max_ticks = 2 * ((budget_s * cfg.control_rate_hz).ceil() as usize + 1);
    let mut ticks = 0usize;
    loop {
        ticks += 1;
        let excess = range_excess_rad(world.joint_angles().as_slice(), &cfg.qp.joint_limits_rad);
        s.joint_range_excess_rad = s.joint_range_excess_rad.map(|e| e.max(excess));
        let sensed = world.sense()?;
        let forces = patch_forces(&sensed.forces_n, &sensed.pressure_offsets_m, h)?;
        let pending = cfg
            .predict_settling
            .then(|| pending_settling_m(&sensed.x_eq, &sensed.contact_m, &sensed.forces_n, k));
        let tick = supervisor.tick(SpatialMeasurement {
            t_s: sensed.t_s,
            q: &sensed.q,
            forces_n: &forces,
            pads_m: &sensed.contact_m,
            pressure_along_m: (!sensed.pressure_along_m.is_empty()).then_some(&sensed.pressure_along_m[..]),
            pending_m: pending.as_ref(),
        })?;
        extend_extremes(&mut s.extremes, supervisor.readings());
        if s.safety_stop.is_none()
            && let Some(e) = tick.events.iter().find(|e| e.response != Response::None)
        {
            s.safety_stop = Some(e.kind.clone());
        }
        if let Some(cmd) = &tick.task
            && cmd.phase != phase
        {
            let took = sensed.t_s - phase_start;
            match phase {
                0 => {
                    s.reached = true;
                    s.lift_s = Some(took);
                    s.goal_error_rad = Some((&sensed.q - &goal).amax());
                }
                2 => s.return_s = Some(took),
                _ => {}
            }
            (phase, phase_start) = (cmd.phase, sensed.t_s);
        }
        if tick.command.is_done() {
            match supervisor.outcome() {
                Outcome::Completed => s.completed = true,
                Outcome::Refused => s.refused = true,
                // Stopped: the effectors stay where the retreat left them.
                _ => advance(&mut world, cfg.hold_after_stop_s, &cfg.qp.joint_limits_rad, &mut s, &mut low)?,
            }
            break;
        }
        let in_move = tick.mode == Mode::Running && phase != 1;
        if (in_move && sensed.t_s - phase_start > cfg.move_timeout_s)
            || sensed.t_s - t0 > budget_s
            || ticks > max_ticks
        {
            if phase == 0 && tick.mode == Mode::Running {
                s.goal_error_rad = Some((&sensed.q - &goal).amax());
            }
            break;
        }
        if let (Some(step), Some(cmd)) = (&tick.step, &tick.task) {
            if let (Some(other), Some(tally)) = (pyramid.as_mut(), s.pyramid.as_mut()) {
                let alt = match &pending {
                    Some(p) => other.step_settling(&sensed.q, &forces, p, &cmd.dq_des)?,
                    None => other.step(&sensed.q, &forces, &cmd.dq_des)?,
                };
                if step.solver != QpSolverUsed::None && alt.solver != QpSolverUsed::None {
                    let normals = pad_normals(&rig.patches, &rig.effectors, &sensed.q)?;
                    tally.add(&step.dx_eq, &alt.dx_eq, &alt.pad_forces_pred_n, &normals, cfg.qp.mu);
                }
            }
            s.control_steps += 1;
            s.active_set_steps += usize::from(step.solver == QpSolverUsed::ActiveSet);
            s.failed_steps += usize::from(step.solver == QpSolverUsed::None);
        }
        x_eq.copy_from(tick.command.x_eq());
        world.set_equilibrium(&x_eq)?;
        advance(&mut world, period_s, &cfg.qp.joint_limits_rad, &mut s, &mut low)?;
    }
    s.final_error_rad = Some((&world.joint_angles() - &start).amax());
    s.duration_s = world.time_s() - t0;
    s.events = supervisor.events().to_vec();
    Ok(s)
}

/// How far `q` is past `ranges_rad` (each coordinate's `[min, max]`), at
/// most, rad (0: within them all).
fn range_excess_rad(q: &[f64], ranges_rad: &[[f64; 2]]) -> f64 {
    q.iter().zip(ranges_rad).map(|(v, r)| (r[0] - v).max(v - r[1])).fold(0.0, f64::max)
}

/// `into` widened by one tick's readings: the largest of each statistic,
/// the least stability.
fn extend_extremes(into: &mut SpatialReadings, r: &SpatialReadings) {
    let max = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    into.mismatch_rad = max(into.mismatch_rad, r.mismatch_rad);
    into.external_moment_ratio = max(into.external_moment_ratio, r.external_moment_ratio);
    into.stability_nm_per_rad = match (into.stability_nm_per_rad, r.stability_nm_per_rad) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    into.slip_m = into.slip_m.max(r.slip_m);
    into.force_rate_n_per_s = into.force_rate_n_per_s.max(r.force_rate_n_per_s);
    into.friction_ratio = into.friction_ratio.max(r.friction_ratio);
}
