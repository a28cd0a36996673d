"""Moved to :mod:`workbench.gait` (below the stages, which several of them use); this name
keeps old imports working for one release."""

from workbench.gait import *  # noqa: F401,F403
from workbench.gait import NoStrideError, Strides  # noqa: F401  (explicit for type checkers)
