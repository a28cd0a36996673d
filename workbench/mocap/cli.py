"""``ostrich-mocap``: marker files to clips and clip tools.

Subcommands: ``ik`` (marker files → clips by inverse kinematics), ``fill`` (fill a marker
file's gaps), ``train-filler`` (train and evaluate the BLSTM gap filler), ``cyclic``
(a cyclic clip from a clip's middle section), ``virtual-markers`` (markers on an OpenSim
model moved by its motion, for retargeting), ``accelerations`` (per-joint acceleration scales
of the IK's smoothness prior), ``pose-prior`` (the mean and covariance of the leg joints, the
IK's pose prior).
"""

from __future__ import annotations

import dataclasses
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from workbench.build import build_model, load_source
from workbench.clips import clip_bytes, load_clip, published_clips
from workbench.config import ModelOptions, option, parse_config, path_field, run_cli, subcommand_usage
from workbench.errors import WorkbenchError
from workbench.mocap.cyclic import cyclic_clip
from workbench.mocap.fill import SETTINGS_FILE, FillConfig, load_filler
from workbench.mocap.fill_evaluation import (
    FillEvaluation,
    evaluate_filler,
    figure_png,
    held_out_clips,
    summaries,
)
from workbench.mocap.from_markers import blstm_rmse, filled_markers
from workbench.mocap.ik_command import UP_CHOICES, ik_command
from workbench.mocap.ik_priors import joint_acceleration_scales, leg_pose_prior
from workbench.mocap.marker_files import marker_csv_text, read_marker_file
from workbench.mocap.markers import load_markers
from workbench.mocap.virtual_markers import osim_virtual_markers
from workbench.outputs import FORCE_HELP, check_new_output, replace_directory, write_files_atomically


@dataclass
class CyclicConfig(ModelOptions):
    """What ``ostrich-mocap cyclic`` reads and writes."""

    clip: str = option("source clip name (see workbench.mocap.list_clips())", "", required=True)
    frames: str = option("the section START:STOP (frame numbers; STOP is the frame after the "
                         "section, where the next repeat begins)", "")
    repeats: int = option("how many times the section is repeated", 4)
    blend: int = option("frames on each side of a join replaced by a smooth (C1) curve", 4)
    name: str = option("name of the new clip (default: CLIP_cyclic)", "")
    model: str = option("model whose clips these are (clips/<model>/); another model than the "
                        "ostrich also needs --tables and --specs", "ostrich")
    variant: str = option("the model's variant the clip is of (e.g. flexion-first; default: "
                          "the ostrich's full, another model's first)", "")
    out_file: Path | None = path_field("clip file to write (.npz)", required=True)
    force: bool = option(FORCE_HELP, False)


def _clip_model(config: CyclicConfig):
    """The model whose clips ``config.model`` names: the project's ostrich, or the one that
    ``config.tables`` and ``config.specs`` describe (its first variant)."""
    if (config.tables is None) != (config.specs is None):
        raise WorkbenchError("give --tables and --specs together (another model), or neither")
    if config.tables is None:
        if config.model != "ostrich":
            raise WorkbenchError(f"--model {config.model}: clips of another model than the ostrich "
                                 "need that model's --tables and --specs")
        return build_model(config.variant or "full")
    source = load_source(config.tables, config.specs)
    return build_model(config.variant or next(iter(source.variants)), source)


