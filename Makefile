# Hilare2 ROS 2 suite. `make demo` runs the main job, `make test` the tests; both set up
# everything first (project venv, pinned ROS 2 Jazzy wheels, colcon build) and reuse it.
SHELL := /bin/bash
RUN := scripts/run.sh
LINT_PATHS := src/hilare/hilare hilare_avoid/hilare_avoid hilare_sbc/hilare_sbc \
              hilare_band/hilare_band hilare_sim/hilare_sim scripts tests src/hilare/test
TYPE_PATHS := src/hilare/hilare hilare_avoid/hilare_avoid hilare_sbc/hilare_sbc \
              hilare_band/hilare_band hilare_sim/hilare_sim

.PHONY: setup demo test lint typecheck unit scenarios sweep bench bench-quick bench-modules clean

setup:
	@scripts/setup.sh

# The main job: the default mission (every module, in the lab, fast mode; recorded to runs/,
# plotted). `scripts/hilare mission --help` for real time, one process per node, other files.
demo: setup
	@scripts/hilare mission

lint: setup
	@$(RUN) ruff check $(LINT_PATHS)

typecheck: setup
	@$(RUN) mypy $(TYPE_PATHS)

unit: setup
	@$(RUN) python -m pytest

test: setup lint typecheck unit

# The long simulated-sensor scenario runs that `make test` leaves out (several minutes).
scenarios: setup
	@$(RUN) python -m pytest -m scenario

# The randomised sweep (issue 8): seeded random rooms, doors, boxes and goals through Pilo +
# Avoid and through Band; exit 1 on any collision (about 10 minutes; make test runs 2 seeds).
sweep: setup
	@$(RUN) python scripts/sweep.py --seeds 0-19 --out runs/sweep.json --keep runs/sweep

# Benchmarks regenerate BENCHMARKS.md (see its header for what each row measures).
bench: setup
	@scripts/setup_bench_irsim.sh
	@$(RUN) python scripts/bench_report.py

bench-quick: setup
	@scripts/setup_bench_irsim.sh
	@$(RUN) python scripts/bench_report.py --quick --output /tmp/BENCHMARKS.quick.md

# Sections 6-10 only (Avoid, Pilo, SBC, replay, Band; a few minutes): the other sections' JSON
# in benchmarks/ is kept as it is.
bench-modules: setup
	@$(RUN) python scripts/bench_report.py --only avoid,pilo,sbc,replay,band

clean:
	rm -rf build install log .colcon
