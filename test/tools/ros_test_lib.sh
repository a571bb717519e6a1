# Sourced by the ROS tool tests (test_*.sh BUILD_DIR): a temp dir, cleanup of the roscore
# (CORE_PID) and of a node under test (NODE_PID) on exit, ok/bad counters, and the ROS
# environment of BUILD (PATH pinned to Debian's python3, private ROS_HOME).
# Needs BUILD set; sets TMP, CORE_PID, NODE_PID, PASS, FAIL.
TMP=$(mktemp -d)
CORE_PID=""
NODE_PID=""
cleanup() {
  [ -n "$NODE_PID" ] && kill "$NODE_PID" 2>/dev/null
  [ -n "$CORE_PID" ] && kill "$CORE_PID" 2>/dev/null && wait "$CORE_PID" 2>/dev/null
  rm -rf "$TMP"
}
trap cleanup EXIT
PASS=0
FAIL=0
ok() { PASS=$((PASS + 1)); echo "ok   $*"; }
bad() { FAIL=$((FAIL + 1)); echo "FAIL $*"; }
export PATH=/usr/bin:$PATH ROS_HOME="$TMP/ros" ROS_HOSTNAME=localhost
ros_env() {  # setup.bash reads unset variables: not under set -u
  set +u
  # shellcheck disable=SC1091
  source "$BUILD/devel/setup.bash"
  set -u
}
start_roscore() {  # private master on a random port (CORE_PID, ROS_MASTER_URI); exit 1 if it fails
  PORT=$((20000 + RANDOM % 20000))
  export ROS_MASTER_URI=http://localhost:$PORT
  roscore -p "$PORT" > "$TMP/roscore.log" 2>&1 &
  CORE_PID=$!
  online() { /usr/bin/python3 -c "import rosgraph,sys; sys.exit(0 if rosgraph.is_master_online() else 1)" 2>/dev/null; }
  # Up to ~60 s: on a loaded 2-core machine roscore has taken more than 20 s to come up.
  for _ in $(seq 300); do online && break; sleep 0.2; done
  online || {
    bad "roscore did not start: $(tail -3 "$TMP/roscore.log" | tr '\n' ' ')"
    echo "$PASS passed, $FAIL failed"
    exit 1
  }
}