def _cyclic(argv: list[str]) -> int:
    config = parse_config(CyclicConfig, argv, "ostrich-mocap cyclic",
                          "A cyclic clip from a clip's middle section, repeated and joined "
                          "smoothly.")

    def main():
        check_new_output(config.out_file, option="--out-file", force=config.force)
        try:
            start, stop = (int(part) for part in config.frames.split(":"))
        except ValueError:
            raise WorkbenchError(f"--frames must be START:STOP (two frame numbers), got "
                                 f"{config.frames!r}") from None
        model = _clip_model(config)
        source = load_clip(config.clip, config.model)
        if source.qpos.shape[1] != model.nq:
            raise WorkbenchError(f"clip {config.clip} has {source.qpos.shape[1]} joint positions per "
                                 f"frame, the model {model.nq}: give the clip's model with --tables "
                                 "and --specs")
        clip, joins = cyclic_clip(model, source, start, stop, config.repeats, config.blend,
                                  config.name or None)
        write_files_atomically({Path(config.out_file): clip_bytes(clip)})
        print(f"{clip.name}: {clip.frames} frames ({clip.duration_s:.2f} s) from {config.clip} "
              f"{start}:{stop} x {config.repeats}; join mismatch before smoothing "
              f"{joins.position_mismatch:.4f} (m or rad), {joins.velocity_mismatch:.3f} per s; "
              f"acceleration at the joins {joins.joined_acceleration_ratio:.2f} x the largest "
              f"elsewhere; wrote {config.out_file}")

    return run_cli(main)


@dataclass
class FillCommand:
    """What ``ostrich-mocap fill`` reads and writes."""

    file: Path | None = path_field("marker file (.c3d, .trc, .csv)", required=True)
    fill: str = option("gap filling: linear, cubic, or a trained filler's folder (ostrich-mocap "
                       "train-filler; it fills at the rate it was trained at), as in "
                       "ostrich-mocap ik", "cubic")
    up: UP_CHOICES = option("the file's vertical axis (default: TRC y, C3D and CSV z)", "")
    out_file: Path | None = path_field("marker CSV to write (m, z up)", required=True)
    force: bool = option(FORCE_HELP, False)


def _fill(argv: list[str]) -> int:
    config = parse_config(FillCommand, argv, "ostrich-mocap fill",
                          "Fill the gaps of a marker file; writes the markers CSV format.")

    def main():
        check_new_output(config.out_file, option="--out-file", force=config.force)
        data = read_marker_file(config.file, config.up or None)
        filled = filled_markers(data.positions, config.fill, data.names)
        write_files_atomically({Path(config.out_file): marker_csv_text(
            dataclasses.replace(data, positions=filled))})
        before, after = (float(np.isnan(p[..., 0]).mean()) for p in (data.positions, filled))
        print(f"{data.frames} frames of {len(data.names)} markers: {before:.1%} missing before, "
              f"{after:.1%} after; wrote {config.out_file}")

    return run_cli(main)


@dataclass
class TrainFillerCommand:
    """What ``ostrich-mocap train-filler`` writes."""

    steps: int = option("training steps (batches of 16 segments of 100 frames)", 4000)
    hidden: int = option("units per direction in each of the two LSTM layers", 128)
    held_out: int = option("clips kept out of training for the evaluation", 7)
    seed: int = option("seed of the held-out choice, the masks and the first network "
                       "(network k of an ensemble: seed + k)", 0)
    networks: int = option("networks to train; filling averages them (an ensemble)", 1)
    members_from: Path | None = path_field(
        "a trained filler folder whose networks join the ensemble (trained with the same "
        "--seed and --held-out: its errors.csv must name the same held-out clips)")
    continue_from: Path | None = path_field(
        "a trained filler folder whose networks the new ones start from (same --seed, "
        "--held-out and --hidden); --steps more steps are trained")
    learning_rate: float = option("initial step size of Adam (it decays, cosine, to a twentieth of it)",
                                  2e-3)
    mirror_probability: float = option("share of training segments mirrored left for right "
                                       "(r_ and l_ markers swapped, lateral axis reversed)", 0.0)
    out: Path | None = path_field("new folder: filler.pt, filler.json (and filler_1.pt ... "
                                  "for an ensemble), errors.csv, by_marker.csv, by_gap.csv, "
                                  "fill_errors.png", required=True)
    force: bool = option(FORCE_HELP, False)


