"""Exceptions of limb_mpc, one class per family of Rust error variants."""


class LimbError(Exception):
    """Base class of every limb_mpc error."""


class ConfigError(LimbError, ValueError):
    """Bad input: an unknown key, a value out of range, a NaN, a wrong shape."""


class ModelError(LimbError):
    """The limb model failed: a singular linear model, an equilibrium that
    does not converge, a configuration with no normal-only support."""


class SolverError(LimbError):
    """The controller's QP could not be solved (raised only when the
    controller was built with ``raise_on_failure=True``; otherwise the step
    is a safe zero step with ``status == "zero_step"``)."""


class SimulationError(LimbError):
    """The physics world or a trial failed."""


__all__ = ["LimbError", "ConfigError", "ModelError", "SolverError", "SimulationError"]
