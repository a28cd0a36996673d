"""``ostrich-mocap ik``: marker files to clips of the ostrich by batched inverse kinematics
(``workbench.mocap.from_markers``)."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from tqdm.auto import tqdm

from workbench.build import build_model
from workbench.clips import clip_bytes
from workbench.config import option, parse_config, path_field, run_cli
from workbench.errors import WorkbenchError
from workbench.mocap.from_markers import MarkersToClips, marker_errors_png, markers_to_clips
from workbench.mocap.ik import IKConfig
from workbench.mocap.ik_priors import load_joint_accelerations, load_pose_prior
from workbench.mocap.markers import check_marker_bodies, load_markers
from workbench.outputs import FORCE_HELP, check_new_output, replace_directory

UP_CHOICES = Literal["", "y", "z"]


@dataclass
class IKCommand:
    """What ``ostrich-mocap ik`` reads and writes."""

    files: list[str] = option("marker files (.c3d, .trc, .csv) of one bird and marker placement: "
                              "fitted together, sharing the marker offsets", [], required=True)
    markers: Path | None = path_field("markers table (name, body, pos_x_m, pos_y_m, pos_z_m, "
                                      "basis; default: specs/markers.csv)")
    up: UP_CHOICES = option("the files' vertical axis (default: TRC y, C3D and CSV z)", "")
    scale: bool = option("scale each file's markers to the model's leg length", True)
    ground: bool = option("move each clip vertically so that its feet's lowest point over the "
                          "clip touches the floor", True)
    fill: str = option("gap filling before the fit: none, linear, cubic, or a trained filler's "
                       "folder (ostrich-mocap train-filler)", "none")
    rate_hz: float = option("rate of the clips written (Hz)", 40.0)
    iterations: int = option("Levenberg-Marquardt steps of the fit", 40)
    floor_noise_m: float = option("the feet may not sink below each clip's floor: a geom that "
                                  "does costs as a marker this noisy that far off (m; 0: no "
                                  "floor, e.g. uneven ground)", 0.005)
    joint_accelerations: Path | None = path_field("per-joint acceleration scales of the "
                                                  "smoothness prior (joint, acceleration_per_s2; "
                                                  "default: specs/joint_accelerations.csv)")
    pose_prior: Path | None = path_field("the legs' pose prior (mean_rad and cov_<joint>_rad2 "
                                         "per joint; default: specs/leg_pose_prior.csv)")
    pose_prior_weight: float = option("the pose prior's precision is multiplied by this (1: "
                                      "the recorded clips' spread; 0: no pose prior)", 0.3)
    variant: str = option("model variant the clips are fitted to, a name in specs/model.yaml "
                          "(e.g. flexion-first); the default pose prior, learnt on full's "
                          "joints, is used only for full", "full")
    out: Path | None = path_field("new folder for the clips (NAME.npz per file), report.csv, "
                                  "offsets.csv, marker_errors.csv and .png", required=True)
    force: bool = option(FORCE_HELP, False)


def ik_command(argv: list[str]) -> int:
    config = parse_config(IKCommand, argv, "ostrich-mocap ik",
                          "Marker files to clips of the ostrich (--variant) by batched inverse "
                          "kinematics.")

    def main():
        _check_weights(config)
        check_new_output(config.out, directory=True, force=config.force)
        model = build_model(config.variant)
        markers = load_markers(config.markers)
        check_marker_bodies(model, markers, config.markers, config.variant)
        setup = MarkersToClips(config.rate_hz, config.scale, config.fill, config.up or None,
                               config.ground, _ik_config(config))
        with tqdm(total=config.iterations, desc="inverse kinematics") as bar:
            result = markers_to_clips(model, config.files, markers, setup, bar.update)
        for note in result.notes:
            print(note, file=sys.stderr)
        replace_directory(config.out, _output_files(config.out, markers, result), "report.csv",
                          force=config.force)
        print(result.report.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        print(f"wrote {len(result.clips)} clip(s) to {config.out}")

    return run_cli(main)


def _check_weights(config: IKCommand) -> None:
    for name, value in (("--floor-noise-m", config.floor_noise_m),
                        ("--pose-prior-weight", config.pose_prior_weight)):
        if not (math.isfinite(value) and value >= 0):
            raise WorkbenchError(f"{name} must be 0 or a positive number, got {value}")


def _ik_config(config: IKCommand) -> IKConfig:
    """The solver's settings; the pose prior applies by default on the full bird only."""
    prior = config.pose_prior_weight > 0 and (config.pose_prior or config.variant == "full")
    return IKConfig(iterations=config.iterations, floor_noise_m=config.floor_noise_m,
                    joint_accelerations=load_joint_accelerations(config.joint_accelerations),
                    pose_prior=load_pose_prior(config.pose_prior) if prior else None,
                    pose_prior_weight=config.pose_prior_weight)


def _output_files(out: Path, markers, result) -> dict[Path, bytes | str]:
    """The clips, the report, the fitted marker offsets and the marker errors (table, plot)."""
    offsets = markers[["name", "body"]].assign(pos_x_m=result.offsets[:, 0],
                                               pos_y_m=result.offsets[:, 1],
                                               pos_z_m=result.offsets[:, 2],
                                               basis="fitted by ostrich-mocap ik")
    files = {out / f"{clip.name}.npz": clip_bytes(clip) for clip in result.clips}
    files[out / "report.csv"] = result.report.to_csv(index=False, float_format="%.5g")
    files[out / "offsets.csv"] = offsets.to_csv(index=False, float_format="%.6f")
    files[out / "marker_errors.csv"] = result.marker_errors.to_csv(index=False,
                                                                  float_format="%.5g")
    files[out / "marker_errors.png"] = marker_errors_png(result.marker_errors)
    return files
