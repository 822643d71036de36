//! The 3D studies: a grid of goals over hip flexion, abduction and the
//! knee ([`goal_grid`], Fig. 4's design in 3D) and Table I's robustness
//! design ([`robustness`]: goals x stiffness x the model's mass error), the
//! record of a trial ([`SpatialRecord`]), the paper's criteria on it
//! ([`harm`], [`SpatialRecord::succeeded`]) and the studies' counts
//! ([`Headline`]).

use limb_model::{SpatialLink, SpatialModel, Vector};
use limb_mpc::SafetyEventKind;
use limb_mpc::spatial::spatial_holding;
use limb_sim::evaluation::{HARM_FORCE_MARGIN_N, Harm};
use limb_sim::trial::MAX_SLIP_M;
use serde::{Deserialize, Serialize};

use crate::error::Sim3dError;
use crate::sensing::SimulatedSensing;
use crate::spec::ANGLE_FILTER_GAIN;
use crate::trial::{SpatialTrialConfig, SpatialTrialSummary, run_spatial_trial};

/// Which study a trial belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpatialStudyKind {
    /// The goal grid.
    Goals,
    /// Table I's design.
    Robustness,
    /// The reported studies' trials again with the robot's sensors
    /// simulated ([`with_realistic_sensing`]).
    Sensing,
    /// The 3D tuning set ([`tuning_set`]): trials of no reported study,
    /// for judging a change of the 3D controller or supervisor and choosing
    /// a constant by a rule before the reported studies are run.
    Tuning,
}

/// One trial of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpatialStudyTrial {
    /// Its name, unique in the study.
    pub name: String,
    /// Its study.
    pub kind: SpatialStudyKind,
    /// The model's mass error: the model is `1 + e` times the true leg.
    pub mass_error: f64,
    /// The trial.
    pub config: SpatialTrialConfig,
}

/// The paper's sampled friction pyramid that the goal grid measures beside
/// the exact cones, step by step (`SpatialTrialConfig::compare_pyramid_facets`):
/// 8 facets, the form the benchmarks time.
pub const COMPARED_FACETS: usize = 8;

/// The goals of the grid: hip flexion 0.3, 0.45, 0.6 rad x abduction -0.3
/// to 0.3 rad in steps of 0.15 x the knee at -0.3 and -0.6 rad, the hip's
/// rotation at zero, from the default start (30 goals), each step also
/// solved with the [`COMPARED_FACETS`]-facet pyramid.
pub fn goal_grid() -> Vec<SpatialStudyTrial> {
    let mut out = Vec::new();
    for knee in [-0.3, -0.6] {
        out.extend(grid(
            &[0.3, 0.45, 0.6],
            &[-0.3, -0.15, 0.0, 0.15, 0.3],
            knee,
            SpatialStudyKind::Goals,
            (2, 1),
        ));
    }
    out
}

/// Flexion x abduction goals at one knee angle as trials of `kind`, named
/// with `digits` (flexion and abduction, knee) decimals; the goal grid's
/// also solve each step with the [`COMPARED_FACETS`]-facet pyramid.
fn grid(
    flexions: &[f64],
    abductions: &[f64],
    knee: f64,
    kind: SpatialStudyKind,
    digits: (usize, usize),
) -> Vec<SpatialStudyTrial> {
    let (d, k) = digits;
    let mut out = Vec::new();
    for &flexion in flexions {
        for &abduction in abductions {
            let config = SpatialTrialConfig {
                q_goal_rad: vec![flexion, abduction, 0.0, knee],
                compare_pyramid_facets: (kind == SpatialStudyKind::Goals).then_some(COMPARED_FACETS),
                ..SpatialTrialConfig::default()
            };
            out.push(SpatialStudyTrial {
                name: format!("f{flexion:.d$}-a{abduction:+.d$}-k{knee:.k$}"),
                kind,
                mass_error: 0.0,
                config,
            });
        }
    }
    out
}

