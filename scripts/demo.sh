#!/usr/bin/env bash
# Demo of cdpr_monitor. Placeholder until the simulator, certifier and analysis land:
# sets the environment up (scripts/setup.sh) and shows the command-line interface.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$REPO/scripts/setup.sh"

echo
echo "[demo] The end-to-end demo (simulated winches -> certifier -> recorded bag -> analysis)"
echo "[demo] arrives with later work. For now, the CLI that it will use:"
echo "[demo] \$ .venv/bin/cdpr-monitor --help"
"$REPO/.venv/bin/cdpr-monitor" --help
