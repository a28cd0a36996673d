"""Studies: analyses that read the workbench's own models, clips and reference data and write
the folders under ``reports/``. Each module is ``run(config) -> StudyOutput`` over a config
dataclass; ``ostrich-study NAME --out FOLDER`` (``workbench.studies.cli``) only parses, calls
and writes, and ``make reports`` rebuilds every report folder with it."""
