"""Categorical (C51) value distributions: atoms, projection of the target, expectations."""

from __future__ import annotations

import torch

from workbench.errors import WorkbenchError


def atoms(v_min: float, v_max: float, count: int) -> torch.Tensor:
    """``count`` evenly spaced return values from ``v_min`` to ``v_max``."""
    if count < 2 or not v_max > v_min:
        raise WorkbenchError(f"need at least 2 atoms and v_max > v_min, got {count}, [{v_min}, {v_max}]")
    return torch.linspace(v_min, v_max, count)


def project(probabilities: torch.Tensor, rewards: torch.Tensor, discounts: torch.Tensor,
            support: torch.Tensor) -> torch.Tensor:
    """Project the distribution of ``rewards + discounts * Z`` back onto ``support``.

    ``probabilities`` (B, A) of Z on ``support`` (A,); ``rewards`` and
    ``discounts`` (B,), the discount already including gamma^n and 0 at a
    terminal state. Each shifted atom, clipped to the support, shares its mass
    between its two neighbouring atoms in proportion to closeness (the
    projection of Bellemare et al. 2017).
    """
    v_min, v_max = support[0], support[-1]
    spacing = (v_max - v_min) / (support.numel() - 1)
    shifted = (rewards[:, None] + discounts[:, None] * support[None, :]).clamp(v_min, v_max)
    # weight[b, i, j]: share of shifted atom j that lands on atom i.
    weight = (1.0 - (shifted[:, None, :] - support[None, :, None]).abs() / spacing).clamp(0.0, 1.0)
    return (weight * probabilities[:, None, :]).sum(dim=2)


def expectation(probabilities: torch.Tensor, support: torch.Tensor) -> torch.Tensor:
    """Mean return of each distribution, (B,)."""
    return (probabilities * support).sum(dim=-1)
