# project4: one-command set-up, demo, tests and benchmarks. See README.md.
# Every target runs `setup` first; setup is idempotent and a no-op in seconds when nothing changed.

SHELL := /bin/bash
ROOT  := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV  := $(ROOT)/.venv
WS    := $(ROOT)/.catkin_ws
STAMP := $(ROOT)/.stamps
# System paths only: the python3 first on a developer's PATH is not the one ROS is built for.
SYSPATH := /usr/local/sbin:/usr/sbin:/usr/bin:/sbin:/bin
RUN   := $(ROOT)/tools/in_workspace

MAP    ?= $(ROOT)/maps/mymap.yaml
START  ?=
LAPS   ?= 1
REPORT ?= $(ROOT)/out/report.json
MAX_SPEED ?=
SEED   ?=
GROUND ?=

.PHONY: setup demo test unit-test rostest e2e bench eval eval-amcl evaluate soak clean
.DEFAULT_GOAL := demo

setup: $(STAMP)/apt $(STAMP)/venv $(STAMP)/catkin
	@$(LINK_PACKAGE)

# The workspace's src/project4 is a folder of links to the repository's top-level entries (hidden ones
# left out), so tools that walk the package (rosrun's `find -L`) never meet .venv or the workspace itself.
define LINK_PACKAGE
[ ! -L $(WS)/src/project4 ] || rm $(WS)/src/project4; \
mkdir -p $(WS)/src/project4; \
for f in $(ROOT)/*; do ln -sfn "$$f" $(WS)/src/project4/; done; \
find $(WS)/src/project4 -maxdepth 1 -xtype l -delete
endef

$(STAMP)/apt: debian-packages.txt
	@mkdir -p $(STAMP)
	@pkgs=$$(grep -v '^\s*#' debian-packages.txt | xargs); \
	missing=$$(dpkg-query -W -f='$${Package} $${Status}\n' $$pkgs 2>/dev/null | grep -c 'install ok installed' || true); \
	if [ "$$missing" != "$$(echo $$pkgs | wc -w)" ]; then \
	  echo "setup: installing Debian packages"; \
	  export DEBIAN_FRONTEND=noninteractive; \
	  apt-get update -q && apt-get install -y -q --no-install-recommends $$pkgs; \
	fi
	@touch $@

$(STAMP)/venv: requirements.txt $(STAMP)/apt
	@mkdir -p $(STAMP)
	@[ -x $(VENV)/bin/python ] || PATH=$(SYSPATH) /usr/bin/python3 -m venv --system-site-packages $(VENV)
	@echo "setup: installing pinned PyPI requirements"
	@$(VENV)/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt
	@touch $@

CATKIN_INPUTS := CMakeLists.txt package.xml setup.py env-hooks/50.project4_venv.sh.in \
  $(wildcard msgs/ackermann_msgs/*.txt msgs/ackermann_msgs/*.xml msgs/ackermann_msgs/msg/*.msg) \
  $(wildcard scripts/*)

$(STAMP)/catkin: $(CATKIN_INPUTS) $(STAMP)/apt
	@mkdir -p $(WS)/src $(STAMP)
	@$(LINK_PACKAGE)
	@ln -sfn $(ROOT)/msgs/ackermann_msgs $(WS)/src/ackermann_msgs
	@echo "setup: building the catkin workspace in $(WS)"
	@cd $(WS) && env -i HOME=$$HOME PATH=$(SYSPATH) bash -c \
	  'catkin_make -DPYTHON_EXECUTABLE=$(VENV)/bin/python3 -DCATKIN_ENABLE_TESTING=OFF > build.log 2>&1' \
	  || { tail -30 $(WS)/build.log; exit 1; }
	@touch $@

demo: setup
	@$(RUN) python tools/run_demo

# make test: the unit tests, then the rostests (each run's output also in out/test/), then one closing line.
TEST_LOGS := $(ROOT)/out/test
test: setup
	@mkdir -p $(TEST_LOGS)
	@$(RUN) python -m pytest -q test 2>&1 | tee $(TEST_LOGS)/unit.log; \
	  $(RUN) bash tools/run_rostests 2>&1 | tee $(TEST_LOGS)/rostest.log; \
	  $(RUN) python tools/test_summary $(TEST_LOGS)/unit.log $(TEST_LOGS)/rostest.log

unit-test: setup
	@$(RUN) python -m pytest -q test

rostest: setup
	@$(RUN) bash tools/run_rostests

# Longer end-to-end run (about 2 min): map the course with slam.launch, then lap it on the saved map.
e2e: setup
	@$(RUN) tools/run_rostests test/rostest/slam_to_lap.test

# make bench: every benchmarks/bench_*.py (each writes benchmarks/results/<name>.json), then docs/BENCHMARKS.md.
bench: setup
	@$(RUN) python benchmarks/run_all.py; r=$$?; $(RUN) python tools/render_benchmarks; exit $$r

# Long multi-seed evaluations with the real nodes (about an hour on 2 cores) and the SLAM benchmark on the
# Freiburg logs: per-run JSON reports in out/eval/, the results in benchmarks/results/, then docs/BENCHMARKS.md.
EVAL_DIR ?= $(ROOT)/out/eval
eval: setup
	@mkdir -p $(EVAL_DIR)
	@$(RUN) tools/eval_amcl_recovery --seeds 10 --json $(EVAL_DIR)/amcl_recovery.json --result; \
	  r1=$$?; $(RUN) tools/eval_laps --json $(EVAL_DIR)/laps.json --result; r2=$$?; \
	  $(RUN) tools/slam_benchmark all --json $(EVAL_DIR)/slam_benchmark.json --result; r3=$$?; \
	  $(RUN) python tools/fault_drill --report $(EVAL_DIR)/fault_drill.json --result; r4=$$?; \
	  $(RUN) python tools/render_benchmarks; \
	  echo "eval: reports in $(EVAL_DIR)"; [ $$r1 -eq 0 ] && [ $$r2 -eq 0 ] && [ $$r3 -eq 0 ] && [ $$r4 -eq 0 ]

# Global localization place by place (58 places x 3 seeds offline, about 2 hours of CPU) and the ablation of
# AMCL's own mechanisms (about 15 min of CPU per variant): results in benchmarks/results/, then docs/BENCHMARKS.md.
eval-amcl: setup
	@mkdir -p $(EVAL_DIR)
	@$(RUN) python tools/eval_global_localization --run --places 58 --seeds 3 --out $(EVAL_DIR) --result; r1=$$?; \
	  $(RUN) python tools/alias_evidence --no-all-beams --nats 5 --travel 10 --json $(EVAL_DIR)/alias_real.json \
	    > /dev/null && $(RUN) python tools/amcl_ablation --alias $(EVAL_DIR)/alias_real.json \
	    --json $(EVAL_DIR)/amcl_ablation.json --result; r2=$$?; \
	  $(RUN) python tools/render_benchmarks; [ $$r1 -eq 0 ] && [ $$r2 -eq 0 ]

evaluate: setup
	@$(RUN) python tools/evaluate --map "$(MAP)" --laps "$(LAPS)" --report "$(REPORT)" \
		$(if $(START),--start "$(START)") $(if $(MAX_SPEED),--max-speed "$(MAX_SPEED)") $(if $(SEED),--seed "$(SEED)") \
		$(if $(filter 1 true yes,$(GROUND)),--ground)

# The soak (about 20 min for 20 laps): the whole stack lap after lap, the nodes' memory and CPU sampled every
# 10 s; writes the result `soak` and re-renders docs/BENCHMARKS.md. LAPS defaults to 20 here.
soak: setup
	@$(RUN) python tools/soak --laps "$(if $(filter command line,$(origin LAPS)),$(LAPS),20)" \
		$(if $(SEED),--seed "$(SEED)") --result; r=$$?; $(RUN) python tools/render_benchmarks; exit $$r

clean:
	rm -rf $(WS) $(STAMP)
