"""Stage 3: control tasks on the built models (dm_control and Gymnasium).

``load(domain, task, task_kwargs)`` gives a dm_control Environment; importing
this package also registers the Gymnasium environments
(``workbench/OstrichRun-v0``, ``workbench/OstrichRunTorque-v0``,
``workbench/OstrichNeckReach-v0``).
"""

from workbench.control.actions import to_controls
from workbench.control.environment import SafeEnvironment, UnstableTimeStep, is_unstable
from workbench.control.gym import DmControlEnv, register
from workbench.control.physics import OstrichPhysics
from workbench.control.suite import DOMAINS, load, registered

register()

__all__ = ["to_controls", "SafeEnvironment", "UnstableTimeStep", "is_unstable", "DmControlEnv",
           "register", "OstrichPhysics", "DOMAINS", "load", "registered"]
