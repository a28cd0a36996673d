"""MuJoCo's muscle ``range`` from OpenSim architecture and a length range.

The paper's equations, with L0 the optimal fibre length, LT the tendon slack
length and [LRmin, LRmax] the muscle-tendon length range:

    Rmin = (LRmin - LT) / L0_eff,   Rmax = (LRmax - LT) / L0_eff

MuJoCo's muscle has no pennation, so the fibre length along the line of
action is used: L0_eff = L0 * cos(alpha), alpha the pennation angle at L0.
This keeps the muscle-tendon unit's total length at optimal fibre length
equal in both models (LT + L0 cos alpha). Muscles without architecture keep
their table ``range``; MuJoCo then derives L0 and LT from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

PLAUSIBLE = (0.5, 1.6)
"""Operating range, in units of L0, outside which a muscle is flagged."""


@dataclass
class ArchitectureRange:
    muscle: str
    range_lo: float
    range_hi: float
    effective_fiber_length_m: float
    problems: list[str]


def range_from_architecture(muscle: str, min_length_m: float, max_length_m: float,
                            optimal_fiber_length_m: float, tendon_slack_length_m: float,
                            pennation_angle_rad: float) -> ArchitectureRange | None:
    """MuJoCo ``range`` for one muscle, or None when its architecture is not given."""
    values = (optimal_fiber_length_m, tendon_slack_length_m, pennation_angle_rad)
    if any(v is None or math.isnan(v) for v in values):
        return None
    effective = optimal_fiber_length_m * math.cos(pennation_angle_rad)
    problems = []
    if effective <= 0:
        return ArchitectureRange(muscle, math.nan, math.nan, effective,
                                 [f"{muscle}: effective fibre length L0·cos(α) = {effective:.4g} m "
                                  "is not positive"])
    low = (min_length_m - tendon_slack_length_m) / effective
    high = (max_length_m - tendon_slack_length_m) / effective
    if min_length_m - tendon_slack_length_m < 0:
        problems.append(f"{muscle}: the tendon slack length ({tendon_slack_length_m:.4f} m) exceeds "
                        f"the shortest muscle-tendon length ({min_length_m:.4f} m): negative fibre length")
    if low < PLAUSIBLE[0] or high > PLAUSIBLE[1]:
        problems.append(f"{muscle}: operating range {low:.2f}–{high:.2f} L0 lies outside the "
                        f"plausible {PLAUSIBLE[0]}–{PLAUSIBLE[1]} L0")
    return ArchitectureRange(muscle, low, high, effective, problems)
