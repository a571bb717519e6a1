# Example calibration of a 640x480 USB webcam (~63 deg horizontal field of view), in the
# camera_calibration / camera_info_manager YAML format. Replace it with your own camera's:
#   rosrun camera_calibration cameracalibrator.py --size 8x6 --square 0.025 \
#       image:=/camera/image_raw camera:=/camera
# ("COMMIT" in its window writes this format), or any OpenCV calibration converted to it.
# Used by launch/live.launch (camera_info_url:=file:///path/to/this.yaml). camera_node
# scales K and P when it publishes another size of the same aspect ratio (e.g. 320x240).
image_width: 640
image_height: 480
camera_name: camera
camera_matrix:
  rows: 3
  cols: 3
  data: [520.0, 0.0, 319.5, 0.0, 520.0, 239.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.12, 0.05, 0.0005, -0.0003, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [520.0, 0.0, 319.5, 0.0, 0.0, 520.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]
