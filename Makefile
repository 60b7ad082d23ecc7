# npfield_ros1: `make demo` and `make test` are all a new user needs; both run `make setup`.
SHELL := /bin/bash
ROOT := $(abspath .)
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
WS := $(ROOT)/.ws
# Debian's ROS 1 (built for /usr/bin/python3) and what catkin needs to build this package.
APT_PACKAGES := python3-venv python3-rospy python3-rostest python3-rosbag python3-roslaunch \
  python3-rosmaster python3-rosgraph python3-rostopic python3-rosnode python3-rosparam \
  python3-rosservice catkin librostest-dev ros-message-generation ros-message-runtime \
  ros-std-msgs ros-geometry-msgs ros-nav-msgs ros-sensor-msgs ros-visualization-msgs \
  python3-std-msgs python3-geometry-msgs python3-nav-msgs python3-sensor-msgs \
  python3-visualization-msgs python3-tf2-ros python3-tf2-msgs python3-rosgraph-msgs \
  python3-genpy python3-genmsg python3-catkin-pkg python3-rospkg rosbash ros-tf2-msgs \
  ros-rosgraph-msgs libstd-msgs-dev libgeometry-msgs-dev libnav-msgs-dev libsensor-msgs-dev \
  libvisualization-msgs-dev python3-diagnostic-msgs libdiagnostic-msgs-dev python3-diagnostic-updater \
  python3-map-msgs ros-map-msgs libmap-msgs-dev python3-std-srvs ros-std-srvs libstd-srvs-dev \
  python3-actionlib python3-actionlib-msgs python3-move-base-msgs python3-dynamic-reconfigure \
  libdynamic-reconfigure-config-init-mutex-dev liboctomap-dev pybind11-dev python3-dev cmake g++ make
# Run everything with the venv first on PATH so that nodes' `#!/usr/bin/env python3` is the venv's.
RUN := source $(WS)/devel/setup.bash && export PATH=$(VENV)/bin:$$PATH ROS_HOME=$(ROOT)/.ws/ros_home &&
DEMO_DIR := $(ROOT)/out/demo_dataset

.PHONY: setup apt venv ws demo demo-offline test test-unit test-integration test-install test-ros bench bench-scenarios train train-mlps finetune-speed clean

setup: apt venv ws

