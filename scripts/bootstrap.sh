#!/usr/bin/env bash
# Idempotent set-up: virtual environment with pinned dependencies, the CMake path fix
# for the ROS 2 wheels, and a colcon build of the workspace. Each step is skipped when
# its inputs are unchanged, so a re-run with nothing changed takes about a second.
# Source this file (it exports the environment) or run it for its side effects.
set -euo pipefail

WS="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${CURTAINBOT_VENV:-$WS/.venv}"
PYTHON="${PYTHON:-python3}"
PIP_VERSION="26.3"

log() { printf '[bootstrap] %s\n' "$*" >&2; }

hash_of() { cat "$@" | sha256sum | cut -c1-16; }  # content only: one venv may serve several checkouts

# 1. Virtual environment with the pinned closure of requirements.lock.
lock_hash="$(hash_of "$WS/requirements.lock")"
if [[ ! -x "$VENV/bin/python" || "$(cat "$VENV/.requirements-hash" 2>/dev/null)" != "$lock_hash" ]]; then
  log "creating virtual environment $VENV (pinned: requirements.lock)"
  "$PYTHON" -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "pip==$PIP_VERSION"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$WS/requirements.lock" \
    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
  rm -f "$VENV/.cmake-fixed"
  echo "$lock_hash" > "$VENV/.requirements-hash"
fi

# 2. The wheels' exported CMake targets name the wheel builder's interpreter paths.
if [[ ! -f "$VENV/.cmake-fixed" ]]; then
  log "rewriting the wheel builder's paths in $VENV/share/**/*.cmake"
  "$VENV/bin/python" "$WS/scripts/fix_cmake_paths.py" "$VENV"
  touch "$VENV/.cmake-fixed"
fi

# 3. The venv is the ROS underlay.
export VIRTUAL_ENV="$VENV"
export PATH="$VENV/bin:$PATH"
export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"

# 4. colcon build when any package source changed (or the venv was rebuilt).
src_hash="$( (cd "$WS" && find src config colcon.meta -type f ! -name '*.pyc' ! -path '*/__pycache__/*' -print0 \
  | sort -z | xargs -0 sha256sum; echo "$lock_hash") | sha256sum | cut -c1-16)"
if [[ ! -f "$WS/install/setup.bash" || "$(cat "$WS/install/.source-hash" 2>/dev/null)" != "$src_hash" ]]; then
  log "colcon build"
  mkdir -p "$WS/log"
  # setup.py install never deletes: drop the installed Python packages so that a module
  # removed from src/ cannot linger in install/ (ament_python packages rebuild in seconds).
  # Their numba caches (*.nbi, *.nbc) are kept aside and put back: the install keeps the
  # sources' mtimes and numba recompiles only kernels whose source file changed.
  kept="$WS/build/.numba-cache"
  for package in "$WS"/src/*/setup.py; do
    name="$(basename "$(dirname "$package")")"
    for cache in "$WS/install/$name/lib/python3"*"/site-packages/$name/__pycache__"/*.nb[ic]; do
      if [[ -f "$cache" ]]; then mkdir -p "$kept/$name" && mv "$cache" "$kept/$name/"; fi
    done
    rm -rf "$WS/install/$name/lib/python3"*"/site-packages/$name" "$WS/build/$name"
  done
  (cd "$WS" && colcon --log-base log build --metas colcon.meta \
     --event-handlers console_cohesion- summary+ status- >"$WS/log/colcon-build.out" 2>&1) || {
    cat "$WS/log/colcon-build.out" >&2; log "colcon build failed"; exit 1; }
  tail -n 3 "$WS/log/colcon-build.out" >&2
  for saved in "$kept"/*; do
    [[ -d "$saved" ]] || continue
    name="$(basename "$saved")"
    for module in "$WS/install/$name/lib/python3"*"/site-packages/$name"; do
      if [[ -d "$module" ]]; then mkdir -p "$module/__pycache__" && mv "$saved"/*.nb[ic] "$module/__pycache__/"; fi
    done
    rm -rf "$saved"
  done
  # The numba kernels (WBC, cylinder set, support polygon) compile into install/'s
  # __pycache__ (~18 s from scratch); one controller constructed here does it, so no test
  # or node pays it.
  log "numba cache of the WBC kernels"
  (set +u; source "$WS/install/local_setup.bash"; python - <<'PY'
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_wbc.config import default_wbc_config_path, load_wbc_config
from curtainbot_wbc.controller import WholeBodyController

WholeBodyController(load_robot_config(default_config_path()), load_wbc_config(default_wbc_config_path()))
PY
  ) || log "numba cache warm-up failed: the first controller of each process compiles"
  echo "$src_hash" > "$WS/install/.source-hash"
fi

# 5. Overlay the workspace (colcon's setup scripts reference unset variables).
set +u
# shellcheck disable=SC1091
source "$WS/install/local_setup.bash"
set -u
