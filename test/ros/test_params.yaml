# Pipeline parameters for the rostests (layout of config/default.yaml; a few overrides only,
# everything else keeps its compiled-in default).
general:
  max_time_gap_s: 1.0
edges:
  min_chain_length: 10
