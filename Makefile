# qsn3d: `make demo` and `make test` set up whatever is missing first (scripts/setup.sh).
.PHONY: setup demo test bench lint clean-local

VENV := .venv
QSN3D := $(VENV)/bin/qsn3d
DEMO_SCENE := scenes/living-room.pcd

setup:
	@bash scripts/setup.sh

demo: setup
	@$(QSN3D) describe $(DEMO_SCENE)

test: setup
	@bash scripts/run_tests.sh

bench: setup
	@for script in bench/bench_*.py; do [ -f "$$script" ] && $(VENV)/bin/python "$$script" || exit 1; done

lint: setup
	@$(VENV)/bin/ruff check perception kb server tests bench scripts

clean-local:
	rm -rf .local .venv
