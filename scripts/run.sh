#!/usr/bin/env bash
# The README's main-job command: startrackd on its built-in simulated camera, with live
# attitude shown by `startrack monitor`.
#
# Installs what is missing (scripts/setup.sh), builds, builds the star catalog and the 10 deg
# pattern database once into build/state (wide-10deg.stpdb, also as patterns.stpdb: the name
# the programs default to), writes a demo configuration there (the sim source:
# a ship rolling and pitching at the seed paper's site, E 121d23'40" N 38d31'20", with the
# sensor of config/sensors/wide-10deg.yaml), starts startrackd, and prints its attitude and
# health for DURATION seconds (default 30), then stops it with SIGTERM.
# DDS stays on loopback (config/cyclonedds-loopback.xml) unless CYCLONEDDS_URI is set.
# Extra arguments go to `startrack monitor` (e.g. --json).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
"$root/scripts/build.sh"
build_dir="${BUILD_DIR:-$root/build}"
startrack="$build_dir/tools/startrack/startrack"
startrackd="$build_dir/daemon/startrackd"
state="$build_dir/state"
duration="${DURATION:-30}"
export CYCLONEDDS_URI="${CYCLONEDDS_URI:-file://$root/config/cyclonedds-loopback.xml}"
mkdir -p "$state"
[[ -f "$state/catalog.stcat" ]] || "$startrack" catalog build --out "$state/catalog.stcat"
[[ -f "$state/wide-10deg.stpdb" ]] ||
  "$startrack" db build --catalog "$state/catalog.stcat" --fov-min 8 --fov-max 12 \
    --mag-limit 7 --out "$state/wide-10deg.stpdb"
# The name the programs default to in a state directory: the CLI on these files
# (STARTRACK_STATE_DIR=build/state startrack solve IMAGE) finds the demo's database.
[[ -e "$state/patterns.stpdb" ]] || ln -s wide-10deg.stpdb "$state/patterns.stpdb"
config="$state/startrackd-demo.yaml"
cat >"$config" <<YAML
# Written by scripts/run.sh: startrackd on the sim source (reference: docs/operations.md).
sensor_id: demo
state_dir: $state
catalog: $state/catalog.stcat
database: $state/wide-10deg.stpdb
sensor_model:
  type: physical
  width_px: 1024
  height_px: 1024
  fov_deg: 10.0
  # The simulated lens and mounting (config/sensors/wide-10deg.yaml): as if calibrated.
  params: {k1: -0.05, p1: 1.0e-5, rx_arcsec: 60.0, ry_arcsec: 30.0, rz_arcsec: -90.0}
site: {lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}
# The air the simulated camera looks through: yaw/pitch/roll are corrected for its refraction.
weather: {pressure_hpa: 1013.0, temperature_c: 5.0, relative_humidity: 0.6}
solver: {gain_e_per_adu: 0.5}   # the simulated detector's gain (config/sensors/wide-10deg.yaml)
source:
  type: sim
  sim:
    sensor_file: $root/config/sensors/wide-10deg.yaml
    catalog: $state/catalog.stcat
    frame_rate_hz: 2.0
    truth_file: $state/demo-truth.jsonl
    site: {lon_deg: 121.394444, lat_deg: 38.522222, height_m: 50.0}
    weather: {pressure_hpa: 1013.0, temperature_c: 5.0, relative_humidity: 0.6}
    motion: {profile: ship, heading_deg: 30.0, roll_amplitude_deg: 3.0, roll_period_s: 12.0,
             pitch_amplitude_deg: 1.5, pitch_period_s: 9.0}
YAML
"$startrackd" --check-config --config "$config"
"$startrackd" --config "$config" 2>"$state/startrackd-demo.log" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null || true; wait $daemon 2>/dev/null || true' EXIT
echo "startrackd running (pid $daemon, log $state/startrackd-demo.log); attitude for ${duration} s:"
"$startrack" monitor --sensor-id demo --timeout "$duration" "$@" || true
kill -TERM $daemon
wait $daemon && echo "startrackd stopped cleanly"
echo "the CLI on the demo's catalog and database: STARTRACK_STATE_DIR=$state $startrack solve IMAGE"
trap - EXIT
