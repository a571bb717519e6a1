std_msgs/Header header     # stamp = image stamp; frame_id = odom
WireAlert[] alerts
