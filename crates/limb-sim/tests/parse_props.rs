//! Property tests of configuration parsing: random documents (known and
//! unknown keys, values of every JSON type, arrays of every length, nested
//! tables) as JSON and as TOML never panic; what parses, validates or is
//! refused with an error; a study that parses has unique trial ids.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use limb_sim::TrialConfig;
use limb_sim::study::StudyFile;
use proptest::prelude::*;
use serde_json::{Map, Value};

const TRIAL_KEYS: [&str; 17] = [
    "goal_rad",
    "start_rad",
    "stiffness_n_per_m",
    "damping_ns_per_m",
    "model_mass_factor",
    "model_length_factor",
    "hold_s",
    "settle_s",
    "control_rate_hz",
    "timeout_s",
    "contact_distances_m",
    "mpc",
    "follower",
    "world",
    "safety",
    "faults",
    "colour",
];

fn number() -> impl Strategy<Value = Value> {
    prop_oneof![
        (-1e12f64..1e12).prop_map(Value::from),
        (-2.0f64..2.0).prop_map(Value::from),
        Just(Value::from(0.0)),
        Just(Value::from(1e-300)),
        Just(Value::from(1e300)),
        any::<i64>().prop_map(Value::from),
        Just(Value::from(u64::MAX)),
    ]
}

fn leaf() -> impl Strategy<Value = Value> {
    prop_oneof![
        4 => number(),
        1 => any::<bool>().prop_map(Value::from),
        1 => "[a-z_]{0,8}".prop_map(Value::from),
        2 => prop::collection::vec(number(), 0..5).prop_map(Value::from),
    ]
}

fn value() -> impl Strategy<Value = Value> {
    leaf().prop_recursive(2, 16, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::from),
            prop::collection::btree_map("[a-z_]{1,12}", inner, 0..4)
                .prop_map(|m| Value::Object(m.into_iter().collect::<Map<_, _>>())),
        ]
    })
}

fn trial_doc() -> impl Strategy<Value = Value> {
    prop::collection::vec((prop::sample::select(TRIAL_KEYS.to_vec()), value()), 0..6)
        .prop_map(|kv| Value::Object(kv.into_iter().map(|(k, v)| (k.to_string(), v)).collect()))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn trial_configs_parse_or_are_refused(doc in trial_doc()) {
        let json = serde_json::to_string(&doc).unwrap();
        let from_json = TrialConfig::from_json(&json);
        if let Ok(cfg) = &from_json {
            let _ = cfg.validate();
        }
        // The same document as TOML (when TOML can hold it) is read the
        // same way: accepted or refused alike.
        if let Ok(toml_value) = toml::Value::try_from(&doc)
            && let Ok(text) = toml::to_string(&toml_value)
        {
            let from_toml = TrialConfig::from_toml(&text);
            prop_assert_eq!(from_toml.is_ok(), from_json.is_ok(), "{} / {}", json, text);
        }
    }

    #[test]
    fn studies_parse_or_are_refused(
        goals in prop::collection::vec(prop::collection::vec(-2.0f64..2.0, 0..4), 0..4),
        masses in prop::collection::vec(0.0f64..2.0, 0..4),
        extra in prop::option::of("[a-z]{1,6}"),
    ) {
        let mut text = format!("name = \"p\"\ngoals = {goals:?}\nmass_factors = {masses:?}\n");
        if let Some(k) = extra {
            text.push_str(&format!("{k} = 1\n"));
        }
        if let Ok(s) = StudyFile::from_toml(&text) {
            let trials = s.trials();
            let mut ids: Vec<&str> = trials.iter().map(|t| t.id.as_str()).collect();
            ids.sort_unstable();
            let n = ids.len();
            ids.dedup();
            prop_assert_eq!(ids.len(), n);
            prop_assert!(goals.iter().all(|g| g.len() == 2));
        }
    }
}
