#!/usr/bin/env bash
# Fuzzes the dataset text parsers (IMU CSV, EuRoC data.csv / file-name stamps, EuRoC
# sensor.yaml + camera_calibration YAML) with libFuzzer for a bounded time each.
# Needs Debian's clang and libclang-rt-14-dev (scripts/setup.sh installs them); the targets
# are compiled here with clang, never by the default (gcc) CMake build.
# usage: bench/fuzz_readers.sh [SECONDS_PER_TARGET=45] [WORK_DIR=build_fuzz]
# Exit: 0 no finding, 1 a target crashed (reproducer kept in WORK_DIR/artifacts/).
set -uo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-45}
WORK=${2:-build_fuzz}
CXX=${FUZZ_CXX:-clang++}
if ! command -v "$CXX" > /dev/null; then
  echo "fuzz_readers: $CXX not found (apt-get install clang libclang-rt-14-dev)"
  exit 2
fi
mkdir -p "$WORK/artifacts"
FLAGS=(-std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
       -Iinclude -isystem /usr/include/eigen3)
SRCS=(src/dataset/parsers.cpp src/core/common/camera.cpp)

# Seed corpora: real-looking files of each format.
seed() { mkdir -p "$WORK/corpus_$1"; printf '%b' "$3" > "$WORK/corpus_$1/$2"; }
seed imu_csv euroc '#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n1403715273262142976,-0.0020943951023931952,0.017453292519943295,0.07749261878854824,9.0874956666666655,0.13075533333333333,-3.6938381666666662\n1403715273267142912,-0.0013962634015954637,0.019547687622336492,0.07819075048934597,9.0793234583333327,0.122583125,-3.6938381666666662\n'
seed imu_csv phone 'time(s);accX(g);accY(g);accZ(g);gyroX(deg/s);gyroY(deg/s);gyroZ(deg/s)\n10.000;0;0;1;90;0;0\n10.010;0;0.5;1;0;180;0\n9.99;x;1;2\n'
seed imu_csv android 'timestamp_ms,angular_velocity_x,angular_velocity_y,angular_velocity_z,linear_acceleration_x,linear_acceleration_y,linear_acceleration_z\n1000,0.1,0.2,0.3,1,2,3\n1010,0.1,0.2,0.3,1,2,3\n'
seed imu_csv short 't ax ay az wx wy wz\n123456000000 1 2 3 4 5 6\n123461000000 1 2 3 4 5 6\n'
seed euroc_csv data '#timestamp [ns],filename\n1403715273262142976,1403715273262142976.png\n1403715273312143104,1403715273312143104.png\nbad\n'
seed euroc_csv stem '1583412345.123456'
seed yaml cam '%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n         0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\nresolution: [752, 480]\ncamera_model: pinhole\nintrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv\ndistortion_model: radial-tangential\ndistortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n'
seed yaml calib 'image_width: 752\nimage_height: 480\ncamera_name: phone\ncamera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 376, 0, 501, 240, 0, 0, 1]\ndistortion_model: plumb_bob\ndistortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.1, 0.01, 0.001, 0.002, 0.0005]\nT_cam_imu: [[0, -1, 0, 0.01], [-1, 0, 0, 0.02], [0, 0, -1, 0.03], [0, 0, 0, 1]]\n'
seed yaml kalibr 'cam0:\n  camera_model: pinhole\n  intrinsics: [400, 401, 320, 240]\n  distortion_model: radtan\n  distortion_coeffs: [0.1, -0.01, 0, 0]\n  resolution: [640, 480]\n  T_cam_imu:\n  - [1, 0, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, 1]\n'

status=0
for t in imu_csv euroc_csv yaml; do
  exe="$WORK/fuzz_$t"
  if ! "$CXX" "${FLAGS[@]}" "bench/fuzz_$t.cpp" "${SRCS[@]}" -lyaml-cpp -o "$exe" 2> "$WORK/build_$t.log"; then
    echo "fuzz_readers: cannot build fuzz_$t (see $WORK/build_$t.log; libclang-rt-14-dev missing?)"
    tail -3 "$WORK/build_$t.log"
    exit 2
  fi
  echo "== fuzz_$t: ${SECS} s"
  "$exe" "$WORK/corpus_$t" -max_total_time="$SECS" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$WORK/artifacts/${t}_" -print_final_stats=1 > "$WORK/run_$t.log" 2>&1
  rc=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$WORK/run_$t.log" | grep -o '[0-9]*$')
  cov=$(grep -o 'cov: [0-9]*' "$WORK/run_$t.log" | tail -1)
  if [ $rc -eq 0 ]; then
    echo "   no finding: ${runs:-?} inputs, $cov, corpus $(ls "$WORK/corpus_$t" | wc -l) files"
  else
    status=1
    echo "   FINDING (exit $rc): $(grep -m1 -E 'ERROR|SUMMARY|deadly' "$WORK/run_$t.log")"
    ls "$WORK/artifacts/${t}_"* 2>/dev/null | sed 's/^/   reproducer: /'
  fi
done
exit $status
