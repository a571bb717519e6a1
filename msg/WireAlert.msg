uint8 LEVEL_TORSO=1
uint8 LEVEL_HEAD=2
uint32 id                  # persistent id of the tracked wire
uint8 level
float32 distance           # m, along the walking direction to the wire's crossing of the corridor
float32 bearing            # rad, of the closest hazardous point; positive = to the user's left
float32 height             # m above the ground (estimated)
float32 time_to_contact    # s at the current walking speed; +inf if not approaching
float32 confidence         # 0..1
geometry_msgs/Point[] points   # 3D polyline of the wire, in header.frame_id
