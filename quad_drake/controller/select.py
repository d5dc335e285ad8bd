"""Which controller flies the vehicle: the integral backstepping one or a peer.

Every controller here has the ports of IntegralBacksteppingController (state,
reference, yaw_reference, optional reference_jerk_snap -> rotor_speeds,
thrust_and_torques, attitude_reference), so simulation.add_tracking_loop
wires any of them the same way.

- "backstepping": the paper's two-loop integral backstepping (BacksteppingGains).
- "lqr": an LQR about hover on the plant's own linearization (controller.lqr).
- "geometric": Lee, Leok and McClamroch's tracking controller on SO(3)
  (controller.geometric).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from quad_drake.config import ConfigError
from quad_drake.controller.gains import BacksteppingGains
from quad_drake.kinds import CONTROLLER_KINDS
from quad_drake.params import QuadrotorParams

if TYPE_CHECKING:
    from quad_drake.controller.geometric import GeometricConfig
    from quad_drake.controller.lqr import LqrConfig

__all__ = ["CONTROLLER_KINDS", "ControllerChoice"]


@dataclass
class ControllerChoice:
    """A controller kind and its settings (picklable: campaign and envelope workers build it)."""

    kind: str = "backstepping"
    gains: BacksteppingGains = field(default_factory=BacksteppingGains)
    lqr: LqrConfig | None = None  # None: its defaults
    geometric: GeometricConfig | None = None  # None: its defaults

    def validate(self, *, name: str = "controller_kind") -> ControllerChoice:
        """Raises ConfigError naming the bad kind or the chosen controller's bad field."""
        if self.kind not in CONTROLLER_KINDS:
            raise ConfigError(
                f"{name} = {self.kind!r}: valid controllers are {', '.join(CONTROLLER_KINDS)}"
            )
        if self.kind == "lqr" and self.lqr is not None:
            self.lqr.validate(name="lqr")
        elif self.kind == "geometric" and self.geometric is not None:
            self.geometric.validate(name="geometric")
        return self

    @property
    def is_backstepping(self) -> bool:
        return self.kind == "backstepping"

    def build(self, params: QuadrotorParams):
        """A new controller system for the vehicle model ``params``."""
        if self.kind == "lqr":
            from quad_drake.controller.lqr import LqrController

            return LqrController(params, self.lqr)  # None: LqrConfig()
        if self.kind == "geometric":
            from quad_drake.controller.geometric import GeometricController

            return GeometricController(params, self.geometric)  # None: GeometricConfig()
        from quad_drake.controller import IntegralBacksteppingController

        return IntegralBacksteppingController(params, self.gains)
