"""Stage 1: the ostrich model built from editable tables.

``build_model(variant)`` gives a compiled ``mujoco.MjModel`` from the
project's ``muscle_tables/`` and ``specs/`` (or a :class:`ModelSource` you
loaded and edited); ``run(BuildConfig)`` is what ``ostrich-build`` calls.
"""

from workbench.build.builder import MUSCLE_CTRLRANGE, build_model, build_spec
from workbench.build.fidelity import FidelityReport, compare_models, random_poses
from workbench.build.importer import ImportedModel, UnsupportedModelError, import_mjcf
from workbench.build.render import RenderError, render_image, write_png
from workbench.build.source import ModelSource, check, load_source
from workbench.build.stage import BuildConfig, BuildResult, ImportConfig, run, run_import
from workbench.build.writer import write_import, write_model
from workbench.errors import TableError

__all__ = [
    "MUSCLE_CTRLRANGE", "build_model", "build_spec", "FidelityReport", "compare_models",
    "random_poses", "ImportedModel", "UnsupportedModelError", "import_mjcf", "RenderError",
    "render_image", "write_png", "ModelSource", "check", "load_source", "BuildConfig",
    "BuildResult", "ImportConfig", "run", "run_import", "TableError", "write_import", "write_model",
]