apt:
	@missing=$$(for p in $(APT_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages: $$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing; \
	fi

$(VENV)/.stamp: requirements.txt setup.py
	test -x $(PY) || /usr/bin/python3 -m venv --system-site-packages $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -r requirements.txt
	$(PY) -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

venv: $(VENV)/.stamp

$(WS)/.built: CMakeLists.txt package.xml setup.py $(wildcard msg/*.msg) $(wildcard src/native/*.cpp) $(VENV)/.stamp
	mkdir -p $(WS)/src
	@# The package is a folder of links to the checkout's entries, not one link to the
	@# checkout: the workspace lives inside the checkout, and a link to it would loop
	@# (rosrun's find saw nine copies of every node).
	if [ -L $(WS)/src/npfield_ros1 ]; then rm $(WS)/src/npfield_ros1; fi
	mkdir -p $(WS)/src/npfield_ros1
	for f in $(ROOT)/*; do ln -sfn $$f $(WS)/src/npfield_ros1/; done
	cd $(WS) && catkin_make -DPYTHON_EXECUTABLE=$(PY) -DCATKIN_ENABLE_TESTING=ON > $(WS)/catkin_make.log 2>&1 \
	  || { tail -40 $(WS)/catkin_make.log; exit 1; }
	touch $@

ws: $(WS)/.built

# The main job, headless: the simulated Husky stack, one goal across an office floor with
# walkers through move_base's action, recorded with rosbag and reported (out/demo/).
demo: setup
	$(RUN) python -m npfield_ros1.ros.demo --out $(ROOT)/out/demo

# The ROS-free pieces: a small dataset and one closed-loop episode without a master.
demo-offline: setup
	$(RUN) npfield dataset generate --submaps 20 --out $(DEMO_DIR) --overwrite
	$(RUN) npfield dataset show --data $(DEMO_DIR) --submap 0 --out $(ROOT)/out/demo_dataset.png
	$(RUN) npfield demo --planner npfield_ros1/NPFieldDynamicMLP --scenario corridor_crossing --out $(ROOT)/out/demo_episode.png
	@echo "demo: dataset picture out/demo_dataset.png, closed-loop episode out/demo_episode.png"

test: setup test-unit test-integration test-install test-ros

test-unit:
	$(RUN) python -m pytest -q test/unit

# Closed-loop episodes of the baselines and the scenario benchmark end to end: no master,
# but tens of seconds each, so outside the unit tier (about 1 min).
test-integration:
	$(RUN) python -m pytest -q test/integration

# catkin_make install into a temporary prefix, then the installed package alone: weights,
# config and messages found there, sim_stack.launch started from it (about 40 s).
test-install:
	VENV=$(VENV) bash test/install/check_install.sh

test-ros:
	@pass=0; fail=0; failed=""; for t in test/rostest/*.test; do \
	  echo "== rostest $$t"; \
	  if bash -c '$(RUN) rostest npfield_ros1 '"$$(basename $$t)"; then pass=$$((pass+1)); else fail=$$((fail+1)); failed="$$failed $$t"; echo "FAILED: $$t"; fi; \
	done; \
	echo "rostest: $$pass passed, $$fail failed$${failed:+:$$failed}"; test $$fail -eq 0

bench: setup
	$(RUN) python benchmarks/bench_dataset.py
	$(RUN) python benchmarks/bench_planners.py
	$(RUN) python benchmarks/bench_models.py
	$(RUN) python benchmarks/bench_closed_loop.py
	$(RUN) python benchmarks/bench_costmap.py
	$(RUN) python benchmarks/bench_octomap.py
	$(RUN) python benchmarks/bench_tracker.py

# The scenario benchmark's report sets (benchmarks/scenarios, seed 0) with every planner,
# tracker perception and compute time counted: about 1 h per 100 scenes on 2 cores.
# Runs already in benchmarks/results/closed_loop/<set>/runs are kept (resumable).
SETS ?= single multi human turning
bench-scenarios: setup
	for s in $(SETS); do $(RUN) npfield bench closed-loop --set benchmarks/scenarios/$$s.json \
	  --out benchmarks/results/closed_loop/$$s $(BENCH_ARGS) || exit 1; done

# The from-scratch recipe of config/train.yaml (CPU, about 1.7 h on 2 cores): dataset, the GPT
# on one core while the two MLPs train one after the other on the other, metrics. It does not
# reproduce the shipped weights: the shipped GPT was resumed four times after it, and the shipped
# DynamicMLP and GPT then got the speed stage (finetune-speed); config/train.yaml has the chain.
train: setup
	$(RUN) npfield dataset generate --out $(ROOT)/data/npfield --overwrite --quiet
	$(MAKE) -j2 train-gpt train-mlps
	$(RUN) python benchmarks/bench_models.py

train-mlps:
	$(MAKE) train-dynamic_mlp
	$(MAKE) train-static_mlp

train-%:
	$(RUN) npfield train --variant $* --data $(ROOT)/data/npfield --out $(ROOT)/models/work_$*.pt --quiet
	cp $(ROOT)/models/work_$*.pt $(ROOT)/models/$*.pt
	$(RUN) python -c "from npfield_ros1.models.train import strip_train_state as s; s('$(ROOT)/models/$*.pt')"

# The speed stage of config/train.yaml: DynamicMLP and GPT side by side, one core each, grown from
# the weights in INIT (a folder with dynamic_mlp.pt and gpt.pt from before the speed input) on
# data/npfield (config/dataset.yaml, speeds sampled); the results replace models/, then metrics.
INIT ?=
finetune-speed: setup
	@test -n "$(INIT)" || { echo "finetune-speed: set INIT=DIR (the pre-speed dynamic_mlp.pt and gpt.pt)"; exit 2; }
	$(MAKE) -j2 finetune-speed-dynamic_mlp finetune-speed-gpt
	$(RUN) python benchmarks/bench_models.py

finetune-speed-%:
	$(RUN) nice -n 5 npfield train --variant $* --stage speed --init $(INIT)/$*.pt --data $(ROOT)/data/npfield \
	  --out $(ROOT)/models/work_$*_speed.pt --quiet
	cp $(ROOT)/models/work_$*_speed.pt $(ROOT)/models/$*.pt
	$(RUN) python -c "from npfield_ros1.models.train import strip_train_state as s; s('$(ROOT)/models/$*.pt')"

clean:
	rm -rf $(WS) out