def _ensemble_members(folder: Path | None, held_out: list[str], markers,
                      option_name: str = "--members-from") -> list:
    """The networks of ``folder``, checked against this run's held-out clips and markers."""
    if folder is None:
        return []
    filler = load_filler(folder)
    if tuple(filler.names) != tuple(markers.name):
        raise WorkbenchError(f"{option_name} {folder}: trained on other markers than the table's")
    errors = Path(folder) / "errors.csv"
    if not errors.is_file():
        raise WorkbenchError(f"{option_name} {folder}: no errors.csv to name its held-out clips")
    if sorted(pd.read_csv(errors, dtype={"clip": str})["clip"].unique()) != held_out:
        raise WorkbenchError(f"{option_name} {folder}: its networks were not trained with these "
                             f"held-out clips ({', '.join(held_out)}); give its --seed and --held-out")
    return list(getattr(filler, "members", [filler]))


def _with_held_out_rmse(settings: bytes, errors: pd.DataFrame) -> bytes:
    """The filler's settings file with its RMS error on the held-out samples (m), which the IK
    takes as the filled samples' noise (``from_markers.held_out_rmse``)."""
    values = json.loads(settings)
    values["held_out_rmse_m"] = blstm_rmse(errors)
    return json.dumps(values, indent=1).encode()


def _train_filler(argv: list[str]) -> int:
    config = parse_config(TrainFillerCommand, argv, "ostrich-mocap train-filler",
                          "Train the BLSTM marker gap filler on the project's clips and "
                          "evaluate it on held-out clips against linear and cubic splines.")

    def main():
        if config.networks < (0 if config.members_from else 1):
            raise WorkbenchError("--networks must be at least 1 (0 only with --members-from)")
        if not 0.0 <= config.mirror_probability <= 1.0:
            raise WorkbenchError(f"--mirror-probability must be within 0 and 1, got "
                                 f"{config.mirror_probability}")
        check_new_output(config.out, directory=True, force=config.force)
        clips = {n: load_clip(n) for n in published_clips()}
        setup = FillEvaluation(config.held_out, seed=config.seed, networks=config.networks,
                               fill=FillConfig(hidden=config.hidden, steps=config.steps,
                                               seed=config.seed,
                                               learning_rate=config.learning_rate,
                                               mirror_probability=config.mirror_probability))
        markers = load_markers()
        held_out = held_out_clips(clips, setup)
        members = _ensemble_members(config.members_from, held_out, markers)
        starts = _ensemble_members(config.continue_from, held_out, markers, "--continue-from")
        with tqdm(total=config.steps * setup.networks, desc="training the gap filler") as bar:
            filler, errors = evaluate_filler(build_model("full"), markers, clips, setup,
                                             bar.update, members, starts)
        by_marker, by_gap = summaries(errors)
        files = {config.out / name: content for name, content in filler.files().items()}
        files[config.out / SETTINGS_FILE] = _with_held_out_rmse(files[config.out / SETTINGS_FILE],
                                                                errors)
        files[config.out / "errors.csv"] = errors.to_csv(index=False, float_format="%.5g")
        files[config.out / "by_marker.csv"] = by_marker.to_csv(float_format="%.5g")
        files[config.out / "by_gap.csv"] = by_gap.to_csv(float_format="%.5g")
        files[config.out / "fill_errors.png"] = figure_png(errors)
        replace_directory(config.out, files, "filler.json", force=config.force)
        print("RMS error on hidden samples (mm) by gap length:")
        print((by_gap * 1000).round(1).to_string())
        print(f"wrote {config.out}")

    return run_cli(main)


@dataclass
class VirtualMarkersCommand:
    """What ``ostrich-mocap virtual-markers`` reads and writes."""

    model: Path | None = path_field("OpenSim model (.osim)", required=True)
    motion: Path | None = path_field("OpenSim motion of that model (.mot)", required=True)
    placements: Path | None = path_field("where each marker sits on the model's bodies (name, "
                                         "body, pos_x_m, pos_y_m, pos_z_m, basis)", required=True)
    out_file: Path | None = path_field("marker CSV to write (m, z up)", required=True)
    force: bool = option(FORCE_HELP, False)


