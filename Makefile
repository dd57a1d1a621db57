# takoage: `make run` starts the app, `make test` runs the whole suite; both set up .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint typecheck pytest bench fly clean textures screenshot fuzz fighter

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev,bench]"
	@touch $(STAMP)

# A fresh checkout's first start prints the address at once and serves a page that says what it
# waits for while the physics compiles beside it (app/startup.py); later starts take 3-4 s.
run: $(STAMP)
	$(BIN)/takoage serve

fly: $(STAMP)
	$(BIN)/takoage fly

test: $(STAMP) lint typecheck pytest

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(STAMP)
	$(BIN)/pyright

# The numba kernels are compiled once into their cache first (both cores, app/warm.py), then the
# suite runs on a worker per core and one more (tests/conftest.py). Tests against the wall clock
# run one at a time within their group (xdist_group): "browser" (headless Chromium) and
# "wall_clock" (the device loopback, the browser connect-disconnect cycles, and the fluid under its
# CPU burner, which so never runs beside the loopback's millisecond timing). The two groups start
# first, one on each of two workers; the rest of the suite runs beside them at a lower priority.
pytest: $(STAMP)
	$(BIN)/takoage warm
	$(BIN)/python -m pytest -q -n auto --dist loadgroup --durations=15

# Kite-file and heightfield fuzzing at 20x the examples of a normal run, with fresh randomness.
fuzz: $(STAMP)
	TAKOAGE_FUZZ_EXAMPLES=40000 TAKOAGE_FUZZ_RANDOM=1 $(BIN)/python -m pytest -q -p no:warnings \
		--hypothesis-show-statistics tests/physics/test_kite_files.py

bench: $(STAMP)
	$(BIN)/takoage bench

# The fighter's let-out-and-pull, measured (bench/fighter_demo.py, docs/physics.md).
fighter: $(STAMP)
	$(BIN)/python -m bench.fighter_demo hata 5 0.05

# The README's docs/screenshot.png (the browser test) and the kites' pictures in docs/images/.
screenshot: $(STAMP)
	TAKOAGE_UPDATE_SCREENSHOT=1 $(BIN)/python -m pytest -q tests/e2e
	$(BIN)/python docs/images/make_images.py

textures: $(STAMP)
	$(BIN)/python assets/textures/make_textures.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache tests/artifacts
