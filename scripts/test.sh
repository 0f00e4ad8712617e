#!/usr/bin/env bash
# The README's test command: bootstrap, then every package's tests and tests/ in one
# pytest run on the installed workspace. Fails when a test fails or when none ran.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/bootstrap.sh
source "$WS/scripts/bootstrap.sh"

# DDS stays on loopback, in a domain no other run holds.
# shellcheck source=scripts/ros_domain.sh
source "$WS/scripts/ros_domain.sh"
echo "[test] ROS_DOMAIN_ID=$ROS_DOMAIN_ID ROS_AUTOMATIC_DISCOVERY_RANGE=$ROS_AUTOMATIC_DISCOVERY_RANGE" >&2

cd "$WS"
# With a path as first argument, run just that; otherwise every suite (extra args go to pytest).
if [[ $# -gt 0 && -e "$1" ]]; then
  suites=()
else
  mapfile -t suites < <(ls -d src/*/test tests 2>/dev/null)
fi
set +e
python -m pytest "${suites[@]}" "$@"
status=$?
set -e
if [[ $status -eq 5 ]]; then
  echo "[test] FAILED: no test ran" >&2
  exit 1
fi
exit $status
