"""``ostrich-build`` and ``ostrich-inertia-report``: parse, call the stage, report."""

from __future__ import annotations

from workbench.build.inertia_report import InertiaReportConfig
from workbench.build.inertia_report import run as run_report
from workbench.build.stage import BuildConfig, run
from workbench.config import parse_config, run_cli
from workbench.outputs import check_output, replace_directory


def build_main(argv: list[str] | None = None) -> int:
    config = parse_config(BuildConfig, argv, "ostrich-build",
                          "Build the ostrich MuJoCo model from the muscle tables and specs.")

    def main():
        result = run(config)
        model = result.model
        print(f"built {config.variant}: {model.nbody - 1} bodies, {model.njnt} joints, "
              f"{model.nu} actuators, {model.body_mass.sum():.2f} kg in {result.build_seconds:.2f} s")
        for note in result.notes:
            print(f"note: {note}")
        if result.xml_path:
            print(f"wrote {result.xml_path}")
        if result.render_path:
            print(f"wrote {result.render_path}")

    return run_cli(main)


def inertia_report_main(argv: list[str] | None = None) -> int:
    config = parse_config(InertiaReportConfig, argv, "ostrich-inertia-report",
                          "Compare segment inertia from the bone meshes with the published "
                          "MuJoCo model and an OpenSim model.")

    def main():
        check_output(config.out, directory=True)
        report = run_report(config)
        files = {config.out / "inertia.csv": report.table.to_csv(index=False, float_format="%.9g"),
                 config.out / "inertia.png": report.figure_png}
        replace_directory(config.out, files, marker="inertia.csv", force=config.force)
        for note in report.notes:
            print(f"note: {note}")
        segments = report.table.iloc[:-2]
        worst = segments.loc[segments.mass_error_pct.abs().idxmax()]
        whole = report.table.iloc[-1]
        print(f"{len(segments)} segments: mass error at most {worst.mass_error_pct:+.1f} % "
              f"({worst.body}); whole model {whole.mass_error_pct:+.2f} %; wrote {config.out}")

    return run_cli(main)
