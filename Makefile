# The two quick-start commands: `make figures` and `make test`.
# Both create .venv from python3 and install the package into it; nothing else is needed.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test

.PHONY: figures studies test test-ros test-ros2 ros-deps bench lint clean

# The venv's own pip (Python >= 3.11 brings one that installs editable from pyproject.toml).
# One pip call per target (one resolution, one editable build: the test target installs the
# package with its extras, so it stands for $(STAMP) too). pip byte-compiles what it
# installs, and must: where PYTHONDONTWRITEBYTECODE is set (as on the test machine), Python
# never writes a .pyc itself, and every process (each test worker, each subprocess a test
# starts) would compile numpy, scipy, casadi... from source again (`mpcshare --help`: 1.30 s
# of CPU without them, 0.66 s with).
PIP_INSTALL := $(BIN)/python -m pip install --quiet

$(BIN)/python:
	$(PY) -m venv $(VENV)

$(STAMP): pyproject.toml | $(BIN)/python
	$(PIP_INSTALL) -e .
	touch $@

$(TEST_STAMP): pyproject.toml | $(BIN)/python
	$(PIP_INSTALL) -e ".[test,dask,drive,gymnasium]"
	touch $(STAMP) $@

figures: $(STAMP)
	MPLBACKEND=Agg $(BIN)/mpcshare figures --out figures

# The sweep studies (minutes): each experiments/study_*.py runs its spec into runs/*.sqlite
# (resumable) and writes figures/studies/*.md and its figure; then the figures' README.
studies: $(TEST_STAMP)
	for s in experiments/study_*.py; do MPLBACKEND=Agg $(BIN)/python $$s figures || exit 1; done
	MPLBACKEND=Agg $(BIN)/mpcshare figures --out figures

# pytest on TEST_WORKERS processes (pytest-xdist; 0: in this process). Each test file runs
# whole, in order, on one worker (--dist loadfile): a file's module fixtures and its count
# checks stay together. Files go out in collection order (--no-loadscope-reorder), where
# conftest.py puts those with a `slow` test first. 2, not "auto": a container's cpu_count
# can be the host's.
TEST_WORKERS ?= 2

test: $(TEST_STAMP)
	$(BIN)/ruff check mpcshare experiments tests
	MPLBACKEND=Agg SDL_VIDEODRIVER=dummy $(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile \
		--no-loadscope-reorder

# ROS 1: Debian's rospy lives in the system Python 3.11 (/usr/lib/python3/dist-packages), so
# the ROS tests get a second venv made from that python3 with --system-site-packages, in
# which rospy and mpcshare are both importable. `make test` needs none of this.
ROS_PY ?= /usr/bin/python3
ROS_VENV := .venv-ros
ROS_BIN := $(ROS_VENV)/bin
ROS_STAMP := $(ROS_VENV)/.installed
ROS_DEBS := ros-core python3-rospy python3-roslaunch python3-std-msgs python3-sensor-msgs \
	python3-geometry-msgs python3-nav-msgs python3-rosgraph-msgs ros-sensor-msgs \
	ros-geometry-msgs ros-nav-msgs topic-tools python3-venv
ROS_CHECK := $(ROS_PY) -c "import ensurepip, rospy, std_msgs.msg, sensor_msgs.msg, \
	geometry_msgs.msg, nav_msgs.msg, rosgraph_msgs.msg" 2>/dev/null \
	&& command -v roscore >/dev/null && test -x /usr/lib/topic_tools/relay

ros-deps:
	@if $(ROS_CHECK); then :; \
	elif [ "$$(id -u)" = 0 ]; then \
		echo "installing ROS 1 from Debian: $(ROS_DEBS)"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
			--no-install-recommends $(ROS_DEBS) >/dev/null && $(ROS_CHECK) \
		|| { echo "error: apt-get could not install ROS 1 ($(ROS_DEBS))"; exit 1; }; \
	else echo "error: make test-ros needs ROS 1: run as root, or: sudo apt-get install $(ROS_DEBS)"; \
		exit 1; fi

$(ROS_BIN)/python: | ros-deps
	$(ROS_PY) -m venv --system-site-packages $(ROS_VENV)
	$(ROS_BIN)/python -m pip install --quiet --upgrade pip

$(ROS_STAMP): pyproject.toml | $(ROS_BIN)/python
	$(ROS_BIN)/python -m pip install --quiet -e ".[test]"
	touch $@

# The node, the simulated robot and the supervisor through a real roscore (a private one on a
# free loopback port; every process the tests start is ended by its id).
test-ros: ros-deps $(ROS_STAMP)
	$(ROS_BIN)/ruff check mpcshare/ros mpcshare/cli/ros.py tests_ros
	$(ROS_BIN)/python -m pytest tests_ros -p no:cacheprovider

# ROS 2: the node over DDS (Cyclone DDS's PyPI wheel, the `ros2` extra) in the same venv as
# `make test`; no ROS 2 install is needed (rclpy is not used). Every test runs on a DDS domain
# of its own, loopback only (no multicast, no other address); every process it starts is
# ended by its id. Two workers: the tests wait on events, not on the clock.
ROS2_STAMP := $(VENV)/.installed-ros2

$(ROS2_STAMP): pyproject.toml $(TEST_STAMP)
	$(BIN)/python -m pip install --quiet -e ".[test,ros2]"
	touch $@

test-ros2: $(ROS2_STAMP)
	$(BIN)/ruff check mpcshare/ros2 mpcshare/node mpcshare/cli/ros2.py tests_ros2
	$(BIN)/python -m pytest tests_ros2 -p no:cacheprovider -n $(TEST_WORKERS) --dist load

bench: $(STAMP)
	$(BIN)/mpcshare bench

clean:
	rm -rf $(VENV) $(ROS_VENV) build *.egg-info
