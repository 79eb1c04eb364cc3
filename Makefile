# personviewer: `make` builds ./personviewer; `make run` sets up and shows the default figure;
# `make test` sets up and runs every test (see README).
CARGO ?= $(shell command -v cargo 2>/dev/null || echo $(HOME)/.cargo/bin/cargo)
FIGURE = assets/figure.obj assets/figure.bvh

.PHONY: all build setup run test bench clean personviewer

all: personviewer

# Always ask cargo: it knows when sources changed.
personviewer:
	$(CARGO) build --release --locked --bin personviewer
	cp target/release/personviewer ./personviewer

build: personviewer

setup:
	sh scripts/setup.sh

run: setup personviewer
	./personviewer $(FIGURE)

# Tests build in the release profile: the same build of shaderc (8 minutes from source) then
# serves the binary and the tests. The course-data suite (tests/course) runs as well whenever
# ../shared/data holds the course files; without them the main suite runs alone.
COURSE_DATA = $(wildcard ../shared/data/person-small.obj)
test: setup
	$(CARGO) test --release --locked $(if $(COURSE_DATA),--features course-data)

bench: setup
	$(CARGO) bench --locked

clean:
	$(CARGO) clean
	rm -f personviewer
