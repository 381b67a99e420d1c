# Sourced by scripts/demo and scripts/demo_video: roslaunch on a master of our own, on a free port, so that a demo
# neither needs nor disturbs a running roscore.
#
#   launch_on_own_master LOG PACKAGE FILE [ARG:=VALUE ...]
#
# exports ROS_MASTER_URI, starts `roslaunch -p PORT PACKAGE FILE ARGS` in the background with its output in LOG,
# ends it with SIGINT when the calling script exits, and returns once the master answers (at most 20 s).
launch_on_own_master() {
  local log="$1"
  shift
  local port
  port=$(/usr/bin/python3 -c 'from tactile_regrasp_common.testing import free_port; print(free_port())')
  export ROS_MASTER_URI="http://127.0.0.1:$port"
  roslaunch -p "$port" "$@" >"$log" 2>&1 &
  own_master_launch_pid=$!
  trap 'kill -INT $own_master_launch_pid 2>/dev/null; wait $own_master_launch_pid 2>/dev/null || true' EXIT
  for _ in $(seq 100); do rosnode list >/dev/null 2>&1 && return 0; sleep 0.2; done
  echo "launch_on_own_master: the master on port $port did not answer within 20 s (see $log)" >&2
  return 1
}
