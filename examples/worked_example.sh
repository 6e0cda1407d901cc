#!/usr/bin/env bash
# The worked example of docs/cli.md: three simulated RAX-like passes; calibrate set 1 at every
# model level; apply it to set 2 as a stream; cross-validate on all three.
# Usage: examples/worked_example.sh [path/to/magcal] [work-dir]
set -euo pipefail
MAGCAL=${1:-build/bin/magcal}
MAGCAL=$(cd "$(dirname "$MAGCAL")" && pwd)/$(basename "$MAGCAL")
WORK=${2:-$(mktemp -d)}
mkdir -p "$WORK" && cd "$WORK"
echo "# working in $WORK"

# Three passes, each starting three hours after the previous one (another part of the orbit).
for s in 1 2 3; do
  "$MAGCAL" simulate --seed "$s" --start "2010-12-01T0$((3 * (s - 1))):00:00Z" -o "pass$s.csv"
done
"$MAGCAL" calibrate pass1.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --level all -o cal.json
"$MAGCAL" apply cal.json < pass2.csv > pass2_calibrated.csv
echo "# pass2_calibrated.csv: $(wc -l < pass2_calibrated.csv) lines, columns bx_cal_nT,by_cal_nT,bz_cal_nT,b_cal_nT appended"
"$MAGCAL" validate cal.json pass1.csv pass2.csv pass3.csv