def _virtual_markers(argv: list[str]) -> int:
    config = parse_config(VirtualMarkersCommand, argv, "ostrich-mocap virtual-markers",
                          "Markers fixed on an OpenSim model's bodies, moved by a motion and "
                          "located by OpenSim, as a marker CSV for ostrich-mocap ik.")

    def main():
        check_new_output(config.out_file, option="--out-file", force=config.force)
        data, notes = osim_virtual_markers(config.model, config.motion,
                                           load_markers(config.placements))
        for note in notes:
            print(note, file=sys.stderr)
        write_files_atomically({Path(config.out_file): marker_csv_text(data)})
        print(f"{len(data.names)} markers over {data.frames} frames at {data.rate_hz:.0f} Hz; "
              f"wrote {config.out_file}")

    return run_cli(main)


@dataclass
class AccelerationsCommand:
    """What ``ostrich-mocap accelerations`` reads and writes."""

    exclude: str = option("clips left out (comma-separated), e.g. those kept for evaluation", "")
    percentile: float = option("percentile of each joint's absolute acceleration", 99.0)
    out_file: Path | None = path_field("joint-accelerations CSV to write", required=True)
    force: bool = option(FORCE_HELP, False)


@dataclass
class PosePriorCommand:
    """What ``ostrich-mocap pose-prior`` reads and writes."""

    exclude: str = option("clips left out (comma-separated), e.g. those kept for evaluation", "")
    out_file: Path | None = path_field("pose-prior CSV to write", required=True)
    force: bool = option(FORCE_HELP, False)


def _table_from_clips(config, make_table, what: str) -> None:
    """Write ``make_table(model, clips)`` over the published clips less ``config.exclude``."""
    check_new_output(config.out_file, option="--out-file", force=config.force)
    left_out = {n for n in config.exclude.split(",") if n}
    unknown = left_out - set(published_clips())
    if unknown:
        raise WorkbenchError(f"--exclude names clips that are not published clips: "
                             f"{', '.join(sorted(unknown))}")
    names = [n for n in published_clips() if n not in left_out]
    table = make_table(build_model("full"), [load_clip(n) for n in names])
    write_files_atomically({Path(config.out_file): table.to_csv(index=False,
                                                                float_format="%.8g")})
    print(f"{what} of {len(table)} joints from {len(names)} clips; wrote {config.out_file}")


def _accelerations(argv: list[str]) -> int:
    config = parse_config(AccelerationsCommand, argv, "ostrich-mocap accelerations",
                          "Per-joint acceleration scales for the IK's smoothness prior, from "
                          "the published motion-capture clips.")

    def main():
        _table_from_clips(config, lambda model, clips: joint_acceleration_scales(
            model, clips, config.percentile), "acceleration scales")

    return run_cli(main)


def _pose_prior(argv: list[str]) -> int:
    config = parse_config(PosePriorCommand, argv, "ostrich-mocap pose-prior",
                          "The legs' pose prior for the IK (mean and covariance of the leg "
                          "joints), from the published motion-capture clips.")

    def main():
        _table_from_clips(config, leg_pose_prior, "pose prior")

    return run_cli(main)


COMMANDS = {"ik": ik_command, "fill": _fill, "train-filler": _train_filler, "cyclic": _cyclic,
            "virtual-markers": _virtual_markers, "accelerations": _accelerations,
            "pose-prior": _pose_prior}


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in COMMANDS:
        return COMMANDS[argv[0]](argv[1:])
    return subcommand_usage(argv, f"usage: ostrich-mocap {{{','.join(COMMANDS)}}} ... (see "
                                  "ostrich-mocap COMMAND --help)")
