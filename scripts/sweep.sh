#!/usr/bin/env bash
# Soundness sweep (cdpr_tools.sweep): 20 random smooth trajectories (Fourier paths, timed
# waypoints with holds, sampled pose tables: --kinds) on CoGiRo and on the
# 6-cable robot, every FEASIBLE segment verdict checked at several times by the float
# quasi-static reference (energy minimisation, Newton on the verdict's configuration, 6-subset
# enumeration). Prints one line per run and the figures, starting with
#   checked N segments (M samples), disagreements D
# Exits 1 if D > 0. Takes several minutes. Extra arguments go to the sweep, e.g.
#   scripts/sweep.sh --trajectories 4 --duration 0.05 --seed 7 --robots cogiro.yaml,robot_12cable.yaml
#   scripts/sweep.sh --bounds random   (measured inputs: random bounds per run, corner histories checked)
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO"
for arg in "$@"; do
  case "$arg" in
    -h|--help)  # the script's own lines, then (if built) the module's options; no setup
      sed -n '2,10p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
      if [ -x "$REPO/.venv/bin/python" ]; then
        echo
        set +u
        # shellcheck disable=SC1091
        . "$REPO/.venv/bin/cdpr-env"
        set -u
        exec python -m cdpr_tools.sweep --help
      fi
      echo "(run scripts/setup.sh first for the full list of options)"
      exit 0 ;;
  esac
done
"$REPO/scripts/setup.sh"
set +u
# shellcheck disable=SC1091
. "$REPO/.venv/bin/cdpr-env"
set -u
exec python -m cdpr_tools.sweep --trajectories 20 --duration 0.2 --kinds fourier,waypoints,table "$@"
