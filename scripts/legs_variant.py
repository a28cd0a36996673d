"""The `legs` variant: `full` with the neck and head welded to the trunk and the 68 leg muscles.

The neck is welded at the mean pose its joints hold over a running clip (default `cyclic`, the
clip the tracking task and the EMG report use), so the welded neck carries its mass where the
running bird carries it and the tracking reward of the clip replayed stays high; the neck's
52 muscles and their wrapped paths are left out. Writes the entry into SPECS/model.yaml
(`--add-variant specs` updates the project's own) or prints it.

    python scripts/legs_variant.py [--clip cyclic] [--add-variant SPECS]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

VARIANT = "legs"
FIXED_BODIES = ["vertebra*", "head"]


def variant_entry(clip_name: str = "cyclic") -> dict:
    """The model.yaml entry of the legs variant, its neck at ``clip_name``'s mean neck pose."""
    from fnmatch import fnmatch

    from workbench.build import build_model
    from workbench.clips import load_clip

    full, clip = build_model("full"), load_clip(clip_name)
    neck = [index for index, name in enumerate(clip.joint_names)
            if any(fnmatch(full.body(full.joint(name).bodyid[0]).name, pattern)
                   for pattern in FIXED_BODIES)]
    pose = {str(clip.joint_names[i]): round(float(np.mean(clip.qpos[:, i])), 6) for i in neck}
    return {"description": f"full with the neck and head welded to the trunk at their mean pose "
                           f"over the {clip_name} clip and the 68 leg muscles only (for tracking "
                           "and running: half the actions, none of the neck's wrapped paths); "
                           "scripts/legs_variant.py",
            "model_name": "ostrich", "base": "full", "fixed_bodies": FIXED_BODIES,
            "muscle_groups": ["leg"], "fixed_pose_rad": pose}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clip", default="cyclic", help="clip whose mean neck pose is welded")
    parser.add_argument("--add-variant", type=Path, metavar="SPECS",
                        help="write the variant into SPECS/model.yaml")
    args = parser.parse_args()
    entry = variant_entry(args.clip)
    if args.add_variant:
        from workbench.build.hinge_order import write_variant

        write_variant(args.add_variant, VARIANT, entry, "scripts/legs_variant.py --add-variant")
        print(f"wrote variant {VARIANT} into {args.add_variant / 'model.yaml'}")
    else:
        import yaml

        print(yaml.safe_dump({VARIANT: entry}, sort_keys=False, default_flow_style=None))


if __name__ == "__main__":
    main()
