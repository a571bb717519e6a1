#!/usr/bin/env bash
# process_dataset on generated tiny datasets (EuRoC folder with a missing and a corrupt
# frame, phone recording with a bad IMU row, a rosbag made by dataset_player --to-bag when
# that tool is built) and on ../shared/data/euroc_micro when present: output files and
# their formats; bad input exits non-zero with a one-line reason.
# usage: test_process_dataset.sh BUILD_DIR
set -uo pipefail
BUILD=${1:?usage: test_process_dataset.sh BUILD_DIR}
HERE="$(cd "$(dirname "$0")" && pwd)"
SRC="$(cd "$HERE/../.." && pwd)"
BIN="$BUILD/devel/lib/thin_wire_vo"
PD="$BIN/process_dataset"
[ -x "$PD" ] || { echo "FAIL: $PD not built"; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
PASS=0
FAIL=0
ok() { PASS=$((PASS + 1)); echo "ok   $*"; }
bad() { FAIL=$((FAIL + 1)); echo "FAIL $*"; }

/usr/bin/python3 "$SRC/test/core/dataset/make_tiny_datasets.py" "$TMP/data" || { echo "FAIL: fixture generation"; exit 1; }

# Checks one output folder: $1 dir, $2 expected frames_total, $3 expected missing_file,
# $4 expected minimum processed frames.
check_outputs() {
  local dir=$1 total=$2 missing=$3 min_proc=$4 name=$5
  for f in trajectory.tum alerts.csv timing.csv summary.json; do
    [ -f "$dir/$f" ] || { bad "$name: no $f"; return; }
  done
  /usr/bin/python3 - "$dir" "$total" "$missing" "$min_proc" <<'EOF'
import json, re, sys
d, total, missing, min_proc = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
s = json.load(open(d + "/summary.json"))
for k in ["frames_total", "frames_processed", "frames_tracked", "frames_skipped", "resets", "fps",
          "stages", "image_size", "input_kind", "final", "params_file"]:
    assert k in s, "summary.json lacks " + k
for k in ["edges", "tracking", "mapping", "imu", "wires", "total"]:
    assert "median_ms" in s["stages"][k] and "p95_ms" in s["stages"][k], k
for k in ["scale_source", "scale", "scale_confidence", "gravity_known"]:
    assert k in s["final"], k
assert s["frames_total"] == total, "frames_total %d != %d" % (s["frames_total"], total)
assert s["frames_skipped"]["missing_file"] == missing, s["frames_skipped"]
assert s["frames_processed"] >= min_proc, "processed %d < %d" % (s["frames_processed"], min_proc)
assert isinstance(s["resets"]["count"], int) and isinstance(s["resets"]["events"], list)
traj = [l for l in open(d + "/trajectory.tum").read().splitlines() if l.strip()]
assert len(traj) == s["frames_tracked"], "%d poses vs %d tracked" % (len(traj), s["frames_tracked"])
num = r"-?\d+\.\d+"
for l in traj:
    assert re.fullmatch(r"\d+\.\d{9}( " + num + "){7}", l), "bad TUM line: " + l
    q = [float(x) for x in l.split()[4:]]
    assert abs(sum(x * x for x in q) - 1) < 1e-6, "quaternion not unit: " + l
al = open(d + "/alerts.csv").read().splitlines()
assert al[0] == "t,id,level,distance,bearing,height,time_to_contact,confidence", al[0]
assert all(len(r.split(",")) == 8 for r in al[1:])
tm = open(d + "/timing.csv").read().splitlines()
cols = tm[0].split(",")
for c in ["stamp", "edges_ms", "tracking_ms", "mapping_ms", "imu_ms", "wires_ms", "total_ms",
          "edge_points", "matched_points", "state", "scale"]:
    assert c in cols, "timing.csv lacks " + c
assert len(tm) - 1 == s["frames_processed"], "timing rows %d vs processed %d" % (len(tm) - 1, s["frames_processed"])
for r in tm[1:]:
    cells = r.split(",")
    assert len(cells) == len(cols), r
    for c in cells:
        if c:
            float(c)
EOF
  if [ $? -eq 0 ]; then ok "$name: outputs and formats"; else bad "$name: outputs and formats"; fi
}

# 1. EuRoC tiny folder: 24 listed, 1 missing, 1 corrupt -> 22 processed.
if "$PD" --input "$TMP/data/euroc" --out "$TMP/o1" --quiet 2> "$TMP/e1"; then
  ok "euroc tiny: exit 0"
  check_outputs "$TMP/o1" 24 1 22 "euroc tiny"
  grep -q "missing frame" "$TMP/e1" && ok "euroc tiny: missing frame warned" || bad "euroc tiny: no warning for the missing frame"
else
  bad "euroc tiny: exit $? ($(tail -1 "$TMP/e1"))"
fi

# 2. phone recording with a bad CSV row (line 5), --no-imu and --max-frames too.
if "$PD" --input "$TMP/data/phone" --out "$TMP/o2" --quiet 2> "$TMP/e2"; then
  ok "phone: exit 0"
  check_outputs "$TMP/o2" 24 0 24 "phone"
  grep -q "imu.csv:5:" "$TMP/e2" && ok "phone: bad CSV row reported with its line" || bad "phone: bad row not reported ($(cat "$TMP/e2"))"
else
  bad "phone: exit $? ($(tail -1 "$TMP/e2"))"
fi
if "$PD" --input "$TMP/data/phone" --out "$TMP/o3" --no-imu --max-frames 5 --quiet 2> /dev/null &&
   /usr/bin/python3 -c "import json,sys; s=json.load(open('$TMP/o3/summary.json')); sys.exit(0 if s['frames_given']==5 and s['use_imu'] is False and s['stopped_at_max_frames'] else 1)"; then
  ok "--no-imu --max-frames 5"
else
  bad "--no-imu --max-frames 5"
fi

# 3. rosbag written by dataset_player --to-bag (when built).
if [ -x "$BIN/dataset_player" ]; then
  if "$BIN/dataset_player" --to-bag "$TMP/data/euroc" "$TMP/t.bag" > /dev/null 2>&1 &&
     "$PD" --input "$TMP/t.bag" --out "$TMP/o4" --quiet 2> "$TMP/e4"; then
    check_outputs "$TMP/o4" 22 0 22 "rosbag"
  else
    bad "rosbag: $(tail -1 "$TMP/e4" 2>/dev/null)"
  fi
else
  echo "skip rosbag case: dataset_player not built"
fi

# 4. real EuRoC micro (static camera), all 95 frames.
MICRO="${TWV_SHARED_DATA:-$SRC/../shared/data}/euroc_micro"
if [ -d "$MICRO" ]; then
  if "$PD" --input "$MICRO" --out "$TMP/o5" --quiet 2> "$TMP/e5"; then
    check_outputs "$TMP/o5" 95 0 95 "euroc_micro"
    # The camera stands still: the published position stays within 5 cm of the first one,
    # also before the gyro bias is known (an overconfident biased gyro prior made it drift
    # 0.15 m in the first 0.85 s).
    if drift=$(/usr/bin/python3 - "$TMP/o5/trajectory.tum" <<'EOF2'
import sys, math
p = [list(map(float, l.split()[1:4])) for l in open(sys.argv[1]) if l.strip() and not l.startswith('#')]
d = max(math.dist(q, p[0]) for q in p)
print(f"{d:.4f}")
sys.exit(0 if d <= 0.05 else 1)
EOF2
); then
      ok "euroc_micro: static camera, max displacement $drift m"
    else
      bad "euroc_micro: static camera drifted $drift m (> 0.05)"
    fi
  else
    bad "euroc_micro: $(tail -1 "$TMP/e5")"
  fi
else
  echo "skip euroc_micro: $MICRO absent"
fi

# 5. bad input: non-zero exit, one line on stderr, no crash.
expect_fail() {
  local name=$1
  shift
  "$@" > /dev/null 2> "$TMP/err"
  local rc=$?
  local lines
  lines=$(grep -c . "$TMP/err")
  if [ $rc -ne 0 ] && [ $rc -lt 128 ] && [ "$lines" -eq 1 ]; then
    ok "bad input: $name -> exit $rc: $(cat "$TMP/err")"
  else
    bad "bad input: $name -> exit $rc, $lines stderr lines: $(head -3 "$TMP/err")"
  fi
}
head -c 3000 /dev/urandom > "$TMP/corrupt.bag"
: > "$TMP/empty.bag"
mkdir -p "$TMP/emptydir"
expect_fail "missing input" "$PD" --input "$TMP/nope" --out "$TMP/x"
expect_fail "no --out" "$PD" --input "$TMP/data/euroc"
expect_fail "no --input" "$PD" --out "$TMP/x"
expect_fail "unknown option" "$PD" --input "$TMP/data/euroc" --out "$TMP/x" --frobnicate
expect_fail "corrupt bag" "$PD" --input "$TMP/corrupt.bag" --out "$TMP/x"
expect_fail "empty bag" "$PD" --input "$TMP/empty.bag" --out "$TMP/x"
expect_fail "empty folder" "$PD" --input "$TMP/emptydir" --out "$TMP/x"
expect_fail "bad --max-frames" "$PD" --input "$TMP/data/euroc" --out "$TMP/x" --max-frames abc
expect_fail "missing config" "$PD" --input "$TMP/data/euroc" --out "$TMP/x" --config "$TMP/none.yaml"
expect_fail "value missing" "$PD" --input
expect_fail "missing oracle file" "$PD" --input "$TMP/data/euroc" --out "$TMP/x" --oracle-motion "$TMP/none.tum"
echo "0.0 0 0 0 0 0 0 1" > "$TMP/gt.tum"
expect_fail "bad --oracle-part" "$PD" --input "$TMP/data/euroc" --out "$TMP/x" --oracle-motion "$TMP/gt.tum" --oracle-part speed
expect_fail "bad --oracle-after" "$PD" --input "$TMP/data/euroc" --out "$TMP/x" --oracle-motion "$TMP/gt.tum" --oracle-after -1
# --oracle-motion with poses at no frame stamp: runs as without, says so, writes oracle.csv.
if "$PD" --input "$TMP/data/euroc" --out "$TMP/o9" --oracle-motion "$TMP/gt.tum" --quiet 2> "$TMP/e9" &&
  grep -q "oracle motion never used" "$TMP/e9" &&
  [ "$(head -1 "$TMP/o9/oracle.csv")" = "t,log_t_ratio,direction_deg,rotation_deg" ]; then
  ok "--oracle-motion without matching stamps"
else
  bad "--oracle-motion without matching stamps: $(tail -2 "$TMP/e9")"
fi
expect_fail "image topic absent" "$PD" --input "$TMP/t.bag" --out "$TMP/x" --image-topic /nope
"$PD" --help | grep -q "usage: process_dataset" && ok "--help" || bad "--help"

echo "$PASS passed, $FAIL failed"
[ $FAIL -eq 0 ]
