//! [`Episode`]: one trial's world after the leg is placed, one controller
//! tick at a time. Both [`crate::run_trial`] and [`crate::LiftEnv`] run
//! their ticks through it, so the two see the same world, the same faults
//! and the same measurements: the leg placed at its start pose (trial step
//! (a)), the trial clock, the slip baseline, the world faults (obstacle,
//! push, knee moment) applied as the clock passes their windows, and the
//! sensed state turned into the supervisor's [`Measurement`] through the
//! sensor faults.

use limb_model::Vector;
use limb_mpc::{Controller, Measurement, MpcState, Task, TaskPhase};
use nalgebra::Vector2;

use crate::error::SimError;
use crate::faults::{Faults, Sensing};
use crate::interface::{Interval, World};
use crate::trial::config::TrialConfig;
use crate::world::{LimbLoads, Sensed, SimWorld};

pub(crate) fn v(a: &[f64]) -> Vector {
    Vector::from_column_slice(a)
}

/// Position of effector `i`'s contact along its link `link`, m (link
/// frame), with the links' lengths `lengths_m` placing the link's proximal
/// joint from the sensed angles.
fn along_link(s: &Sensed, i: usize, link: usize, lengths_m: &[f64]) -> f64 {
    let q = s.q[link];
    let mut origin = Vector2::zeros();
    for (len, qj) in lengths_m.iter().zip(&s.q).take(link) {
        origin += Vector2::new(len * qj.cos(), len * qj.sin());
    }
    (s.contact_m[i] - origin).dot(&Vector2::new(q.cos(), q.sin()))
}

/// Normal (compressive, positive) and tangential (distal positive) force of
/// each effector on the limb, N, each in the frame of the link it holds
/// (`pad_links`).
pub(crate) fn components(s: &Sensed, pad_links: &[usize]) -> (Vec<f64>, Vec<f64>) {
    pad_links
        .iter()
        .enumerate()
        .map(|(i, &link)| limb_model::contact::compressive_and_tangential(s.q[link], &s.force_n[i]))
        .unzip()
}

/// A trial's world with the leg placed, its clock, slip baseline and faults.
#[derive(Debug)]
pub(crate) struct Episode<W: World = SimWorld> {
    world: W,
    tick_s: f64,
    t0_s: f64,
    slip0_m: Vec<f64>,
    pad_links: Vec<usize>,
    link_lengths_m: Vec<f64>,
    faults: Faults,
    sensing: Sensing,
    interval: Interval,
}

impl Episode<SimWorld> {
    /// Build the Rapier world of `cfg` with the limb at its start pose, then
    /// [`Episode::place_in`] it.
    pub(crate) fn place(cfg: &TrialConfig) -> Result<(Self, Controller), SimError> {
        cfg.validate()?;
        let mut wcfg = cfg.world.clone();
        wcfg.effector.stiffness_n_per_m = cfg.stiffness_n_per_m;
        wcfg.effector.damping_ns_per_m = cfg.damping_ns_per_m;
        let world = SimWorld::new(&wcfg, &cfg.start_rad, &cfg.contact_distances_m)?;
        Episode::place_in(cfg, world)
    }
}

impl<W: World> Episode<W> {
    /// Place the limb of `world` (built with the limb near `cfg`'s start
    /// pose and its effectors under it) at the start pose (trial step (a))
    /// and put the fault study's obstacle on the platform. Returns the
    /// episode and the controller (with the trial's modelled leg) that
    /// placed the leg.
    pub(crate) fn place_in(cfg: &TrialConfig, mut world: W) -> Result<(Self, Controller), SimError> {
        cfg.validate()?;
        let model = cfg.model()?;
        let k = cfg.stiffness()?;
        let mut controller = Controller::new(model.clone(), k.clone(), cfg.mpc.clone())?;
        // The sensing the trial's supervisor is told sets the controller's
        // force reserve from the start, as the supervisor sets it later.
        controller.set_sensing(
            &cfg.safety.sensor_noise,
            limb_mpc::safety::checks::contact::lost_ticks(&cfg.safety),
        )?;
        let tick_s = 1.0 / cfg.control_rate_hz;
        let (pad_links, link_lengths_m) = (world.pad_links(), world.link_lengths_m());
        let s0 = world.sense()?;
        if s0.q.len() != model.num_links() || s0.force_n.len() != model.num_contacts() {
            return Err(crate::error::config_err(
                "world",
                format!(
                    "senses {} links and {} effectors, the trial's limb has {} and {}",
                    s0.q.len(),
                    s0.force_n.len(),
                    model.num_links(),
                    model.num_contacts()
                ),
            ));
        }
        if pad_links.len() != model.num_contacts() || link_lengths_m.len() != model.num_links() {
            return Err(crate::error::config_err(
                "world",
                "needs one pad link per effector and one length per link".to_string(),
            ));
        }

        // Hold the leg with the x_eq of the model's normal-only support at
        // the start pose, then let the controller bring it to the start pose
        // and hold it there for settle_s (Section IV-D: "a modified version
        // of our controller moved the leg to the starting goal
        // configuration").
        let start = v(&cfg.start_rad);
        let support = model.support(&start, &k)?;
        // x_eq = x + f / k per pad (each coordinate divided by its pad's k).
        let k_of: Vec<f64> = cfg.pad_stiffness_n_per_m().iter().flat_map(|&k| [k, k]).collect();
        let offset =
            Vector::from_iterator(k_of.len(), support.forces_n.iter().zip(&k_of).map(|(f, k)| f / k));
        let xe = limb_model::points::stack(&s0.contact_m) + offset;
        world.set_equilibrium(&limb_model::points::unstack("x_eq", &xe)?)?;
        world.advance(tick_s)?;
        let mut settle = Task::new(
            &v(&world.sense()?.q),
            vec![
                TaskPhase::Move { goal: cfg.start_rad.clone() },
                TaskPhase::Hold { duration_s: cfg.settle_s },
            ],
            cfg.follower,
        )?;
        let settle_deadline = world.sense()?.t_s + cfg.timeout_s;
        while !settle.is_done() {
            let s = world.sense()?;
            if s.t_s > settle_deadline {
                return Err(SimError::Simulation(format!(
                    "the limb could not be placed at the start pose {:?} rad within timeout_s = {} s \
                     (the move there, then settle_s = {} s held)",
                    cfg.start_rad, cfg.timeout_s, cfg.settle_s
                )));
            }
            let cmd = settle.update(&v(&s.q), s.t_s)?;
            if cmd.done {
                break;
            }
            let r = controller.step(&MpcState::from(&s), &cmd.dq_des)?;
            world.set_equilibrium(&limb_model::points::unstack("x_eq", &r.x_eq)?)?;
            world.advance(tick_s)?;
        }

        let s = world.sense()?;
        let slip0_m =
            pad_links.iter().enumerate().map(|(i, &l)| along_link(&s, i, l, &link_lengths_m)).collect();
        if let Some(b) = cfg.faults.block {
            world.add_platform_block(b.x_m, b.width_m, b.height_m)?;
        }
        let n = pad_links.len();
        let episode = Self {
            t0_s: s.t_s,
            world,
            tick_s,
            slip0_m,
            pad_links,
            link_lengths_m,
            faults: cfg.faults.clone(),
            sensing: Sensing::new(&cfg.faults),
            interval: Interval::empty(n),
        };
        Ok((episode, controller))
    }