/// Table I's design in 3D: two goals (the default lift with abduction,
/// and a higher one abducted further with the knee bent more) x each
/// `(K, D)` of `stiffness` (N/m, N s/m: the paper's low, medium and high
/// settings, `limb_sim::Stiffness`) x the model's mass -15%, 0, +15%.
pub fn robustness(stiffness: &[(&str, f64, f64)]) -> Vec<SpatialStudyTrial> {
    let goals = [("g1", SpatialTrialConfig::default().q_goal_rad), ("g2", vec![0.6, 0.25, 0.0, -0.5])];
    table_design(&goals, stiffness, SpatialStudyKind::Robustness)
}

/// The reported studies: the goal grid ([`goal_grid`]), Table I's design
/// ([`robustness`]) at the paper's stiffnesses ([`paper_stiffness`]), and
/// both again with realistic sensing ([`with_realistic_sensing`]).
pub fn reported() -> Vec<SpatialStudyTrial> {
    let perfect: Vec<_> = goal_grid().into_iter().chain(robustness(&paper_stiffness())).collect();
    let sensing = with_realistic_sensing(&perfect);
    perfect.into_iter().chain(sensing).collect()
}

/// The name prefix of a trial run with realistic sensing
/// ([`with_realistic_sensing`]) before its twin's name.
pub const SENSING_PREFIX: &str = "sensing-";

/// Each of `trials` again, as a [`SpatialStudyKind::Sensing`] trial named
/// [`SENSING_PREFIX`] + its name: the robot's sensors simulated with the
/// population study's realistic errors (`limb_sim::SensorErrors::realistic`:
/// noise, biases, a tick's latency; [`crate::sensing`]), each trial's draws
/// from its own seed (its index in `trials`), and the supervisor told the
/// sensors' spread (`SafetyParams::sensor_noise`, from
/// `SensorErrors::noise`), as a robot integrator would tell it, and its
/// angle observer at [`ANGLE_FILTER_GAIN`]. The pyramid's comparison is
/// left out (it measures the QP, not the sensing).
pub fn with_realistic_sensing(trials: &[SpatialStudyTrial]) -> Vec<SpatialStudyTrial> {
    trials
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let sensing = SimulatedSensing::realistic(i as u64);
            let mut config = SpatialTrialConfig {
                sensing: Some(sensing),
                compare_pyramid_facets: None,
                angle_filter_gain: ANGLE_FILTER_GAIN,
                ..t.config.clone()
            };
            config.safety.sensor_noise = sensing.errors.noise();
            SpatialStudyTrial {
                name: format!("{SENSING_PREFIX}{}", t.name),
                kind: SpatialStudyKind::Sensing,
                config,
                ..t.clone()
            }
        })
        .collect()
}

/// The 3D tuning set: goals between the grid's ([`goal_grid`]: flexion
/// 0.375 and 0.525 x abduction -0.225 to 0.225 in steps of 0.15, the knee
/// at -0.45, between the grid's two knee angles, and at -0.6, the grid's
/// most bent, whose returns end nearest the straight knee's fold; 16
/// goals) and Table I's design ([`robustness`]) on two goals of no
/// reported study (t1 [0.375, 0.225, 0, -0.45], t2 [0.525, -0.225, 0,
/// -0.45]; 18 trials). None of them is a reported trial: a change is
/// judged here first, and a constant chosen by measuring outcomes is
/// chosen here.
pub fn tuning_set(stiffness: &[(&str, f64, f64)]) -> Vec<SpatialStudyTrial> {
    let mut out = Vec::new();
    for knee in [-0.45, -0.6] {
        out.extend(grid(
            &[0.375, 0.525],
            &[-0.225, -0.075, 0.075, 0.225],
            knee,
            SpatialStudyKind::Tuning,
            (3, 2),
        ));
    }
    let goals = [("t1", vec![0.375, 0.225, 0.0, -0.45]), ("t2", vec![0.525, -0.225, 0.0, -0.45])];
    out.extend(table_design(&goals, stiffness, SpatialStudyKind::Tuning));
    out
}

