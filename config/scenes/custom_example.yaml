# Example scene file for synth_walk. Start from a built-in scene (drawn with the seed) and
# override any parameter; `wires:` replaces the wire list (unlisted wire fields keep their
# defaults, see include/thin_wire_vo/core/synth/scene_config.h). A rendered walk's
# DIR/scene.yaml lists every parameter and can be used the same way.
#   rosrun thin_wire_vo synth_walk --scene config/scenes/custom_example.yaml --seed 7 --out /tmp/walk
base: street_head_wire
camera:
  pitch_deg: 12        # deg, looking further down
walk:
  duration_s: 24
  speed_mps: 1.5
wires:
  - level: head        # a thin bright wire across the sidewalk at 1.75 m
    along_m: 16
    height_m: 1.75
    diameter_m: 0.002
    albedo: 0.7
    left_anchor: facade
    right_anchor: pole
  - level: side        # a cable along the path, outside the corridor: no hazard
    along_m: 10
    lateral_m: 1.6
    height_m: 1.2
    span_m: 8
