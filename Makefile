# Set-up is part of every target: a fresh machine needs only `make run` or `make test`.
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
APT_PKGS := libegl1 libopengl0 libgl1-mesa-dri gcc libc6-dev

.PHONY: run test lint slow setup

$(STAMP): pyproject.toml scripts/setup.sh
	bash scripts/setup.sh "$(APT_PKGS)"
	touch $(STAMP)

setup: $(STAMP)

# The main job: the thesis's five-phase delivery with its defaults, replayed in MuJoCo,
# recorded for Rerun and rendered to video (runs/deliver/, runs/deliver.rrd, .mp4).
run: $(STAMP)
	MUJOCO_GL=egl $(VENV)/bin/deliversim deliver --validate --rerun runs/deliver.rrd --video runs/deliver.mp4

test: $(STAMP)
	$(VENV)/bin/ruff check src tests scripts
	MUJOCO_GL=egl $(PY) -m pytest -q

slow: $(STAMP)
	MUJOCO_GL=egl $(PY) -m pytest -q -m slow