/// Each goal x each `(K, D)` of `stiffness` x the model's mass -15%, 0,
/// +15%, as trials of `kind`.
fn table_design(
    goals: &[(&str, Vec<f64>)],
    stiffness: &[(&str, f64, f64)],
    kind: SpatialStudyKind,
) -> Vec<SpatialStudyTrial> {
    let mut out = Vec::new();
    for (g, goal) in goals {
        for &(name, k, d) in stiffness {
            for e in [-0.15, 0.0, 0.15] {
                let mut config =
                    SpatialTrialConfig { q_goal_rad: goal.clone(), ..SpatialTrialConfig::default() };
                config.world.effector.stiffness_n_per_m = k;
                config.world.effector.damping_ns_per_m = d;
                config.world.mass_scale = 1.0 / (1.0 + e);
                out.push(SpatialStudyTrial {
                    name: format!("{g}-k{name}-m{:.2}", 1.0 + e),
                    kind,
                    mass_error: e,
                    config,
                });
            }
        }
    }
    out
}

/// A trial's record: the trial, what it measured, and whether the true
/// leg (the world's, its masses scaled) can be held at the goal within the
/// controller's limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpatialRecord {
    /// The trial.
    pub trial: SpatialStudyTrial,
    /// Its summary.
    pub summary: SpatialTrialSummary,
    /// The goal is holdable for the true leg (`spatial_holding` on the
    /// world's leg with the controller's pads and limits).
    pub holdable: bool,
    /// The world the trial ran in when not this build's Rapier 3D world:
    /// that world's fingerprint (e.g. `limb_mpc.mujoco_world3d`'s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<String>,
    /// The build that ran it ([`crate::fingerprint::FINGERPRINT`]; empty in a
    /// record written before records carried it), by which a report
    /// refuses records of other code.
    #[serde(default)]
    pub build: String,
}

/// What harmed the leg in a trial (empty: nothing), by the planar
/// evaluation's definition ([`limb_sim::evaluation::Harm`], in its order): a
/// pad's normal force above the QP's limit by
/// [`limb_sim::evaluation::HARM_FORCE_MARGIN_N`], both pads off at once,
/// slip beyond the paper's criterion ([`limb_sim::trial::MAX_SLIP_M`]), a
/// joint past its range by the supervisor's tolerance: the world's true
/// angles where the record has them
/// (`SpatialTrialSummary::joint_range_excess_rad`; with sensors' errors a
/// measured angle past its range need not be one), else a `JointLimit`
/// event (the same test on the measured angles, as the planar evaluation
/// has it).
pub fn harm(r: &SpatialRecord) -> Vec<Harm> {
    let s = &r.summary;
    let tolerance = r.trial.config.safety.joint_limit_tolerance_rad;
    let happened = |h: Harm| match h {
        Harm::Force => s.max_normal_force_n > r.trial.config.qp.f_discomfort_n + HARM_FORCE_MARGIN_N,
        Harm::Dropped => s.dropped,
        Harm::Slip => s.max_slip_m > MAX_SLIP_M,
        Harm::JointLimit => match s.joint_range_excess_rad {
            Some(excess) => excess > tolerance,
            None => s.events.iter().any(|e| matches!(e.kind, SafetyEventKind::JointLimit { .. })),
        },
    };
    Harm::ALL.into_iter().filter(|h| happened(*h)).collect()
}

impl SpatialRecord {
    /// Reached the goal, held it, returned, without harm.
    pub fn succeeded(&self) -> bool {
        self.summary.reached && self.summary.completed && harm(self).is_empty()
    }
}

/// The 3D studies' headline numbers, counted from their records (the one
/// count of both reports: docs/results_3d.md and the 3D section of
/// docs/results.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Headline {
    /// Goals of the grid.
    pub goals: usize,
    /// Of those, holdable by the true leg.
    pub holdable: usize,
    /// Of the holdable, succeeded ([`SpatialRecord::succeeded`]).
    pub succeeded_of_holdable: usize,
    /// Goals refused by the controller's own holding test.
    pub refused: usize,
    /// Trials of Table I's design.
    pub table_trials: usize,
    /// Of those, succeeded.
    pub table_succeeded: usize,
    /// Trials of the two studies.
    pub trials: usize,
    /// Of those, with harm ([`harm`]).
    pub harmed: usize,
}

