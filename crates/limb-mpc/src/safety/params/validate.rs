//! [`SafetyParams::validate`]: every field checked on its own and against a
//! limb's contacts, each error naming its field.

use limb_model::check;

use super::SafetyParams;
use crate::error::MpcError;

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> MpcError {
    MpcError::InvalidParameter { field: field.into(), reason: reason.into() }
}

impl SafetyParams {
    /// Check every field on its own; [`SafetyParams::validate_for`] also
    /// checks the per-contact list against a limb.
    pub fn validate(&self) -> Result<(), MpcError> {
        let positive = |field: &str, v: f64| check::positive(format!("safety.{field}"), v);
        let non_negative = |field: &str, v: f64| check::non_negative(format!("safety.{field}"), v);
        non_negative("contact_min_normal_n", self.contact_min_normal_n)?;
        positive("max_slip_m", self.max_slip_m)?;
        if let Some(t) = self.friction_tolerance {
            non_negative("friction_tolerance", t)?;
        }
        for (i, &f) in self.max_normal_force_n.iter().enumerate() {
            positive(&format!("max_normal_force_n[{i}]"), f)?;
            if f <= self.contact_min_normal_n {
                return Err(invalid(
                    format!("safety.max_normal_force_n[{i}]"),
                    format!("must exceed contact_min_normal_n ({}), got {f}", self.contact_min_normal_n),
                ));
            }
        }
        positive("max_force_rate_n_per_s", self.max_force_rate_n_per_s)?;
        non_negative("joint_limit_tolerance_rad", self.joint_limit_tolerance_rad)?;
        if let Some(v) = self.max_mismatch_rad {
            positive("max_mismatch_rad", v)?;
        }
        if let Some(v) = self.max_external_moment_change_nm {
            non_negative("max_external_moment_change_nm", v)?;
        }
        non_negative("quasi_static_speed_rad_per_s", self.quasi_static_speed_rad_per_s)?;
        non_negative("quasi_static_force_rate_n_per_s", self.quasi_static_force_rate_n_per_s)?;
        non_negative("joint_damping_nms_per_rad", self.joint_damping_nms_per_rad)?;
        for (i, &w) in self.pad_face_width_m.iter().enumerate() {
            non_negative(&format!("pad_face_width_m[{i}]"), w)?;
        }
        self.sensor_noise.validate()?;
        self.model_uncertainty.validate()?;
        if let Some(v) = self.min_measured_stability_nm_per_rad
            && !v.is_finite()
        {
            return Err(invalid(
                "safety.min_measured_stability_nm_per_rad",
                format!("must be finite, got {v}"),
            ));
        }
        positive("stall_s", self.stall_s)?;
        positive("stall_progress_rad", self.stall_progress_rad)?;
        if let Some(v) = self.move_timeout_s {
            positive("move_timeout_s", v)?;
        }
        positive("max_joint_speed_rad_per_s", self.max_joint_speed_rad_per_s)?;
        positive("max_contact_speed_m_per_s", self.max_contact_speed_m_per_s)?;
        non_negative("hold_before_retreat_s", self.hold_before_retreat_s)?;
        check::fraction("safety.reachability_friction_reserve", self.reachability_friction_reserve)?;
        if let Some(v) = self.reachability_min_stability_nm_per_rad
            && !v.is_finite()
        {
            return Err(invalid(
                "safety.reachability_min_stability_nm_per_rad",
                format!("must be finite, got {v}"),
            ));
        }
        for (field, v) in [
            ("contact_lost_ticks", self.contact_lost_ticks),
            ("friction_ticks", self.friction_ticks),
            ("mismatch_ticks", self.mismatch_ticks),
            ("mismatch_baseline_ticks", self.mismatch_baseline_ticks),
            ("external_moment_ticks", self.external_moment_ticks),
            ("external_moment_baseline_ticks", self.external_moment_baseline_ticks),
            ("unstable_ticks", self.unstable_ticks),
            ("frozen_ticks", self.frozen_ticks),
            ("sensor_recovery_ticks", self.sensor_recovery_ticks),
            ("solver_failure_ticks", self.solver_failure_ticks),
        ] {
            if !(1..=10_000).contains(&v) {
                return Err(invalid(format!("safety.{field}"), format!("must be in 1..=10000, got {v}")));
            }
        }
        Ok(())
    }

    /// [`SafetyParams::validate`] plus the per-contact list's length for a
    /// limb of `num_contacts` contacts.
    pub fn validate_for(&self, num_contacts: usize) -> Result<(), MpcError> {
        self.validate()?;
        if !self.pad_face_width_m.is_empty() && self.pad_face_width_m.len() != num_contacts {
            return Err(invalid(
                "safety.pad_face_width_m",
                format!(
                    "needs one width per contact ({num_contacts}) or none, got {}",
                    self.pad_face_width_m.len()
                ),
            ));
        }
        if !self.max_normal_force_n.is_empty() && self.max_normal_force_n.len() != num_contacts {
            return Err(invalid(
                "safety.max_normal_force_n",
                format!(
                    "needs one limit per contact ({num_contacts}) or none, got {}",
                    self.max_normal_force_n.len()
                ),
            ));
        }
        Ok(())
    }
}
