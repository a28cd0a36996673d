"""Re-create clips/cassie/*.npz from the published OstrichRL Cassie clips (MIT).

Run from the repository root with the shared data beside it:
    .venv/bin/python scripts/import_published_cassie_clips.py [PATH_TO_ostrichrl/mocap/cassie]
The published clips were recorded with Cassie's root 0.27 m lower than in the published
cassie.xml (vendored in models/cassie/), so the root slides are aligned to the stored body
positions (``align_root``); the offset and the remaining error are printed.
"""

import sys
from pathlib import Path

import mujoco

from workbench.clips import root_offset
from workbench.mocap import import_ostrichrl_clips, load_clip

ROOT = Path(__file__).resolve().parents[1]
source = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared/reference/ostrichrl/mocap/cassie"
model = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "cassie" / "cassie.xml"))
names = import_ostrichrl_clips(source, model, ROOT / "clips" / "cassie", align_root=True)
worst = max(root_offset(model, load_clip(n, "cassie"))[1] for n in names)
print(f"wrote {len(names)} clips to clips/cassie/; after alignment the largest body position "
      f"error is {worst * 1000:.1f} mm")
