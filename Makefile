# oscillon — the two commands a fresh Debian 12 machine needs:
#   make demo   install dependencies, build (Release), run the demo, make its pictures and movies
#   make test   install dependencies, build, run the whole test suite under ctest
# (make install: the binary and the Python module `oscillon` for /usr/bin/python3)
BUILD ?= build
JOBS ?= 2
PY := /usr/bin/python3

.PHONY: deps build demo test bench install clean

deps:
	@bash scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE=$(PY) > /dev/null
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(BUILD)/oscillon run -o runs/demo --force
	$(PY) python/plot_run.py runs/demo
	$(BUILD)/oscillon movie runs/demo
	@echo
	@echo "Demo finished. Open first: runs/demo/images/fig2_spacetime.png (the f/2 standing wave forming)."
	@echo "Then runs/demo/images/f2_response.png (the pattern inverts every cycle) and the movies"
	@echo "runs/demo/movie.mp4 (from above) and runs/demo/movie_side.mp4 (from the side)."

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	$(BUILD)/oscillon bench

install: build
	cmake --install $(BUILD)

clean:
	rm -rf $(BUILD)

# The paper's figures and numbers (paper/README.md): `paper` runs the paper's systems (many hours
# on 2 cores; resumable: run it again after an interruption, also on another machine from the
# committed paper/results/; PAPER_ARGS="--budget MINUTES --fill" for a session of limited length),
# `paper-quick` reduced ones (minutes).
.PHONY: paper paper-quick
PAPER_ARGS ?=
paper: build
	$(PY) python/paper.py full --binary $(BUILD)/oscillon -j $(JOBS) $(PAPER_ARGS)

paper-quick: build
	$(PY) python/paper.py quick --binary $(BUILD)/oscillon -j $(JOBS)

# The Gamma - f* phase diagrams with and without friction (docs/phase-diagrams.md): `maps` runs
# examples/phase-diagram.toml and -frictionless.toml point by point (tens of core-hours per map
# on 2 cores; resumable across sessions and machines from the committed maps/results/;
# MAPS_ARGS="--budget MINUTES --fill" for a session of limited length), `maps-quick` the same
# pipeline on two tiny maps (seconds).
.PHONY: maps maps-quick
MAPS_ARGS ?=
maps: build
	$(PY) python/maps.py full --binary $(BUILD)/oscillon -j $(JOBS) $(MAPS_ARGS)

maps-quick: build
	$(PY) python/maps.py quick --binary $(BUILD)/oscillon -j $(JOBS) $(MAPS_ARGS)
