"""``ostrich-study NAME --out FOLDER``: run one of the studies behind ``reports/`` and write its
files into FOLDER (made if missing). A file the study writes that is already there is refused
unless ``--force``; other files in the folder are left as they are, so several studies can
share a report folder and its README."""

from __future__ import annotations

import dataclasses
import sys
import typing
from collections.abc import Callable
from pathlib import Path

from workbench.config import option, parse_config, path_field, run_cli, subcommand_usage
from workbench.errors import WorkbenchError
from workbench.outputs import check_output, refuse_existing, write_files_atomically
from workbench.studies import (
    hip_flexion_first,
    hip_moment_arms,
    ik_evaluation,
    legs_variant,
    policies,
    published_comparison,
    rankin_ground_forces,
    rankin_placements,
    rankin_pose_check,
    rankin_retarget,
    rankin_static_opt,
    residuals,
    rl_ablation,
    stance,
    tracking_terms,
)

STUDIES: dict[str, tuple[type, Callable, str]] = {
    "hip-moment-arms": (hip_moment_arms.HipMomentArmsConfig, hip_moment_arms.run,
                        "Hip muscles' moment arms on our ostrich against Rankin's at mid-stance"),
    "residuals": (residuals.ResidualsConfig, residuals.run,
                  "Root residuals and reserves on every clip, before and after residual reduction"),
    "stance": (stance.StanceConfig, stance.run,
               "Stance detection on every clip: fixed thresholds, the clip's own, toes, force"),
    "ik-evaluation": (ik_evaluation.IkEvaluationConfig, ik_evaluation.run,
                      "Inverse kinematics on synthetic markers of held-out clips"),
    "rankin-static-opt": (rankin_static_opt.RankinStaticOptConfig, rankin_static_opt.run,
                          "Static optimisation of Rankin's run on his model and ours, against EMG"),
    "rankin-ground-forces": (rankin_ground_forces.RankinGroundForcesConfig,
                             rankin_ground_forces.run,
                             "Solved ground forces against Rankin's force plates, walk and run"),
    "rankin-retarget": (rankin_retarget.RankinRetargetConfig, rankin_retarget.run,
                        "Rankin's walk and run retargeted onto our ostrich, and the report"),
    "rankin-pose-check": (rankin_pose_check.RankinPoseCheckConfig, rankin_pose_check.run,
                          "The retargeted run's pose against Rankin's, segment by segment"),
    "rankin-placements": (rankin_placements.RankinPlacementsConfig, rankin_placements.run,
                          "The virtual markers' placements on Rankin's model"),
    "hip-flexion-first": (hip_flexion_first.HipFlexionFirstConfig, hip_flexion_first.run,
                          "Rankin's run on our ostrich with a flexion-first hip"),
    "legs-variant": (legs_variant.LegsVariantConfig, legs_variant.run,
                     "The legs variant's model.yaml entry (neck welded, 68 leg muscles)"),
    "published-comparison": (published_comparison.PublishedComparisonConfig,
                             published_comparison.run,
                             "The built models against the published OstrichRL files"),
    "policies": (policies.PoliciesConfig, policies.run,
                 "The shipped policies' training and evaluation in one table"),
    "rl-ablation": (rl_ablation.AblationConfig, rl_ablation.report,
                    "The learning ablation's table, curves and runs' light artefacts"),
    "tracking-terms": (tracking_terms.TrackingTermsConfig, tracking_terms.run,
                       "Where a tracking rollout loses its reward, body group by group"),
}
"""Subcommand: (config dataclass, run, description)."""
ADD_VARIANT = {"legs-variant": legs_variant.add_to_specs,
               "hip-flexion-first": hip_flexion_first.add_to_specs}
"""Studies whose ``--add-variant SPECS`` writes a model variant instead of a report."""


def command_config(config: type) -> type:
    """``config`` with the command's own options (``--out``, ``--force``) added."""
    fields = [("out", Path | None, path_field("folder for the study's files (made if "
                                                         "missing; other files there are kept)")),
              ("force", bool, option("replace the study's files where they exist already (other "
                                           "files are kept)", False))]
    return dataclasses.make_dataclass(f"{config.__name__}Command", fields, bases=(config,))


def study_config(command, config: type):
    """The study's own config from the parsed command config."""
    return config(**{f.name: getattr(command, f.name) for f in dataclasses.fields(config)})


def write_output(output, out: Path, force: bool) -> list[Path]:
    """Write a study's files under ``out`` and its files elsewhere; refused (before anything is
    written) where one exists, unless ``force`` (files elsewhere are never replaced)."""
    files = {Path(out) / name: content for name, content in output.files.items()}
    if not force:
        for path in files:
            refuse_existing(path, option="--out")
    for path in output.elsewhere:
        refuse_existing(path, option="output")  # e.g. a clip --clips-out names
    write_files_atomically({**files, **output.elsewhere})
    return [*files, *output.elsewhere]


def _study(name: str, argv: list[str]) -> int:
    config_type, study, description = STUDIES[name]
    command = parse_config(command_config(config_type), argv, f"ostrich-study {name}",
                           f"{description}. Writes into --out (module workbench.studies).")

    def main():
        config = study_config(command, config_type)
        if getattr(config, "add_variant", None):
            print(ADD_VARIANT[name](config))
            return
        if command.out is None:
            raise WorkbenchError("give --out FOLDER")
        check_output(command.out, directory=True)
        arguments = typing.get_type_hints(study)
        extra = {"progress": lambda line: print(line, file=sys.stderr, flush=True)} \
            if "progress" in arguments else {}
        output = study(config, **extra)
        written = write_output(output, command.out, command.force)
        if output.summary:
            print(output.summary)
        print(f"wrote {len(written)} files into {command.out}")

    return run_cli(main)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in STUDIES:
        return _study(argv[0], argv[1:])
    lines = [f"  {name:22s} {description}" for name, (_, _, description) in STUDIES.items()]
    return subcommand_usage(argv, "usage: ostrich-study {" + ",".join(STUDIES) + "} ... (see "
                            "ostrich-study NAME --help)\n" + "\n".join(lines))
