"""Exceptions of limb_mpc, one class per family of Rust error variants.

They are declared in the extension (``limb_mpc._core``), so that every error
the Rust code raises is one of them; this module names them for
``from limb_mpc.errors import ConfigError``.

>>> import limb_mpc
>>> issubclass(limb_mpc.ConfigError, limb_mpc.LimbError) and issubclass(limb_mpc.ConfigError, ValueError)
True
"""

from limb_mpc._core import ConfigError, LimbError, ModelError, SimulationError, SolverError

__all__ = ["LimbError", "ConfigError", "ModelError", "SolverError", "SimulationError"]
