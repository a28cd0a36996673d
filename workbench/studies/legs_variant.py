"""The `legs` variant: `full` with the neck and head welded to the trunk and the 68 leg muscles.

The neck is welded at the mean pose its joints hold over a running clip (default `cyclic`, the
clip the tracking task and the EMG report use), so the welded neck carries its mass where the
running bird carries it and the tracking reward of the clip replayed stays high; the neck's
52 muscles and their wrapped paths are left out. Writes the entry into SPECS/model.yaml
(`--add-variant specs` updates the project's own) or legs_variant.yaml.

Run: ostrich-study legs-variant --add-variant specs (the project's own), or --out FOLDER
(legs_variant.yaml, the entry alone).
"""

from __future__ import annotations

from dataclasses import dataclass
from fnmatch import fnmatch
from pathlib import Path

import numpy as np
import yaml

from workbench.build import build_model
from workbench.build.hinge_order import write_variant
from workbench.clips import load_clip
from workbench.config import option, path_field
from workbench.studies.output import StudyOutput

VARIANT = "legs"
FIXED_BODIES = ["vertebra*", "head"]


@dataclass
class LegsVariantConfig:
    clip: str = option("clip whose mean neck pose is welded", "cyclic")
    add_variant: Path | None = path_field("write the variant into SPECS/model.yaml (e.g. the "
                                          "project's specs) and stop")


def variant_entry(clip_name: str = "cyclic") -> dict:
    """The model.yaml entry of the legs variant, its neck at ``clip_name``'s mean neck pose."""
    full, clip = build_model("full"), load_clip(clip_name)
    neck = [index for index, name in enumerate(clip.joint_names)
            if any(fnmatch(full.body(full.joint(name).bodyid[0]).name, pattern)
                   for pattern in FIXED_BODIES)]
    pose = {str(clip.joint_names[i]): round(float(np.mean(clip.qpos[:, i])), 6) for i in neck}
    return {"description": f"full with the neck and head welded to the trunk at their mean pose "
                           f"over the {clip_name} clip and the 68 leg muscles only (for tracking "
                           "and running: half the actions, none of the neck's wrapped paths); "
                           "ostrich-study legs-variant",
            "model_name": "ostrich", "base": "full", "fixed_bodies": FIXED_BODIES,
            "muscle_groups": ["leg"], "fixed_pose_rad": pose}


def run(config: LegsVariantConfig) -> StudyOutput:
    """legs_variant.yaml: the entry (module docstring)."""
    text = yaml.safe_dump({VARIANT: variant_entry(config.clip)}, sort_keys=False,
                          default_flow_style=None)
    return StudyOutput({"legs_variant.yaml": text}, text)


def add_to_specs(config: LegsVariantConfig) -> str:
    """Write the variant into ``config.add_variant``/model.yaml; what was written, in words."""
    write_variant(config.add_variant, VARIANT, variant_entry(config.clip),
                  "ostrich-study legs-variant --add-variant")
    return f"wrote variant {VARIANT} into {Path(config.add_variant) / 'model.yaml'}"
