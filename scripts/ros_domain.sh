# Sourced by run.sh and test.sh: DDS on loopback, in a ROS domain no other run on this machine
# holds. Each run takes the lock file of its domain for its lifetime (the lock's descriptor is
# inherited by every process it starts and released when the last of them exits), so two runs
# side by side (a `make test` next to a `make run`) never see each other's nodes. An explicit
# ROS_DOMAIN_ID is kept as given. Fast DDS accepts domains 0..101 on the default ports.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
if [[ -z "${ROS_DOMAIN_ID:-}" ]]; then
  _lock_dir="${XDG_RUNTIME_DIR:-/tmp}"
  for _k in $(seq 0 89); do
    _domain=$(( 10 + ($$ + _k) % 90 ))
    exec {_domain_fd}>"$_lock_dir/curtainbot-ros-domain-$_domain.lock"
    if flock -n "$_domain_fd"; then
      export ROS_DOMAIN_ID=$_domain
      break
    fi
    exec {_domain_fd}>&-
  done
  if [[ -z "${ROS_DOMAIN_ID:-}" ]]; then
    echo "[ros_domain] every ROS domain 10..99 is held by another run" >&2
    exit 1
  fi
  unset _lock_dir _k _domain
fi
