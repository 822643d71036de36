//! A command-line value read by its serde name, the one text form of the
//! library's enums (`limb_sim::Stiffness`, `limb_mpc::Preset`), so that a
//! CLI does not list their variants again.

/// `text` as the unit variant of `T` it names; the error lists the names.
pub fn by_name<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(text.into())).map_err(|e| e.to_string())
}
