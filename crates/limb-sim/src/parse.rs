//! Reading configuration text strictly, with errors that name the field.
//!
//! TOML is read into a value and deserialized through `serde_json`'s value
//! deserializer, which, unlike the TOML one, rejects a fixed-size array of
//! the wrong length (`ragdoll.thigh_radius_m = [0.07, 0.05, 0.03]`), so that TOML and JSON
//! accept exactly the same documents. Every error carries the dotted path of
//! the field that failed (`mpc.beta[0]`), from `serde_path_to_error`.

use serde::de::DeserializeOwned;

use crate::error::{ParseError, SimError};

/// Deserialize `T` from a JSON value, naming the failing field.
pub fn from_value<T: DeserializeOwned>(value: serde_json::Value) -> Result<T, SimError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        SimError::Parse(ParseError::data(path, e.into_inner().to_string()))
    })
}

/// Deserialize `T` from TOML text (strictly: see the module docs).
pub fn from_toml<T: DeserializeOwned>(text: &str) -> Result<T, SimError> {
    from_value(toml_value(text)?)
}

/// `over` merged onto `base`: tables key by key (recursively), any other
/// value of `over` replacing `base`'s. How a preset's settings become the
/// base of a trial or study file that sets only some of them.
pub fn merge(base: &mut serde_json::Value, over: serde_json::Value) {
    match (base, over) {
        (serde_json::Value::Object(b), serde_json::Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (slot, v) => *slot = v,
    }
}

/// A TOML document as a JSON value (for [`merge`] and [`from_value`]).
pub fn toml_value(text: &str) -> Result<serde_json::Value, SimError> {
    let value: toml::Value =
        toml::from_str(text).map_err(|e| SimError::Parse(ParseError::syntax(e.to_string())))?;
    serde_json::to_value(value).map_err(|e| SimError::Parse(ParseError::data("", e.to_string())))
}

/// Deserialize `T` from JSON text, naming the failing field.
pub fn from_json<T: DeserializeOwned>(text: &str) -> Result<T, SimError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let t = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        SimError::Parse(if inner.is_syntax() || inner.is_eof() {
            ParseError::syntax(inner.to_string())
        } else {
            ParseError::data(path, inner.to_string())
        })
    })?;
    de.end().map_err(|e| SimError::Parse(ParseError::syntax(format!("after the document: {e}"))))?;
    Ok(t)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

    use super::*;
    use crate::TrialConfig;

    #[test]
    fn fixed_arrays_must_have_their_length_in_toml_as_in_json() {
        for text in ["[ragdoll]\nthigh_radius_m = [0.07, 0.05, 0.03]", "[ragdoll]\nhip_limits_rad = [0.2]"] {
            let e = from_toml::<crate::WorldConfig>(text).unwrap_err().to_string();
            let field = text.split(['\n', ' ']).nth(1).unwrap();
            assert!(e.contains(field), "{e}");
        }
        assert!(from_toml::<crate::WorldConfig>("[ragdoll]\nthigh_radius_m = [0.07, 0.05]").is_ok());
        assert!(
            from_json::<crate::WorldConfig>(r#"{"ragdoll": {"thigh_radius_m": [0.1, 0.1, 0.1]}}"#).is_err()
        );
        // One angle per link is the limb's to say: a third angle for the
        // two-link leg reads, and fails validation naming the field.
        let three = from_toml::<TrialConfig>("goal_rad = [0.6, 0.3, 0.1]").unwrap();
        let e = three.validate().unwrap_err().to_string();
        assert!(e.contains("goal_rad") && e.contains("one angle per link"), "{e}");
    }

    #[test]
    fn errors_name_the_nested_field() {
        let e = from_toml::<TrialConfig>("[mpc]\nalpha = \"big\"").unwrap_err().to_string();
        assert!(e.contains("mpc.alpha"), "{e}");
        let e = from_json::<TrialConfig>(r#"{"mpc": {"beta": [1.0, "x"]}}"#).unwrap_err().to_string();
        assert!(e.contains("mpc.beta[1]"), "{e}");
        let e = from_json::<TrialConfig>(r#"{"goal_rad": [0.6, 0.3]} trailing"#).unwrap_err().to_string();
        assert!(e.contains("after the document"), "{e}");
    }

    #[test]
    fn errors_say_what_kind_of_mistake_and_keep_their_sources() {
        use crate::error::ParseErrorKind as K;
        let kind = |r: Result<TrialConfig, SimError>| match r {
            Err(SimError::Parse(p)) => (p.kind, p.path),
            other => panic!("{other:?}"),
        };
        assert_eq!(kind(from_toml("[mpc]\nalpha = \"big\"")), (K::WrongType, "mpc.alpha".into()));
        assert_eq!(kind(from_toml("colour = 3")).0, K::UnknownKey);
        assert_eq!(kind(from_toml("goal_rad = [0.6,")).0, K::Syntax);
        assert_eq!(kind(from_json("{\"goal_rad\": [0.6, 0.3]} x")).0, K::Syntax);
        assert_eq!(
            kind(
                from_toml::<crate::WorldConfig>("[ragdoll]\nthigh_radius_m = [0.1, 0.1, 0.1]")
                    .map(|_| TrialConfig::default())
            ),
            (K::Invalid, "ragdoll.thigh_radius_m".into())
        );
        #[derive(Debug, serde::Deserialize)]
        #[allow(dead_code)]
        struct Needs {
            x: f64,
        }
        assert!(matches!(from_json::<Needs>("{}"), Err(SimError::Parse(p)) if p.kind == K::MissingKey));
        // An i/o error keeps the operating system's error as its source.
        let e = crate::study::read_records(std::path::Path::new("/")).unwrap_err();
        let source =
            std::error::Error::source(&e).and_then(|s| s.downcast_ref::<std::sync::Arc<std::io::Error>>());
        assert_eq!(source.map(|s| s.kind()), Some(std::io::ErrorKind::IsADirectory), "{e:?}");
        assert!(e.to_string().starts_with("i/o error: /"), "{e}");
    }
}
