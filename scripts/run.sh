#!/usr/bin/env bash
# The README's main-job command. Bootstraps, then runs the most complete job that exists.
# Until the closed-loop simulation lands (issue 7: the whole graph in MuJoCo on the mock
# CAN bus, installing a wall panel while walking, with a bag and a report), that is the
# robot-model report: reach, installation height, strokes and hydraulic torque reserve
# of the arm with the 100 kg panel, from the generated URDF in Pinocchio.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/bootstrap.sh
source "$WS/scripts/bootstrap.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( ($$ % 90) + 10 ))}"

run_dir="$WS/runs/$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$run_dir"
echo "[run] main job: robot-model report (the simulation job replaces it when issue 7 lands)"
"$WS/install/curtainbot_model/lib/curtainbot_model/model_report" --output "$run_dir/model_report.json"
echo "[run] report: $run_dir/model_report.json"