    /// The world.
    pub(crate) fn world(&self) -> &W {
        &self.world
    }

    /// What the world saw between the last two ticks, at its own rate.
    pub(crate) fn last_interval(&self) -> &Interval {
        &self.interval
    }

    /// Time since the leg was placed (the trial proper began), s, of the
    /// sensed state `s`.
    pub(crate) fn trial_time_s(&self, s: &Sensed) -> f64 {
        s.t_s - self.t0_s
    }

    /// Each contact's drift along its link since the leg was placed, m.
    pub(crate) fn slip_m(&self, s: &Sensed) -> Vec<f64> {
        self.pad_links
            .iter()
            .enumerate()
            .map(|(i, &l)| along_link(s, i, l, &self.link_lengths_m) - self.slip0_m[i])
            .collect()
    }

    /// The normal and tangential force of each effector on the limb, N
    /// ([`components`]).
    pub(crate) fn force_components(&self, s: &Sensed) -> (Vec<f64>, Vec<f64>) {
        components(s, &self.pad_links)
    }

    /// Apply the world faults whose windows hold at trial time `t_s` (and
    /// remove those whose windows have passed).
    pub(crate) fn apply_world_faults(&mut self, t_s: f64) -> Result<(), SimError> {
        let f = &self.faults;
        let loads = LimbLoads {
            push: f.push.filter(|p| p.window.contains(t_s)).map(|p| (p.link, p.distance_m, p.force_n)),
            knee_torque_nm: f.knee_moment.filter(|k| k.window.contains(t_s)).map_or(0.0, |k| k.torque_nm),
        };
        self.world.set_loads(loads)
    }

    /// What the supervisor is told of the sensed state `s`: through the
    /// sensor faults, with the slip measured by the world (as pads or a
    /// camera would).
    pub(crate) fn measure(&mut self, s: &Sensed) -> Measurement {
        let t = self.trial_time_s(s);
        let slip = self.slip_m(s);
        let p = &s.pressure_center_m;
        self.sensing.measure(t, MpcState::from(s), v(&slip), limb_model::points::stack(p))
    }

    /// The sensed state `s` as a perfect robot would measure it: the
    /// world's own signals, with no noise, bias, latency or sensor fault
    /// (for judging which of the supervisor's events the sensing caused).
    pub(crate) fn true_measurement(&self, s: &Sensed) -> Measurement {
        Measurement {
            t_s: self.trial_time_s(s),
            state: MpcState::from(s),
            slip_m: Some(v(&self.slip_m(s))),
            pressure_centers_m: Some(limb_model::points::stack(&s.pressure_center_m)),
        }
    }

    /// Move the effectors' equilibrium positions to `x_eq` (stacked, m) and
    /// advance one controller tick.
    pub(crate) fn command(&mut self, x_eq: &Vector) -> Result<(), SimError> {
        let n = 2 * self.pad_links.len();
        if x_eq.len() != n {
            return Err(crate::error::config_err("x_eq", format!("needs {n} values, got {}", x_eq.len())));
        }
        self.world.set_equilibrium(&limb_model::points::unstack("x_eq", x_eq)?)?;
        self.interval = self.world.advance(self.tick_s)?;
        Ok(())
    }
}
