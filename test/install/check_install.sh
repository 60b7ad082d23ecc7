#!/usr/bin/env bash
# Install check (make test-install): build the package in a throw-away catkin workspace,
# `catkin_make install` it into a temporary prefix, remove the workspace, and run from the
# install space alone: the share folder found through rospkg, the shipped weights loaded,
# `roslaunch npfield_ros1 sim_stack.launch` started and its /obstacles (the package's own
# message, published by the tracker from config/tracker.yaml) and /front/scan received.
#
# The source checkout stays invisible: the build and the nodes run in an empty environment
# (`env -i`) from another directory, with a Python of their own whose sys.path holds the
# project venv's site-packages as a plain entry, so the venv's .pth files (the editable
# install that points at the checkout) are never processed. The check also asserts that
# npfield_ros1 is imported from the prefix.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
VENV=${VENV:-$ROOT/.venv}
TMP=$(mktemp -d "${TMPDIR:-/tmp}/npfield_install.XXXXXX")
PREFIX=$TMP/install
WS=$TMP/ws
PY=$TMP/python/bin/python
LAUNCH_PID=
cleanup() {
  # roslaunch runs in a session of its own: stop it and every node it started.
  if [ -n "$LAUNCH_PID" ]; then
    kill -INT -- "-$LAUNCH_PID" 2>/dev/null || true
    for _ in $(seq 50); do kill -0 -- "-$LAUNCH_PID" 2>/dev/null || break; sleep 0.2; done
    kill -KILL -- "-$LAUNCH_PID" 2>/dev/null || true
  fi
  if [ -z "${KEEP:-}" ]; then rm -rf "$TMP"; else echo "kept $TMP"; fi
}
trap cleanup EXIT
t0=$(date +%s)
step() { echo "[install check $(( $(date +%s) - t0 )) s] $*"; }

# A Python without the checkout: Debian's interpreter (as the project venv's), the system
# site-packages for ROS, the project venv's packages as a plain path entry.
/usr/bin/python3 -m venv --system-site-packages --without-pip "$TMP/python"
site=$("$PY" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
"$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])' > "$site/npfield_venv.pth"
if "$PY" -c 'import npfield_ros1' 2>/dev/null; then
  echo "install check: npfield_ros1 importable before the install; the checkout is not hidden" >&2; exit 1
fi

# The package's files as a fresh clone would have them (tracked and new, not ignored).
mkdir -p "$WS/src/npfield_ros1"
(cd "$ROOT" && git ls-files -z --cached --others --exclude-standard \
  | while IFS= read -r -d '' f; do [ -e "$f" ] && printf '%s\0' "$f"; done \
  | xargs -0 cp --parents -t "$WS/src/npfield_ros1")
step "catkin_make install into $PREFIX"
CLEAN_ENV=(env -i HOME="$TMP" PATH=/usr/local/bin:/usr/bin:/bin LANG=C.UTF-8 TMPDIR="$TMP")
if ! "${CLEAN_ENV[@]}" bash -c "cd '$WS' && catkin_make -DPYTHON_EXECUTABLE='$PY' -DCMAKE_INSTALL_PREFIX='$PREFIX' \
      -DCATKIN_ENABLE_TESTING=OFF install" > "$TMP/catkin_make.log" 2>&1; then
  tail -40 "$TMP/catkin_make.log"; exit 1
fi
NODES=$(ls "$WS/src/npfield_ros1/nodes")
rm -rf "$WS"  # the source tree is gone

step "running from the install space"
# Nodes start with `#!/usr/bin/env python3`: the install's interpreter is first on PATH.
RUN=(env -i HOME="$TMP" PATH="$TMP/python/bin:/usr/local/bin:/usr/bin:/bin" LANG=C.UTF-8 TMPDIR="$TMP"
     ROS_HOME="$TMP/ros_home" ROS_MASTER_URI=unset bash -c)
cd "$TMP"
"${RUN[@]}" "source '$PREFIX/setup.bash' && '$PY' - '$PREFIX'" <<'EOF'
import sys
from pathlib import Path

prefix = Path(sys.argv[1]).resolve()
import npfield_ros1
from npfield_ros1.resources import config_file, models_dir, share_dir

where = Path(npfield_ros1.__file__).resolve()
assert prefix in where.parents, "npfield_ros1 imported from %s, not from %s" % (where, prefix)
assert share_dir().resolve() == prefix / "share" / "npfield_ros1", share_dir()
for name in ("planners.yaml", "tracker.yaml", "sim.yaml", "footprints.yaml"):
    assert config_file(name).is_file(), name
import importlib

compiled = sorted(ext.name.split(".")[0] for ext in where.parent.glob("*.so"))  # built by catkin, installed beside
for name in compiled:
    importlib.import_module("npfield_ros1." + name)
from npfield_ros1.msg import DynamicObstacleArray  # noqa: F401  (generated and installed)
from npfield_ros1.cfg import NPFieldPlannerConfig  # noqa: F401  (dynamic_reconfigure)
from npfield_ros1.planners import create_planner, planner_config

planner = create_planner("npfield_ros1/NPFieldDynamicMLP",
                         planner_config("npfield_ros1/NPFieldDynamicMLP", config_file("planners.yaml")))
print("imported from %s; share %s; compiled modules %s; weights %s" % (
    where.parent, share_dir(), compiled, sorted(p.name for p in models_dir().glob("*.pt"))))
EOF
for node in $NODES; do  # every node executable of the package is installed
  exe=$PREFIX/lib/npfield_ros1/$node
  [ -x "$exe" ] || { echo "install check: $exe not installed" >&2; exit 1; }
  head -1 "$exe" | grep -qx '#!/usr/bin/env python3' || { echo "install check: $exe starts with $(head -1 "$exe")" >&2; exit 1; }
done

# A free port of our own: a master left over from elsewhere must not answer for the stack.
PORT=$("$PY" -c 'import socket; s = socket.socket(); s.bind(("localhost", 0)); print(s.getsockname()[1])')
RUN=("${RUN[@]/#ROS_MASTER_URI=*/ROS_MASTER_URI=http://localhost:$PORT}")
step "roslaunch npfield_ros1 sim_stack.launch (master port $PORT)"
setsid "${RUN[@]}" "source '$PREFIX/setup.bash' && exec roslaunch -p $PORT npfield_ros1 sim_stack.launch" \
  > "$TMP/roslaunch.log" 2>&1 &
LAUNCH_PID=$!
if ! "${RUN[@]}" "source '$PREFIX/setup.bash' && for i in \$(seq 100); do rostopic list > /dev/null 2>&1 && break; sleep 0.3; done
      timeout 60 rostopic echo -n1 /obstacles/header > /dev/null \
      && timeout 10 rostopic echo -n1 /front/scan/header > /dev/null && rospack find npfield_ros1"; then
  echo "install check: no /obstacles or /front/scan from the installed stack; roslaunch said:" >&2
  tail -40 "$TMP/roslaunch.log" >&2; exit 1
fi
if grep -q "Traceback\|process has died" "$TMP/roslaunch.log"; then
  echo "install check: a node failed:" >&2; tail -40 "$TMP/roslaunch.log" >&2; exit 1
fi
step "passed"
