"""Re-create clips/ostrich/*.npz from the published OstrichRL clips (MIT).

Run from the repository root with the shared data beside it:
    .venv/bin/python scripts/import_published_clips.py [PATH_TO_ostrichrl/mocap/ostrich]
The clips were made for the published full model, whose joints and body order
the built ``full`` model shares (checked by the fidelity comparison).
"""

import sys
from pathlib import Path

from workbench.build import build_model
from workbench.mocap import import_ostrichrl_clips

ROOT = Path(__file__).resolve().parents[1]
source = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT.parent / "shared/reference/ostrichrl/mocap/ostrich"
names = import_ostrichrl_clips(source, build_model("full"), ROOT / "clips" / "ostrich")
print(f"wrote {len(names)} clips to clips/ostrich/: {', '.join(names)}")
