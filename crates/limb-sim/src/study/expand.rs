//! A study's trials ([`StudyFile::trials`]): the grid or one-at-a-time
//! design over goals and factors, the variants, or a population's drawn
//! bodies, in a stable order with stable ids.

use crate::study::spec::{Design, Factor, Population, StudyFile, StudyTrial};
use crate::trial::Stiffness;

impl StudyFile {
    /// The trials, in a stable order with stable ids.
    pub fn trials(&self) -> Vec<StudyTrial> {
        if let Some(pop) = &self.population {
            return self.population_trials(pop);
        }
        if !self.variants.is_empty() {
            return self
                .variants
                .iter()
                .map(|var| {
                    let mut config = self.base.clone();
                    config.goal_rad = var.goal_rad.clone().unwrap_or_else(|| self.goals[0].clone());
                    config.model_mass_factor = var.model_mass_factor.unwrap_or(1.0);
                    config.faults = var.faults.clone();
                    StudyTrial {
                        study: self.name.clone(),
                        id: var.name.clone(),
                        goal_label: None,
                        factor: Some(Factor::Fault),
                        stiffness: Some(Stiffness::Medium),
                        preset: self.preset,
                        config,
                        person: None,
                    }
                })
                .collect();
        }
        let mut out = Vec::new();
        let heights: Vec<Option<f64>> = if self.platform_tops_m.is_empty() {
            vec![None]
        } else {
            self.platform_tops_m.iter().copied().map(Some).collect()
        };
        for height in heights {
            self.trials_at(height, &mut out);
        }
        out
    }

    fn population_trials(&self, pop: &Population) -> Vec<StudyTrial> {
        let mut out = Vec::new();
        for i in 0..pop.bodies {
            let Ok(body) = pop.distribution.draw(pop.seed, i) else { continue };
            // The caregiver's knowledge and the random goals, from the body's
            // own stream of the population's seed.
            let mut rng = crate::rng::SimRng::new(pop.seed, crate::rng::Stream::PopulationTrial(i));
            let mut unit = || rng.unit();
            let mass = body.body_mass_kg * (1.0 + pop.mass_error * (2.0 * unit() - 1.0));
            let height = body.height_m + pop.height_error_m * (2.0 * unit() - 1.0);
            let mut goals: Vec<(String, Vec<f64>)> = self
                .goals
                .iter()
                .enumerate()
                .map(|(g, q)| {
                    (self.goal_labels.get(g).cloned().unwrap_or_else(|| format!("g{g}")), q.clone())
                })
                .collect();
            for r in 0..pop.random_goals {
                // The goal study's range: thigh 0.157-0.785, shank from -0.6
                // to just below the knee limit.
                let qt = 0.157 + (0.785 - 0.157) * unit();
                let qs = -0.6 + (qt - 0.01 - -0.6) * unit();
                goals.push((format!("r{r}"), vec![qt, qs]));
            }
            for (label, goal) in goals {
                let mut config = body.trial(&self.base);
                config.goal_rad = goal;
                // Drawn after the goals, so that they are what they were
                // before sensor errors were drawn.
                pop.sensing.apply(&mut config.faults, &mut rng);
                config.safety.sensor_noise = pop.sensing.noise();
                let ([m_lo, m_hi], [h_lo, h_hi]) = (
                    limb_model::anthropometry::BODY_MASS_RANGE_KG,
                    limb_model::anthropometry::HEIGHT_RANGE_M,
                );
                config.model = Some(crate::trial::ModelSource::Body {
                    body_mass_kg: mass.clamp(m_lo, m_hi),
                    height_m: height.clamp(h_lo, h_hi),
                    sex: body.sex,
                    passive: pop.model_passive,
                });
                out.push(StudyTrial {
                    study: self.name.clone(),
                    id: format!("b{i:04}-{label}"),
                    goal_label: Some(label),
                    factor: Some(Factor::Body),
                    stiffness: Some(Stiffness::Medium),
                    preset: self.preset,
                    config,
                    person: Some(body.person()),
                });
            }
        }
        out
    }

    fn trials_at(&self, platform_top_m: Option<f64>, out: &mut Vec<StudyTrial>) {
        for (g, goal) in self.goals.iter().enumerate() {
            let label = self.goal_labels.get(g).cloned();
            let gname = label.clone().unwrap_or_else(|| format!("g{g:02}"));
            let mut push = |factor: Option<Factor>, s: Stiffness, m: f64, l: f64| {
                let mut config = self.base.clone().with_stiffness(s);
                config.goal_rad = goal.clone();
                config.model_mass_factor = m;
                config.model_length_factor = l;
                let f = factor.map_or(String::new(), |f| format!("-{}", f.name()));
                let mut id = format!("{gname}{f}-k{:?}-m{m:.2}-l{l:.2}", s).to_lowercase();
                if let Some(h) = platform_top_m {
                    config.world.leg_platform_top_m = h;
                    id.push_str(&format!("-p{h:.3}"));
                }
                out.push(StudyTrial {
                    study: self.name.clone(),
                    id,
                    goal_label: label.clone(),
                    factor,
                    stiffness: Some(s),
                    preset: self.preset,
                    config,
                    person: None,
                });
            };
            match self.design {
                Design::Grid => {
                    for &s in &self.stiffness {
                        for &m in &self.mass_factors {
                            for &l in &self.length_factors {
                                push(None, s, m, l);
                            }
                        }
                    }
                }
                Design::OneAtATime => {
                    for &s in &self.stiffness {
                        push(Some(Factor::Stiffness), s, 1.0, 1.0);
                    }
                    for &m in &self.mass_factors {
                        push(Some(Factor::Mass), Stiffness::Medium, m, 1.0);
                    }
                    for &l in &self.length_factors {
                        push(Some(Factor::Length), Stiffness::Medium, 1.0, l);
                    }
                }
            }
        }
    }
}
