"""Stage 2: muscle length ranges, muscle ranges from architecture, moment arms.

``run(CalibrateConfig(...))`` samples joint poses uniformly within their
limits (the OstrichRL paper's method), refines each muscle's shortest and
longest length with L-BFGS-B on MuJoCo's tendon Jacobian, and returns a
:class:`CalibrationResult`; ``write_outputs`` writes its CSVs, figures and
HTML report; ``write_back`` puts the ranges into ``muscles.csv``.
"""

from workbench.calibrate.anatomy import MuscleJoints, crossed_joints, muscle_joints
from workbench.calibrate.architecture import ArchitectureRange, range_from_architecture
from workbench.calibrate.builtin import BuiltinRange, builtin_length_range
from workbench.calibrate.lengths import LengthModel, refine, sample_extremes
from workbench.calibrate.moment_arms import moment_arm_curves
from workbench.calibrate.report import write_outputs
from workbench.calibrate.stage import CalibrateConfig, CalibrationResult, run
from workbench.calibrate.writeback import table_updates, write_back

__all__ = [
    "MuscleJoints", "crossed_joints", "muscle_joints", "ArchitectureRange",
    "range_from_architecture", "BuiltinRange", "builtin_length_range", "LengthModel", "refine",
    "sample_extremes", "moment_arm_curves", "write_outputs", "CalibrateConfig",
    "CalibrationResult", "run", "table_updates", "write_back",
]
