"""Studies: analyses that read the workbench's own outputs and write reports (each is
``run(config) -> result``; its script under ``scripts/`` only parses and writes)."""
