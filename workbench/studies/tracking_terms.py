"""Where a tracking episode loses its reward: each body's term of the tracking reward's exponent,
step by step, from a rollout record.

The tracking reward (``workbench.control.tracking``) is exp(-sum_b c_b), c_b = 0.2 |p_ref - p|
+ 0.1 theta for each of the clip's bodies b (m, rad); the episode ends when the reward falls
below 0.01, i.e. when the summed exponent passes 4.6. From a record of ``ostrich-rollout
--task ostrich/mocap_tracking --mode test --record FILE`` (test mode: from frame 0, so the clip
frame of each step is its time over the clip's timestep) the study puts each recorded joint
state into the model (MuJoCo's ``mj_kinematics``), recomputes the terms against the clip and
sums them by body group: ``feet`` (tarsometatarsi and pedes), ``legs`` (femora, tibiotarsi),
``neck`` (vertebrae and head) and ``wings``. ``terms.csv``: per step the recomputed tracking
reward beside the recorded one (equal when the task charged no residual or effort cost), each
group's exponent and each body's term; ``terms.png``: the groups' exponents stacked over
time, with the termination level. Any source of records works: a trained policy, ``--policy
zero --feedforward FILE`` (a static-optimisation solution played open-loop), random actions.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pandas as pd

from workbench.build import build_model
from workbench.clips import clip_of_fewer_joints, load_clip
from workbench.config import option, path_field
from workbench.control.tracking import MocapTracking, tracking_terms
from workbench.errors import WorkbenchError
from workbench.figures import png_bytes
from workbench.npz_files import read_npz
from workbench.studies.output import StudyOutput, csv_text

GROUPS = {"feet": ("tarsometatarsus", "pes"), "legs": ("femur", "tibiotarsus"),
          "neck": ("vertebra", "head"), "wings": ("humerus", "radius")}
"""Body groups by the name parts of their bodies (the first group a name matches)."""
END_EXPONENT = float(-np.log(MocapTracking.min_reward))


@dataclass
class TrackingTermsConfig:
    record: Path | None = path_field("rollout record (.npz) of ostrich/mocap_tracking in test "
                                     "mode", required=True)
    clip: str = option("the clip the record tracked", "cyclic")
    variant: str = option("model variant the record was simulated with (full or legs)", "full")


def group_of(body: str) -> str:
    return next((group for group, parts in GROUPS.items() if any(p in body for p in parts)),
                "other")


def step_terms(model: mujoco.MjModel, clip, qpos: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """Each body's term (steps, bodies) of the clip's bodies at each recorded state."""
    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) for name in clip.body_names]
    terms = []
    for state, time in zip(qpos, time_s):
        frame = min(int(round(time / clip.timestep_s)), clip.frames - 1)
        data.qpos[:] = state
        mujoco.mj_kinematics(model, data)
        terms.append(tracking_terms(clip.xipos[frame], clip.ximat[frame], data.xipos[ids],
                                    data.ximat[ids].reshape(-1, 3, 3)))
    return np.array(terms)


def _loaded(config: TrackingTermsConfig):
    record = read_npz(config.record, ["time_s", "qpos", "rewards", "joint_names"],
                      "a rollout record (ostrich-rollout --record)")
    model = build_model(config.variant)
    names = [model.joint(j).name for j in range(model.njnt)]
    if [str(n) for n in record["joint_names"]] != names:
        raise WorkbenchError(f"{config.record}: its joints are not those of the {config.variant} "
                             "model: give the --variant it was simulated with")
    clip = load_clip(config.clip)
    if len(clip.joint_names) > model.njnt:
        clip = clip_of_fewer_joints(model, clip)
    return record, model, clip


def run(config: TrackingTermsConfig) -> StudyOutput:
    """The terms table, its figure and a one-line summary (module docstring)."""
    record, model, clip = _loaded(config)
    terms = step_terms(model, clip, record["qpos"], record["time_s"])
    groups = [group_of(body) for body in clip.body_names]
    table = pd.DataFrame({"step": np.arange(len(terms)), "time_s": record["time_s"],
                          "tracking_reward": np.exp(-terms.sum(axis=1)),
                          "recorded_reward": record["rewards"]})
    for group in dict.fromkeys(groups):
        table[f"{group}_exponent"] = terms[:, [g == group for g in groups]].sum(axis=1)
    for index, body in enumerate(clip.body_names):
        table[f"{body}_term"] = terms[:, index]
    last = table.iloc[-1]
    shares = ", ".join(f"{group} {last[f'{group}_exponent'] / terms[-1].sum():.0%}"
                       for group in dict.fromkeys(groups))
    summary = (f"{config.record}: {len(table)} steps, mean tracking reward "
               f"{table['tracking_reward'].mean():.3f}; at the last step the exponent "
               f"{terms[-1].sum():.2f} ({END_EXPONENT:.2f} ends an episode): {shares}")
    return StudyOutput({"terms.csv": csv_text(table), "terms.png": _figure(table, groups)},
                       summary, {"terms": table})


def _figure(table: pd.DataFrame, groups: list[str]) -> bytes:
    import matplotlib.pyplot as plt

    figure, (top, bottom) = plt.subplots(2, 1, figsize=(7, 4.5), sharex=True,
                                         gridspec_kw={"height_ratios": [2, 1]})
    names = list(dict.fromkeys(groups))
    top.stackplot(table["time_s"], *[table[f"{g}_exponent"] for g in names], labels=names)
    top.axhline(END_EXPONENT, color="k", linestyle="--", linewidth=1)
    top.text(table["time_s"].iloc[-1], END_EXPONENT, "episode ends (reward 0.01) ", va="bottom",
             ha="right", fontsize=8)
    top.set_ylabel("reward exponent")
    top.legend(loc="upper left", fontsize=8)
    bottom.plot(table["time_s"], table["tracking_reward"], "k-")
    bottom.set_ylabel("tracking reward")
    bottom.set_xlabel("time (s)")
    figure.tight_layout()
    data = png_bytes(figure)
    plt.close(figure)
    return data
