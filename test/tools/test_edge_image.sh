#!/usr/bin/env bash
# Tool test of edge_image. argv[1] = build directory.
# A generated image (thin dark line + a bright bar + a step edge, anti-aliased, noisy)
# must give a wire mask on the line and the bar but not on the step edge; bad inputs must
# fail with a non-zero exit and a one-line reason.
set -euo pipefail
BUILD="${1:?usage: test_edge_image.sh BUILD_DIR}"
TOOL="$(find "$BUILD" -type f -name edge_image -perm -u+x | head -n1)"
[ -n "$TOOL" ] || { echo "FAIL: edge_image not found under $BUILD"; exit 1; }
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
PY=/usr/bin/python3

"$TOOL" --help | grep -q -- "--input" || { echo "FAIL: --help"; exit 1; }

$PY - "$TMP/scene.png" <<'EOF'
import sys, numpy as np, cv2
from math import erf, sqrt
h, w = 240, 320
y, x = np.mgrid[0:h, 0:w].astype(np.float64)
phi = np.vectorize(lambda u: 0.5 * (1 + erf(u / sqrt(2))))
def band(u, width):  # anti-aliased band of `width` px centred on u = 0
    return phi((u + width / 2) / 0.5) - phi((u - width / 2) / 0.5)
img = np.full((h, w), 170.0)
img -= 110 * band(x - (60 + 0.15 * y), 2.0)          # thin dark line, slightly tilted
img += 70 * band(x - (160 - 0.1 * y), 3.0)           # bright bar
img -= 60 * phi((x - 250.3) / 0.5)                   # step edge (not thin)
img += np.random.default_rng(5).normal(0, 2, img.shape)
cv2.imwrite(sys.argv[1], np.clip(np.rint(img), 0, 255).astype(np.uint8))
EOF

"$TOOL" --input "$TMP/scene.png" --output "$TMP/mask.png" --edges "$TMP/all.png" 2> "$TMP/log" \
  || { echo "FAIL: edge_image on a valid image"; cat "$TMP/log"; exit 1; }
cat "$TMP/log"
$PY - "$TMP/mask.png" "$TMP/all.png" <<'EOF'
import sys, numpy as np, cv2
m = cv2.imread(sys.argv[1], cv2.IMREAD_UNCHANGED)
a = cv2.imread(sys.argv[2], cv2.IMREAD_UNCHANGED)
assert m is not None and m.shape == (240, 320) and m.dtype == np.uint8, "mask format"
assert set(np.unique(m)) <= {0, 255}, "mask values"
ys, xs = np.nonzero(m)
line = np.abs(xs - (60 + 0.15 * ys)) < 4
bar = np.abs(xs - (160 - 0.1 * ys)) < 4
rows_line = len(set(ys[line])); rows_bar = len(set(ys[bar]))
print(f"mask: {len(xs)} px, line rows {rows_line}, bar rows {rows_bar}, elsewhere {int((~line & ~bar).sum())}")
assert rows_line > 200, "thin dark line not labelled"
assert rows_bar > 200, "bright bar not labelled"
assert (~line & ~bar).sum() == 0, "wire label off the thin structures"
step = np.abs(np.nonzero(a)[1] - 250.3) < 2
assert step.sum() > 200, "step edge missing from --edges"
EOF

# Bad inputs: non-zero exit and a one-line reason.
for args in "--input $TMP/missing.png --output $TMP/x.png" "--input $TMP/scene.png" \
            "--bogus 1" "--input $TMP/scene.png --output $TMP/x.png --config $TMP/missing.yaml"; do
  if "$TOOL" $args 2> "$TMP/err"; then echo "FAIL: exit 0 for: $args"; exit 1; fi
  [ "$(wc -l < "$TMP/err")" -eq 1 ] || { echo "FAIL: not one line for: $args"; cat "$TMP/err"; exit 1; }
done
printf 'not an image' > "$TMP/garbage.png"
if "$TOOL" --input "$TMP/garbage.png" --output "$TMP/x.png" 2> "$TMP/err"; then
  echo "FAIL: exit 0 on a garbage file"; exit 1
fi
grep -q "cannot read image" "$TMP/err" || { echo "FAIL: reason"; cat "$TMP/err"; exit 1; }
echo "PASS"
