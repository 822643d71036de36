//! The pages' prose: one template per page or section (the files under
//! `templates/`, compiled in), filled by [`render`] from values the page's
//! code has counted and formatted from the records.
//!
//! A template's text is its lines, each ending in a newline (as a text
//! file's), loops and conditions on lines of their own (their newline
//! trimmed), nothing escaped (the pages are Markdown): a page is its
//! sections' texts one after another.

use std::sync::OnceLock;

use minijinja::{AutoEscape, Environment};
use serde::Serialize;

use crate::ReportError;

/// Every template, by name.
const TEMPLATES: &[(&str, &str)] = &[
    ("spatial/results.md", include_str!("../templates/spatial/results.md")),
    ("spatial/pyramid.md", include_str!("../templates/spatial/pyramid.md")),
    ("spatial/succeeded.md", include_str!("../templates/spatial/succeeded.md")),
    ("spatial/sensing.md", include_str!("../templates/spatial/sensing.md")),
    ("spatial/mujoco.md", include_str!("../templates/spatial/mujoco.md")),
    ("spatial/tuning.md", include_str!("../templates/spatial/tuning.md")),
    ("spatial/extremes.md", include_str!("../templates/spatial/extremes.md")),
    ("spatial/alike.md", include_str!("../templates/spatial/alike.md")),
    ("spatial/gain.md", include_str!("../templates/spatial/gain.md")),
    ("spatial/recovery.md", include_str!("../templates/spatial/recovery.md")),
    ("spatial/friction.md", include_str!("../templates/spatial/friction.md")),
    ("spatial/section.md", include_str!("../templates/spatial/section.md")),
    ("planar/header.md", include_str!("../templates/planar/header.md")),
    ("planar/presets.md", include_str!("../templates/planar/presets.md")),
    ("planar/table_i.md", include_str!("../templates/planar/table_i.md")),
    ("planar/table_i_30.md", include_str!("../templates/planar/table_i_30.md")),
    ("planar/goals.md", include_str!("../templates/planar/goals.md")),
    ("planar/platform.md", include_str!("../templates/planar/platform.md")),
    ("planar/failures.md", include_str!("../templates/planar/failures.md")),
    ("planar/deviations.md", include_str!("../templates/planar/deviations.md")),
    ("planar/population.md", include_str!("../templates/planar/population.md")),
    ("planar/faults.md", include_str!("../templates/planar/faults.md")),
    ("planar/limbs.md", include_str!("../templates/planar/limbs.md")),
    ("planar/worlds.md", include_str!("../templates/planar/worlds.md")),
    ("planar/worlds_tuning.md", include_str!("../templates/planar/worlds_tuning.md")),
    ("planar/headline.md", include_str!("../templates/planar/headline.md")),
    ("tuning/controller.md", include_str!("../templates/tuning/controller.md")),
    ("tuning/light.md", include_str!("../templates/tuning/light.md")),
    ("tuning/rotation.md", include_str!("../templates/tuning/rotation.md")),
    ("tuning/safety.md", include_str!("../templates/tuning/safety.md")),
];

/// The environment holding every template, built once.
fn environment() -> Result<&'static Environment<'static>, ReportError> {
    static ENV: OnceLock<Result<Environment<'static>, String>> = OnceLock::new();
    let env = ENV.get_or_init(|| {
        let mut env = Environment::new();
        env.set_trim_blocks(true);
        env.set_lstrip_blocks(true);
        env.set_keep_trailing_newline(true);
        env.set_auto_escape_callback(|_| AutoEscape::None);
        env.set_undefined_behavior(minijinja::UndefinedBehavior::Strict);
        for (name, source) in TEMPLATES {
            env.add_template(name, source).map_err(|e| format!("{name}: {e}"))?;
        }
        Ok(env)
    });
    env.as_ref().map_err(|reason| ReportError::Template { name: "(loading)".into(), reason: reason.clone() })
}

/// The template `name` filled from `context`.
pub(crate) fn render(name: &str, context: impl Serialize) -> Result<String, ReportError> {
    let error = |e: minijinja::Error| ReportError::Template { name: name.into(), reason: e.to_string() };
    environment()?.get_template(name).map_err(error)?.render(context).map_err(error)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_template_loads() {
        assert!(environment().is_ok());
        for (name, _) in TEMPLATES {
            assert!(environment().unwrap().get_template(name).is_ok(), "{name}");
        }
    }

    #[test]
    fn a_value_the_template_does_not_get_is_an_error_naming_the_template() {
        let err = render("spatial/succeeded.md", minijinja::context! {}).unwrap_err().to_string();
        assert!(err.contains("spatial/succeeded.md"), "{err}");
    }
}
