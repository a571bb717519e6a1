#!/usr/bin/python3
"""Writes tiny datasets for the tool tests: an EuRoC folder and a phone recording.

usage: make_tiny_datasets.py OUT_DIR

Frames are a textured plane translating sideways (so the pipeline has edges and motion);
the EuRoC folder lists one frame that is missing on disk and has one corrupt PNG; the
phone recording has an IMU CSV with one unreadable row.
"""
import os
import sys

import cv2
import numpy as np

W, H, N = 320, 240, 24
T0_NS = 1583412345000000000
DT_NS = 50_000_000  # 20 Hz


def texture():
    rng = np.random.default_rng(7)
    img = np.zeros((H * 2, W * 3), np.float32)
    for _ in range(120):  # rectangles of random grey give long straight edges
        x, y = rng.integers(0, W * 3 - 40), rng.integers(0, H * 2 - 40)
        w, h = rng.integers(10, 80), rng.integers(10, 80)
        img[y:y + h, x:x + w] = rng.uniform(0, 255)
    return cv2.GaussianBlur(img, (0, 0), 1.2)


def frame(tex, k):
    x0 = 40 + 2 * k  # 2 px per frame
    return np.clip(tex[60:60 + H, x0:x0 + W], 0, 255).astype(np.uint8)


def imu_rows(n_frames):
    rows = []
    t = T0_NS - 20_000_000
    while t <= T0_NS + n_frames * DT_NS:
        rows.append((t, 0.001, -0.002, 0.0005, 0.05, -9.80, 0.10))
        t += 5_000_000
    return rows


def euroc(root, tex):
    cam0 = os.path.join(root, "mav0", "cam0")
    imu0 = os.path.join(root, "mav0", "imu0")
    os.makedirs(os.path.join(cam0, "data"), exist_ok=True)
    os.makedirs(imu0, exist_ok=True)
    with open(os.path.join(cam0, "sensor.yaml"), "w") as f:
        f.write("%%YAML:1.0\nsensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
                "  data: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,"
                " 0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\nresolution: [%d, %d]\n"
                "camera_model: pinhole\nintrinsics: [250.0, 250.0, 159.5, 119.5]\n"
                "distortion_model: radial-tangential\n"
                "distortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n" % (W, H))
    with open(os.path.join(imu0, "sensor.yaml"), "w") as f:
        f.write("%YAML:1.0\nsensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n"
                "  data: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0,"
                " 0.0, 0.0, 0.0, 1.0]\nrate_hz: 200\n")
    with open(os.path.join(cam0, "data.csv"), "w") as f:
        f.write("#timestamp [ns],filename\n")
        for k in range(N):
            t = T0_NS + k * DT_NS
            f.write("%d,%d.png\n" % (t, t))
            path = os.path.join(cam0, "data", "%d.png" % t)
            if k == 10:
                continue  # listed, missing
            if k == 15:
                with open(path, "wb") as g:
                    g.write(b"\x89PNG\r\n\x1a\nthis is not a png")
                continue
            cv2.imwrite(path, frame(tex, k))
    with open(os.path.join(imu0, "data.csv"), "w") as f:
        f.write("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n")
        for r in imu_rows(N):
            f.write("%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n" % r)


def phone(root, tex):
    os.makedirs(os.path.join(root, "frames"), exist_ok=True)
    for k in range(N):
        t = (T0_NS + k * DT_NS) / 1e9
        cv2.imwrite(os.path.join(root, "frames", "%.6f.jpg" % t),
                    cv2.cvtColor(frame(tex, k), cv2.COLOR_GRAY2BGR), [cv2.IMWRITE_JPEG_QUALITY, 95])
    with open(os.path.join(root, "camera.yaml"), "w") as f:
        f.write("image_width: %d\nimage_height: %d\ncamera_name: phone\n"
                "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [250, 0, 159.5, 0, 250, 119.5, 0, 0, 1]\n"
                "distortion_model: plumb_bob\n"
                "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n" % (W, H))
    with open(os.path.join(root, "imu.csv"), "w") as f:
        f.write("timestamp,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z\n")
        for i, r in enumerate(imu_rows(N)):
            if i == 3:
                f.write("%.6f,broken\n" % (r[0] / 1e9))  # line 5
            f.write("%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n" % ((r[0] / 1e9,) + r[1:]))


def main():
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    out = sys.argv[1]
    tex = texture()
    euroc(os.path.join(out, "euroc"), tex)
    phone(os.path.join(out, "phone"), tex)
    return 0


if __name__ == "__main__":
    sys.exit(main())
