#!/usr/bin/env bash
# Record the outputs of a fixed set of commands into DIR, to check that a restructuring changes no behaviour:
#   bash benchmarks/behaviour_snapshot.sh /tmp/before   (on the old commit)
#   bash benchmarks/behaviour_snapshot.sh /tmp/after    (on the new one)
#   diff -r /tmp/before /tmp/after
# Timing-dependent fields (elapsed seconds, dates, versions) and the URDF's comments are dropped before the
# comparison.
set -euo pipefail
out=${1:?usage: behaviour_snapshot.sh DIR}
SPM=${SPM:-spm-pin}
rm -rf "$out"; mkdir -p "$out"
$SPM study run studies/wu2014-quick.toml --out "$out/quick" --quiet --workers 1 >/dev/null
for id in i ii iii; do
  $SPM evaluate studies/wu2014-id-$id.toml --json > "$out/evaluate-id-$id.json"
done
$SPM simulate studies/wu2014-validation.toml --out "$out/validation" >/dev/null
$SPM stiffness studies/wu2014-id-i.toml --json > "$out/stiffness-id-i.json"
$SPM kinematics studies/wu2014-id-i.toml --orientation 30 45 0 --inputs -100 -90 -140 --json > "$out/kinematics-id-i.json"
$SPM urdf export studies/wu2014-id-i.toml -o "$out/id-i.urdf"
# keep only what does not depend on the clock or the machine
mkdir -p "$out/compare"
cp "$out/quick/pareto.csv" "$out/quick/history.csv" "$out/compare/"
cp "$out"/evaluate-*.json "$out"/stiffness-id-i.json "$out"/kinematics-id-i.json "$out/compare/"
cp "$out/validation/trajectory.csv" "$out/compare/validation-trajectory.csv"
python3 - "$out/id-i.urdf" "$out/compare/id-i.urdf" <<'PY'
import re, sys
text = open(sys.argv[1], encoding="utf-8").read()
open(sys.argv[2], "w", encoding="utf-8").write(re.sub(r"<!--.*?-->", "", text, flags=re.S))  # comments are not behaviour
PY
python3 - "$out" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
def strip(d):
    if isinstance(d, dict):
        return {k: strip(v) for k, v in d.items() if not any(s in k for s in ("time", "elapsed", "version", "date", "seconds", "host", "backend"))}
    if isinstance(d, list):
        return [strip(v) for v in d]
    return d
for name, src in (("quick-summary.json", out / "quick/summary.json"), ("validation-summary.json", out / "validation/summary.json")):
    (out / "compare" / name).write_text(json.dumps(strip(json.loads(src.read_text())), indent=1, sort_keys=True))
PY
echo "snapshot in $out/compare"
