"""State estimation (docs/equations.md §15): what the vehicle knows of its state from the
sensors it carries (quad_drake.sensors)."""

from quad_drake.estimation.config import EstimatorConfig
from quad_drake.estimation.ekf import ERROR_STATE_NAMES, ESTIMATE_NAMES, ErrorStateEkf

__all__ = ["EstimatorConfig", "ErrorStateEkf", "ESTIMATE_NAMES", "ERROR_STATE_NAMES"]
