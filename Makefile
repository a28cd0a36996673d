# Two commands do everything on a fresh machine:
#   make demo   set up, build every model variant and draw it, run static optimisation (without
#               and with the model's joint damping, which the policy is simulated with) and the
#               shipped TD4 tracking policy on the cyclic running clip and write the EMG report
#               of all three (out/emg_report/report.html)
#   make test   set up, then run the test suite (also what CI runs)
# and for developers: make test-fast (tests marked slow left out), make lint (ruff, as CI runs it),
# make reports (rebuild every folder under reports/; scripts/reports.sh FOLDER for one)
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
VARIANTS := full neck legs-torque
# Test processes (pytest-xdist): most tests run one single-threaded simulation or a child
# command, so two processes keep both of a 2-core machine's cores busy; TEST_WORKERS=0 runs the
# suite in one process (for a debugger), a larger number suits a larger machine. Each test file
# runs whole in one process, so a module's shared fixtures (a static-optimisation solve, a
# repaired model) are computed once.
TEST_WORKERS ?= 2
TEST_PARALLEL := -n $(TEST_WORKERS) --dist loadfile

.PHONY: setup setup-rl demo test test-fast lint benchmark fidelity reports clean

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/install_system_deps.sh
	bash scripts/install_system_deps.sh
	$(PYTHON) -m venv $(VENV)
	# PyTorch's CPU build first, so the project's torch requirement never pulls a CUDA build.
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

setup-rl: setup  # kept for old instructions: torch is now part of the plain setup

demo: setup
	@for variant in $(VARIANTS); do \
	  $(BIN)/ostrich-build --variant $$variant --out out/$$variant --render out/$$variant.png --force \
	    || exit 1; \
	done
	$(BIN)/ostrich-static-opt --clip cyclic --out-file out/cyclic_static_opt.npz --force
	$(BIN)/ostrich-static-opt --clip cyclic --model-damping --out-file out/cyclic_static_opt_damped.npz \
	  --force
	$(BIN)/ostrich-rollout --task ostrich/mocap_tracking --clip cyclic --mode test \
	  --policy policies/mocap_tracking_cyclic --steps 1000 --first-episode \
	  --record out/cyclic_td4_policy.npz --force
	$(BIN)/ostrich-emg-report --excitations static_optimisation=out/cyclic_static_opt.npz \
	  --excitations static_optimisation_damped=out/cyclic_static_opt_damped.npz \
	  --excitations td4_policy=out/cyclic_td4_policy.npz --out out/emg_report --force

test: setup
	$(BIN)/python -m pytest $(TEST_PARALLEL) --nbmake tests examples

test-fast: setup
	$(BIN)/python -m pytest $(TEST_PARALLEL) -m "not slow" tests

lint: setup
	$(BIN)/ruff check .

benchmark: setup
	$(BIN)/pip install --quiet -e '.[compare]'
	$(BIN)/python benchmarks/build_and_step.py
	$(BIN)/python benchmarks/calibrate_convergence.py
	$(BIN)/python benchmarks/task_steps.py
	$(BIN)/python benchmarks/training_throughput.py
	$(BIN)/python benchmarks/inertia_consequence.py
	$(BIN)/python benchmarks/opensim_vs_mujoco.py --seconds 1.0
	$(BIN)/python benchmarks/ik_speed.py
	$(BIN)/python benchmarks/static_opt_solver.py

fidelity: setup
	bash scripts/reports.sh fidelity

reports: setup  # every folder under reports/ (about 3 h; scripts/reports.sh FOLDER for one)
	bash scripts/reports.sh

clean:
	rm -rf out .pytest_cache