impl Headline {
    /// Count the two studies' `records` (the grid's and Table I's; those
    /// of the tuning set and of realistic sensing, `crate::twins::SensingCounts`, are
    /// left out).
    pub fn of(records: &[SpatialRecord]) -> Self {
        let goals = || records.iter().filter(|r| r.trial.kind == SpatialStudyKind::Goals);
        let table = || records.iter().filter(|r| r.trial.kind == SpatialStudyKind::Robustness);
        let reported = || {
            records
                .iter()
                .filter(|r| matches!(r.trial.kind, SpatialStudyKind::Goals | SpatialStudyKind::Robustness))
        };
        Self {
            goals: goals().count(),
            holdable: goals().filter(|r| r.holdable).count(),
            succeeded_of_holdable: goals().filter(|r| r.holdable && r.succeeded()).count(),
            refused: goals().filter(|r| r.summary.refused).count(),
            table_trials: table().count(),
            table_succeeded: table().filter(|r| r.succeeded()).count(),
            trials: reported().count(),
            harmed: reported().filter(|r| !harm(r).is_empty()).count(),
        }
    }

    /// The grid's count as the reports write it: "succeeded/holdable (%)".
    pub fn grid_cell(&self) -> String {
        format!(
            "{}/{} ({})",
            self.succeeded_of_holdable,
            self.holdable,
            Self::percent(self.succeeded_of_holdable, self.holdable)
        )
    }

    /// Table I's design's count as the reports write it: "succeeded/trials (%)".
    pub fn table_cell(&self) -> String {
        format!(
            "{}/{} ({})",
            self.table_succeeded,
            self.table_trials,
            Self::percent(self.table_succeeded, self.table_trials)
        )
    }

    /// `a / b` as a percentage with one decimal, `-` for `b = 0`.
    pub fn percent(a: usize, b: usize) -> String {
        if b == 0 { "-".to_string() } else { format!("{:.1}%", 100.0 * a as f64 / b as f64) }
    }
}

/// The world's leg for `cfg` (the model's, masses scaled) with the
/// controller's patches: whether its goal is holdable (a record's
/// [`SpatialRecord::holdable`]).
pub fn holdable_for_true_leg(cfg: &SpatialTrialConfig) -> Result<bool, Sim3dError> {
    let model = SpatialModel::leg();
    let links = model
        .links()
        .iter()
        .map(|l| SpatialLink { mass_kg: l.mass_kg * cfg.world.mass_scale, ..l.clone() })
        .collect();
    let g = [0.0, -cfg.world.gravity_mps2, 0.0];
    let truth = SpatialModel::new(links, model.contacts().to_vec(), g)?;
    let (truth, effectors) = crate::rig::controller_pads(&truth, cfg.patch_half_width_m)?;
    let n = model.num_contacts();
    let k = effectors.shared_stiffness(&vec![cfg.world.effector.stiffness_n_per_m; n])?;
    let goal = Vector::from_column_slice(&cfg.q_goal_rad);
    Ok(spatial_holding(&truth, &effectors, &k, &goal, &cfg.qp)?.is_holdable())
}

/// Run one study trial.
pub fn run(trial: &SpatialStudyTrial) -> Result<SpatialRecord, Sim3dError> {
    record(trial, run_spatial_trial(&trial.config)?)
}

/// The record of `trial` whose run (in this world or another:
/// `run_spatial_trial_in`) measured `summary`.
pub fn record(trial: &SpatialStudyTrial, summary: SpatialTrialSummary) -> Result<SpatialRecord, Sim3dError> {
    let holdable = holdable_for_true_leg(&trial.config)?;
    Ok(SpatialRecord {
        trial: trial.clone(),
        summary,
        holdable,
        world: None,
        build: crate::fingerprint::FINGERPRINT.to_string(),
    })
}

/// The paper's three stiffness settings as the 3D studies take them:
/// `(name, K, D)` of `limb_sim::Stiffness` low, medium, high.
pub fn paper_stiffness() -> Vec<(&'static str, f64, f64)> {
    use limb_sim::Stiffness;
    [("low", Stiffness::Low), ("medium", Stiffness::Medium), ("high", Stiffness::High)]
        .iter()
        .map(|&(n, s)| (n, s.values().0, s.values().1))
        .collect()
}
