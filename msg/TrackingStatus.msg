# Per-frame state of the thin_wire_vo pipeline (one message per processed frame).
std_msgs/Header header           # stamp = image stamp; frame_id = camera optical frame

uint8 STATE_INIT=0               # waiting for the first usable frame / depth initialisation
uint8 STATE_TRACKING=1
uint8 STATE_LOST=2               # tracking failed on this frame; depth re-initialises
uint8 state
string reset_reason              # non-empty on the frame where the pipeline reset

# timings of this frame, ms
float32 edges_ms
float32 tracking_ms
float32 mapping_ms
float32 imu_ms
float32 wires_ms
float32 total_ms

# counts
uint32 edge_points               # after small-component filtering
uint32 chains
uint32 wire_candidate_points     # 2D wire-candidate label
uint32 tracked_points            # points used by tracking
uint32 matched_points            # tracking inliers (old points matched to new edges)
uint32 map_matched_points        # mapping: new points matched along the epipolar line
uint32 depth_updates             # mapping: of which got a depth observation
float32 median_inv_depth         # 1/visual unit, of the map (NaN while initialising)
float32 tracking_rms_px          # px, RMS residual of the tracking inliers
bool keyframe                    # this frame became the VO keyframe
bool rotation_prior              # tracking used the gyro rotation prior
uint32 frames_dropped            # cumulative: frames skipped (bad input, CPU starvation, duplicates)
float32 edge_threshold           # current gradient threshold of the auto controller

float32 tracking_quality         # 0..1 (fraction of inlier matches weighted by residual)

# scale and gravity
uint8 SCALE_NONE=0               # monocular, arbitrary scale
uint8 SCALE_CAMERA_HEIGHT=1      # scale from ground plane + camera_height_m
uint8 SCALE_IMU=2                # scale from accelerometer
uint8 scale_source
float32 scale                    # metres per visual unit
float32 scale_confidence         # 0..1
float32 scale_imu                # m per visual unit from the accelerometer (NaN if none yet)
float32 scale_imu_confidence     # 0..1
float32 scale_camera_height      # m per visual unit from ground plane + camera_height_m (NaN if none)
bool scales_consistent           # false when both scale cues exist and disagree
bool gravity_known
float32 camera_height_m          # estimated camera height above the ground plane (NaN if unknown)
float32 ground_height_m          # ground z in odom under the camera (NaN if unknown)
bool imu_active                  # IMU samples are arriving and being used
uint32 imu_samples_dropped       # cumulative: NaN/Inf, duplicate, out-of-order samples
string imu_warning               # non-empty when the IMU is expected but unusable
uint32 wires                     # confirmed 3D wires
uint32 alerts                    # active hazard alerts
