<library path="lib/libthin_wire_vo_nodelet">
  <class name="thin_wire_vo/VoNodelet" type="thin_wire_vo::VoNodelet" base_class_type="nodelet::Nodelet">
    <description>Thin-wire detector: edge-based visual-inertial odometry and head/torso wire alerts.</description>
  </class>
</library>
