# scenesit: `make demo` runs the main job on the bundled default room, `make test` the tests.
# Both set up first (idempotent): Debian GL/EGL libraries where root and missing, .venv, package.
VENV  := .venv
BIN   := $(VENV)/bin
STAMP := $(VENV)/.setup-stamp
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: setup demo test test-all bench clean

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	touch $(STAMP)

# The trained sit policy seats one person physically on the default room's armchair (until walking is
# trained well enough for populate-room to seat a roomful).
demo: setup
	$(BIN)/scenesit build-scene scenes/default/scan.ply --out runs/demo/scene
	$(BIN)/scenesit sit --scene runs/demo/scene --seat chair --out runs/demo/sit --video --force
	@echo "demo: video at runs/demo/sit/video.mp4 (last frame runs/demo/sit/thumbnail.png), report runs/demo/sit/report.html"

test: setup
	$(BIN)/python -m pytest -q -m "not slow"

test-all: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python -m benchmarks.run

clean:
	rm -rf runs .pytest_cache
