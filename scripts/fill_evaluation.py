"""Marker gap filling on held-out clips: the BLSTM against linear and cubic-spline interpolation.

Markers of every published clip by forward kinematics (the 14-marker set); 7 clips held out
(seeded); the BLSTM trained on the rest; on each held-out clip 20 % of the samples hidden in
runs of ~0.1 s; RMS error on the hidden samples per method, per marker and per gap length.

Run: python scripts/fill_evaluation.py --steps 1500 --out reports/mocap_fill/errors.csv
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd


def _gap_lengths(mask: np.ndarray) -> np.ndarray:
    """For each hidden sample, the length of the run of hidden frames it belongs to."""
    lengths = np.zeros(mask.shape, dtype=int)
    for marker in range(mask.shape[1]):
        frame = 0
        while frame < len(mask):
            if mask[frame, marker]:
                end = frame
                while end < len(mask) and mask[end, marker]:
                    end += 1
                lengths[frame:end, marker] = end - frame
                frame = end
            else:
                frame += 1
    return lengths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    from workbench.build import build_model
    from workbench.mocap.clips import list_clips, load_clip
    from workbench.mocap.fill import FillConfig, GapFiller
    from workbench.mocap.markers import fill_gaps, load_markers, marker_positions, occlusion_mask
    from workbench.outputs import write_files_atomically

    model, markers = build_model("full"), load_markers()
    names = [n for n in list_clips() if n != "cyclic"]
    test = set(np.random.default_rng(0).choice(names, 7, replace=False))
    tracks = {n: marker_positions(model, load_clip(n).qpos, markers) for n in names}
    filler = GapFiller(len(markers), FillConfig(steps=args.steps)).train(
        [tracks[n] for n in names if n not in test])
    rows = []
    for index, name in enumerate(sorted(test)):
        truth = tracks[name]
        mask = occlusion_mask(len(truth), len(markers), 0.2, np.random.default_rng(100 + index), 4)
        observed = truth.copy()
        observed[mask] = np.nan
        gaps = _gap_lengths(mask)
        for method, filled in (("blstm", filler.fill(observed)),
                               ("linear", fill_gaps(observed, "linear")),
                               ("cubic", fill_gaps(observed, "cubic"))):
            error = np.linalg.norm(filled - truth, axis=-1)
            for frame, marker in zip(*np.nonzero(mask)):
                rows.append({"clip": name, "method": method, "marker": markers.name[marker],
                             "gap_frames": int(gaps[frame, marker]),
                             "error_m": float(error[frame, marker])})
    table = pd.DataFrame(rows)
    write_files_atomically({args.out: table.to_csv(index=False, float_format="%.5g")})
    rms = table.groupby("method").error_m.apply(lambda e: float(np.sqrt((e ** 2).mean())))
    print("RMS error on hidden samples (m):", rms.round(4).to_dict(), "held out:", sorted(test))


if __name__ == "__main__":
    main()
