# graspsim: two entry points, both usable on a fresh machine.
#   make run   create .venv if missing, install graspsim, run the main job
#   make test  create .venv if missing, install graspsim, run the test suite
#   make docs  build the documentation into site/ (strict)
#   make dist  build the sdist, then the wheel from it, into dist/ (DIST=DIR elsewhere)
#   make install-gpu  add the gpu extra (MuJoCo Warp, requirements-gpu.lock) to .venv
# The install is the lock's: requirements.lock holds the exact versions (with hashes) of every
# package the tests and `make run` were verified with; pyproject.toml keeps ranges for people who
# use graspsim as a library. `make lock` refreshes the lock and says which pinned outputs moved.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
LOCK   := requirements.lock
# The gpu extra ([shake] backend = "warp"), locked on top of LOCK: `make install` leaves it out,
# `make install-gpu` adds it; `make test` adds it too, so the Warp tests (on Warp's CPU device)
# run in CI instead of skipping.
GPU_LOCK  := requirements-gpu.lock
GPU_STAMP := $(VENV)/.installed-gpu
# The lock's maintainer tool, in its own environment (not part of graspsim's).
LOCK_VENV  := .venv-lock
PIP_TOOLS  := pip-tools==7.6.2
# `make lock` upgrades every package; `make lock LOCK_ARGS="--upgrade-package mujoco==4.2.0"`
# moves one package (and what it needs), keeping the rest.
LOCK_ARGS  ?= --upgrade
# Offscreen rendering without a display (figures, graspsim render): Mesa's EGL, no GPU needed.
export MUJOCO_GL ?= egl

.PHONY: run test install install-gpu lock lock-gpu pin lint docs dist clean

$(PY):
	$(PYTHON) -m venv $(VENV)

# setuptools' "Editable installation" note warns that a folder named like the package in the
# working directory may take precedence on import: that folder is graspsim's own source, which
# the editable install points at, so the note is harmless here and is silenced by its message.
# --require-hashes: every package (and its dependencies) must be in the lock, at its version and
# with a matching hash, or pip refuses; graspsim itself is built with the locked setuptools.
$(STAMP): $(PY) pyproject.toml $(LOCK)
	$(PY) -m pip install --quiet --require-hashes -r $(LOCK)
	PYTHONWARNINGS="ignore:Editable installation." \
		$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	$(PY) -m pip check
	touch $(STAMP)

install: $(STAMP)

$(GPU_STAMP): $(STAMP) $(GPU_LOCK)
	$(PY) -m pip install --quiet --require-hashes -r $(GPU_LOCK)
	$(PY) -m pip check
	touch $(GPU_STAMP)

install-gpu: $(GPU_STAMP)

run: $(STAMP)
	$(VENV)/bin/graspsim reproduce --config experiments/thesis.toml --out runs/thesis

test: $(STAMP) $(GPU_STAMP)
	$(PY) -m pytest -q -n 2 --durations=15 -rs

lock:
	test -x $(LOCK_VENV)/bin/pip-compile || \
		{ $(PYTHON) -m venv $(LOCK_VENV) && $(LOCK_VENV)/bin/pip install --quiet $(PIP_TOOLS); }
	$(LOCK_VENV)/bin/pip-compile --quiet $(LOCK_ARGS) --extra=dev --extra=docs --extra=cluster \
		--generate-hashes \
		--allow-unsafe --strip-extras --no-emit-index-url --no-emit-find-links \
		--output-file=$(LOCK) requirements-build.in pyproject.toml
	$(MAKE) install
	$(PY) tests/data/pinned/make_pinned.py --check

# The gpu extra's lock, on top of LOCK (requirements-gpu.in: -c requirements.lock).
lock-gpu:
	test -x $(LOCK_VENV)/bin/pip-compile || \
		{ $(PYTHON) -m venv $(LOCK_VENV) && $(LOCK_VENV)/bin/pip install --quiet $(PIP_TOOLS); }
	$(LOCK_VENV)/bin/pip-compile --quiet --upgrade --generate-hashes --allow-unsafe \
		--strip-extras --no-emit-index-url --no-emit-find-links \
		--output-file=$(GPU_LOCK) requirements-gpu.in
	$(MAKE) install-gpu

# Re-pin the pinned outputs (tests/data/pinned) in this environment: only for a deliberate change.
pin: $(STAMP)
	$(PY) tests/data/pinned/make_pinned.py

lint: $(STAMP)
	$(VENV)/bin/ruff check graspsim tests experiments

# The documentation (docs/, mkdocs.yml) into site/: offline and strict, so a broken link, a page
# missing from the navigation or an API reference that does not resolve fails the build.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

# The package: the sdist from the tree (MANIFEST.in: what a build needs, nothing the working
# tree happens to hold), then the wheel built from that sdist alone, as an index's users get it
# (setup.py copies models/, objects/ and the experiments' configs into it as graspsim/_data).
# Both with the locked setuptools. tests/test_install.py installs the wheel and runs it.
DIST ?= dist
dist: $(STAMP)
	mkdir -p $(DIST)
	rm -f $(DIST)/graspsim-*.tar.gz $(DIST)/graspsim-*.whl
	$(PY) -c 'import sys; from setuptools import build_meta as b; b.build_sdist(sys.argv[1])' \
		$(DIST) >/dev/null
	$(PY) -m pip wheel --quiet --no-deps --no-build-isolation --wheel-dir $(DIST) \
		$(DIST)/graspsim-*.tar.gz
	@ls -l $(DIST)/graspsim-*

clean:
	rm -rf $(VENV) $(LOCK_VENV) .pytest_cache site build dist
