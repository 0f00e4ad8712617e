#!/usr/bin/env bash
# The README's main-job command. Bootstraps, then runs the whole graph in simulation on the
# mock CAN bus: the 100 kg wall panel docked while the trunk walks along the facade
# (scenario wall_walking of config/scenarios.yaml), with a progress line, a recorded bag
# (MCAP), the driver's CAN log, a report with plots and summary.json under runs/<time>_wall_walking/.
# Extra arguments go to run_scenario (e.g. another scenario: bash scripts/run.sh ceiling).
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/bootstrap.sh
source "$WS/scripts/bootstrap.sh"
# shellcheck source=scripts/ros_domain.sh
source "$WS/scripts/ros_domain.sh"
scenario="${1:-wall_walking}"
[[ $# -gt 0 ]] && shift
echo "[run] main job: scenario $scenario in simulation (ROS_DOMAIN_ID=$ROS_DOMAIN_ID); a few minutes on 2 cores"
cd "$WS"
exec "$WS/install/curtainbot_bringup/lib/curtainbot_bringup/run_scenario" "$scenario" --output "$WS/runs" "$@"
