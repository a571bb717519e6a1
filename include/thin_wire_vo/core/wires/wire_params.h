// Parameters of the 3D wire stage: point selection, 3D fitting, wire/non-wire tests,
// fragment merging, tracking, and the hazard (corridor, height bands, hysteresis).
#pragma once

namespace twv {

struct WireParams {
  // --- Which edge points carry usable depth.
  int min_matches = 3;                   // consecutive matched frames of a point
  double max_rel_inv_depth_sigma = 0.3;  // sigma(rho) / rho of a usable point
  double min_depth_m = 0.3;              // m
  double max_depth_m = 25.0;             // m

  // --- Per-chain 3D fit (inverse depth on a plane through the wire, then a vertical curve).
  int min_fit_points = 8;            // usable points a chain needs to be fitted
  double outlier_sigma = 3.0;        // residual (in sigma units) beyond which a point is an outlier
  double min_inlier_fraction = 0.6;  // of the usable points
  double max_residual_scale = 3.0;   // robust residual scale / reported sigma: above, not one curve
  double depth_correlation_points =
      5.0;                    // points per independent depth sample (mapping smooths along chains)
  double min_length_m = 0.3;  // m, minimal 3D extent of a fitted fragment
  double max_slope_deg = 60.0;      // deg, steeper chords are poles/vertical structure
  double max_curve_rms_m = 0.05;    // m, height residual of the parabola fit (absolute part)
  double max_curve_rms_rel = 0.01;  // fraction of the range added to max_curve_rms_m
  double min_sag_curvature =
      -0.05;  // 1/m, z'' / 2 of the parabola; below: an arch, not a hanging wire
  double max_sag_curvature = 0.5;  // 1/m, above: too curved for a wire

  // --- Wire vs. other long edges.
  double min_height_above_ground_m =
      0.35;                       // m, lines entirely below are ground lines (kerbs, rails)
  int isolation_search_px = 24;   // px, scan half-length across the chain for background edges
  int isolation_exclude_px = 3;   // px, skipped next to the chain (the wire's own ridge)
  int isolation_sample_step = 3;  // scan every n-th chain point
  double isolation_behind_ratio = 0.3;  // neighbour is behind if its rho < (1 - ratio) rho_wire
  double same_surface_ratio = 0.15;  // neighbour is on the same surface if |d rho| < ratio rho_wire
  double neighbour_max_rel_sigma = 0.3;  // sigma(rho)/rho of a neighbour that counts as evidence
  double min_isolation_score = 0.5;      // 0..1, (behind+1)/(behind+same+2) a wire must keep
  double min_isolation_below_camera =
      0.6;  // 0..1, isolation score an alert needs for a wire below the camera (ground behind)

  // --- Fragment merging (same frame).
  double merge_max_angle_deg = 12.0;  // deg, between horizontal directions
  double merge_dist_abs_m = 0.12;     // m, curve-to-curve distance gate (absolute part)
  double merge_dist_rel =
      0.12;  // fraction of the range added to the gate (correlated depth errors)
  double merge_max_gap_m = 2.0;  // m, largest gap between fragments along the wire

  // --- Tracking across frames.
  double assoc_dist_abs_m = 0.25;     // m, observation-to-track distance gate (absolute part)
  double assoc_dist_rel = 0.15;       // fraction of the range added to the gate
  double assoc_max_angle_deg = 20.0;  // deg, between horizontal directions
  double track_memory_s = 0.5;        // s, time constant of the observation weights (follows sway)
  int track_max_observations = 12;    // observations kept per track
  int confirm_hits = 3;               // observations in the last confirm_window frames to confirm
  int confirm_window = 5;             // frames
  double track_timeout_s = 1.0;       // s, unconfirmed track dropped if unseen while in view
  double confirmed_track_timeout_s = 3.0;  // s, same for a confirmed wire
  double out_of_view_timeout_s = 10.0;     // s, a track out of the field of view is kept this long
  double min_visible_fraction = 0.3;  // of a track's samples inside the image: it should be seen
  double track_gate_px =
      6.0;  // px, image distance of a chain to a track's projection (association without depth)
  int min_chain_points = 20;  // points of a chain associated without depth
  // Multi-view triangulation of a track from the rays of its recent views (parallax).
  bool triangulate = true;  // refine tracks from rays (else per-point depths only)
  double ray_angle_sigma_rad =
      0.003;  // rad, angular noise of a ray through a wire edge point (edge position, pose jitter)
  double ray_window_s = 1.5;  // s, views of a track used for triangulation
  int ray_views = 10;         // views used per triangulation (evenly spread, newest included)
  double depth_prior_rel =
      0.15;  // sigma of the depth-based plane offset prior, fraction of the range

  // --- Hazard decision.
  double corridor_half_width_m = 0.5;  // m, half width of the walking corridor
  double corridor_margin_m = 0.15;     // m, added to the half width
  double torso_min_height_m = 0.9;     // m above ground
  double head_min_height_m = 1.5;      // m above ground (= top of the torso band)
  double head_max_height_m = 2.1;      // m above ground
  double height_margin_m = 0.1;        // m, band extension for height uncertainty
  double min_walk_speed_mps = 0.2;     // m/s, below it the camera heading is the walking direction
  double walk_direction_tau_s =
      1.0;  // s, low-pass time constant of the walking velocity (gait sway)
  double max_alert_distance_m = 10.0;  // m, crossings farther ahead are not alerted yet
  double min_crossing_angle_deg =
      25.0;  // deg, wire vs walking direction; below: a line along the path, passed once beside it
  double min_alert_crossing_angle_deg =
      30.0;  // deg, wire vs walking direction below which no alert starts (depth unobservable)
  // deg, median image angle of a wire's edges to the epipolar lines of walking below which
  // no alert starts. Suite seeds 1-6 at 12000 edge points, off / 10 / 15 / 20 deg:
  // false-alert events 84 / 64 / 58 / 52, hazard wires alerted >= 2 s ahead 30 / 27 / 27 / 27
  // of 48.
  double min_alert_epipolar_angle_deg = 20.0;
  // Relative depth sigma (map fit at the median point) above which a track whose curve has
  // not been triangulated from several views may not start an alert (0 = no limit). Suite
  // seeds 1-6: false-alert events 52 -> 51, alerts unchanged.
  double max_alert_rel_sigma = 0.5;
  // s, while walking no alert starts farther ahead in time (0 = off). Suite seeds 1-6 (48
  // walks), off / 6 / 5 / 4 s: false-alert events 51 / 42 / 38 / 31, hazard wires alerted
  // >= 2 s ahead 27 / 26 / 26 / 25 of 48, at all 39 of 48 throughout (session 10). Session
  // 14, 5 / 4 / 3.5 s: events 32 / 25 / 24, >= 2 s 28 / 27 / 27; held out (seeds 7-10, 32
  // walks) 5 / 4 s: events 18 / 16, >= 2 s 14 / 15, alerted 25 / 26. 4 s at walking speed
  // is 5 m, twice the 2 s the user needs.
  double max_alert_start_ttc_s = 4.0;
  // An alert starts only for a contact point (the crossing it tells) inside the current
  // image: a crossing the camera does not see is not measured (an oblique or extrapolated
  // fit can put it at the user's feet while the wire is seen metres ahead).
  bool alert_contact_in_view = true;
  // px: no new alert starts for a track whose observed edges lie (median) within this image
  // distance of the projected curve of a track already alerting at the same level (0 = off):
  // one wire's image seen at two depths (its two edges, pieces fitted apart) is one wire,
  // and the second, later estimate is most often the wrong one (a "distance off" alert).
  double alert_duplicate_px = 0.0;
  // m: an alert whose wire's 3D curve has not yet been triangulated from several views is
  // told only while its crossing is at least this far (0 = always told). Off by default: at
  // 6 m it cut the false-alert events of the synthetic suite by a quarter (42 -> 31 over
  // seeds 1-6) but lost wires: 20 -> 18 alerted >= 2 s ahead, and one wire alerted 4.5 s
  // ahead whose triangulation never passed was not told at all.
  double untriangulated_alert_min_distance_m = 0.0;
  double passed_margin_m = 0.1;  // m, a crossing this far behind the camera is passed
  // m, no new alert for a wire closer than this (0.3 until session 13). Nearer than about
  // 1 m the user, at walking speed, has under a reaction time (~0.7 s) left; a wire first
  // seen that near is mostly not a wire: a passed one seen again overhead, or a line at the
  // start of a walk before the motion is known. A running alert continues to contact.
  // Suite seeds 1-6 (48 walks) at 0.3 / 1.0 m: false-alert events 37 / 32, hazard wires
  // alerted 39 / 39, >= 2 s ahead 28 / 28; held out (seeds 7-10) unchanged (18 events).
  double min_start_distance_m = 1.0;
  int alert_start_hits = 3;     // hazardous observations in the last alert_window frames
  int alert_window = 5;         // frames
  double alert_hold_s = 0.4;    // s, an alert outlives a loss of hazard geometry this long
  double contact_hold_s = 0.1;  // s, an alert at 0 m (at the wire) ends after this
  // s, an alert whose wire is in the field of view but not observed ends after this (0 =
  // never; the track's own timeout then ends it). Near contact a wire leaves the view and
  // the alert holds to contact; a wire still in view and not seen is no longer measured.
  double alert_unseen_hold_s = 1.0;
  double min_alert_confidence = 0.2;  // 0..1
  // m, fitted extent a track needs to start an alert (a path-crossing wire spans the corridor,
  // but only its part with converged depth is fitted: 0.6-0.9 m for the suite's hazard wires
  // at 2-4 m). Suite seeds 1-4 with the gravity Kalman filter, 1.0 / 0.8 / 0.6 m: alerted
  // >= 2 s ahead 7 / 10 / 11 of 32, false-alert events 32 / 32 / 34.
  double min_alert_length_m = 0.8;
  double max_ground_disagreement_m =
      0.3;  // m, ground estimate vs camera z - camera_height_m; beyond: use the latter

  template <class V>
  void visit(V& v) {
    v("min_matches", min_matches,
      "consecutive matched frames an edge point needs for its depth to count");
    v("max_rel_inv_depth_sigma", max_rel_inv_depth_sigma,
      "max sigma(rho)/rho (ratio) of a usable edge point");
    v("min_depth_m", min_depth_m, "m, nearest usable depth");
    v("max_depth_m", max_depth_m, "m, farthest usable depth");
    v("min_fit_points", min_fit_points,
      "usable points a wire-candidate chain needs to be fitted in 3D");
    v("outlier_sigma", outlier_sigma,
      "residual in sigma units beyond which a point is a depth outlier");
    v("min_inlier_fraction", min_inlier_fraction,
      "fraction of usable points that must fit one curve");
    v("max_residual_scale", max_residual_scale,
      "max robust residual scale relative to the reported sigma");
    v("depth_correlation_points", depth_correlation_points,
      "points per independent depth sample (inflates fit covariance)");
    v("min_length_m", min_length_m, "m, minimal 3D extent of a fitted fragment");
    v("max_slope_deg", max_slope_deg,
      "deg, max chord slope of a wire (steeper: pole/vertical edge)");
    v("max_curve_rms_m", max_curve_rms_m,
      "m, max height rms about the fitted parabola (absolute part)");
    v("max_curve_rms_rel", max_curve_rms_rel, "fraction of the range added to max_curve_rms_m");
    v("min_sag_curvature", min_sag_curvature,
      "1/m, min quadratic height coefficient (negative = arch, not hanging)");
    v("max_sag_curvature", max_sag_curvature, "1/m, max quadratic height coefficient of a wire");
    v("min_height_above_ground_m", min_height_above_ground_m,
      "m, lines entirely below this height are ground lines");
    v("isolation_search_px", isolation_search_px,
      "px, scan half-length across a chain for background edges");
    v("isolation_exclude_px", isolation_exclude_px,
      "px, band next to the chain skipped by the scan (own ridge)");
    v("isolation_sample_step", isolation_sample_step, "scan across every n-th chain point");
    v("isolation_behind_ratio", isolation_behind_ratio,
      "neighbour is behind if rho < (1 - ratio) rho_wire");
    v("same_surface_ratio", same_surface_ratio,
      "neighbour on the same surface if |rho - rho_wire| < ratio rho_wire");
    v("neighbour_max_rel_sigma", neighbour_max_rel_sigma,
      "max sigma(rho)/rho of a neighbour used as evidence");
    v("min_isolation_score", min_isolation_score,
      "0..1, min (behind+1)/(behind+same+2) of a confirmed wire");
    v("min_isolation_below_camera", min_isolation_below_camera,
      "0..1, min isolation score for an alert about a wire lower than the camera: seen from above, "
      "what lies behind it is the textured ground, so a real wire shows background edges behind it "
      "(above the camera the background may be empty sky, no evidence either way)");
    v("merge_max_angle_deg", merge_max_angle_deg,
      "deg, max angle between fragments merged into one wire");
    v("merge_dist_abs_m", merge_dist_abs_m, "m, fragment merge distance gate (absolute part)");
    v("merge_dist_rel", merge_dist_rel, "fraction of the range added to the merge gate");
    v("merge_max_gap_m", merge_max_gap_m, "m, largest gap along the wire between merged fragments");
    v("assoc_dist_abs_m", assoc_dist_abs_m,
      "m, observation-to-track distance gate (absolute part)");
    v("assoc_dist_rel", assoc_dist_rel, "fraction of the range added to the association gate");
    v("assoc_max_angle_deg", assoc_max_angle_deg,
      "deg, max angle between an observation and its track");
    v("track_memory_s", track_memory_s,
      "s, time constant of observation weights in a track (follows sway)");
    v("track_max_observations", track_max_observations, "observations kept per track");
    v("confirm_hits", confirm_hits,
      "observations in the last confirm_window frames that confirm a wire");
    v("confirm_window", confirm_window, "frames of the confirmation window");
    v("track_timeout_s", track_timeout_s,
      "s, an unconfirmed track unseen while in view is dropped after this");
    v("confirmed_track_timeout_s", confirmed_track_timeout_s, "s, same for a confirmed wire");
    v("out_of_view_timeout_s", out_of_view_timeout_s,
      "s, a track outside the field of view is kept this long");
    v("min_visible_fraction", min_visible_fraction,
      "fraction of a track's samples in the image for it to count as in view");
    v("track_gate_px", track_gate_px,
      "px, median image distance of a chain to a track's projected curve to associate it without "
      "depth");
    v("min_chain_points", min_chain_points,
      "points a chain needs to be associated with a track without depth");
    v("triangulate", triangulate,
      "refine each track by multi-view triangulation of the rays of its recent views");
    v("ray_angle_sigma_rad", ray_angle_sigma_rad,
      "rad, angular noise of the ray through an edge point");
    v("ray_window_s", ray_window_s, "s, time window of the views used to triangulate a track");
    v("ray_views", ray_views,
      "views used per triangulation (evenly spread over the window, newest included)");
    v("depth_prior_rel", depth_prior_rel,
      "sigma of the per-point-depth prior on a track's plane offset, fraction of its range");
    v("corridor_half_width_m", corridor_half_width_m, "m, half width of the walking corridor");
    v("corridor_margin_m", corridor_margin_m, "m, margin added to the corridor half width");
    v("torso_min_height_m", torso_min_height_m, "m above ground, bottom of the torso band");
    v("head_min_height_m", head_min_height_m,
      "m above ground, top of the torso band and bottom of the head band");
    v("head_max_height_m", head_max_height_m, "m above ground, top of the head band");
    v("height_margin_m", height_margin_m,
      "m, extension of the hazard bands for height uncertainty");
    v("min_walk_speed_mps", min_walk_speed_mps,
      "m/s, below it the camera heading gives the walking direction");
    v("walk_direction_tau_s", walk_direction_tau_s,
      "s, low-pass time constant of the walking velocity");
    v("max_alert_distance_m", max_alert_distance_m,
      "m, corridor crossings farther ahead are not alerted");
    v("min_crossing_angle_deg", min_crossing_angle_deg,
      "deg, a wire closer than this to the walking direction runs along the path: it is a "
      "hazard at its near end only while that end is ahead, passed once the user is beside it");
    v("min_alert_crossing_angle_deg", min_alert_crossing_angle_deg,
      "deg, a wire closer than this to the walking direction does not start an alert: its image "
      "runs along the epipolar lines of forward motion, so its depth (and the 3D line itself) is "
      "not observable; such lines are edges seen end-on (poles, facade edges near the focus of "
      "expansion)");
    v("min_alert_epipolar_angle_deg", min_alert_epipolar_angle_deg,
      "deg, a wire whose edges in the image run closer than this (median) to the epipolar lines "
      "of walking (the rays from the focus of expansion) does not start an alert: there the "
      "parallax of walking does not measure depth, whatever its fitted 3D curve says (a facade "
      "line or a kerb towards the vanishing point; also a wire at the camera's own height)");
    v("max_alert_rel_sigma", max_alert_rel_sigma,
      "relative depth sigma of the map fit above which a wire track not yet triangulated from "
      "several views does not start an alert: its depth, hence its distance, height and even "
      "whether it crosses the path, is not measured yet (0 = no limit)");
    v("max_alert_start_ttc_s", max_alert_start_ttc_s,
      "s, while walking an alert starts only once the time to contact is below this (0 = no "
      "limit; standing still, max_alert_distance_m alone applies): far crossings have the "
      "least certain depths, and a warning far earlier than needed is a false alarm when wrong");
    v("alert_contact_in_view", alert_contact_in_view,
      "an alert starts only if its contact point projects into the current image: a crossing "
      "the camera does not see is an extrapolation of the 3D curve, not a measurement");
    v("alert_duplicate_px", alert_duplicate_px,
      "px, no new alert starts for a track whose observed edges lie (median) within this image "
      "distance of the projected curve of a track already alerting at the same level (0 = "
      "off): one wire's image at two depths is one wire, told once");
    v("untriangulated_alert_min_distance_m", untriangulated_alert_min_distance_m,
      "m, an alert about a wire whose 3D curve has not yet been triangulated from the rays of "
      "several views (the parallax of walking) is told only while its crossing is at least this "
      "far; nearer, one frame's map depths are too often a line on a wall or the ground behind, "
      "or a wire placed too far and told after the user passed it (0 = always told; a "
      "trade: fewer false alerts, later or lost true ones)");
    v("passed_margin_m", passed_margin_m,
      "m, a crossing this far behind the camera counts as passed");
    v("min_start_distance_m", min_start_distance_m,
      "m, a new alert does not start for a wire closer than this along the walking direction: "
      "nearer, a walking user has under a reaction time left, and a wire first seen there is "
      "mostly a passed wire seen again overhead or a line at the start of a walk (a running "
      "alert continues to contact)");
    v("alert_start_hits", alert_start_hits,
      "hazardous observations in the last alert_window frames that start an alert");
    v("alert_window", alert_window, "frames of the alert start window");
    v("alert_hold_s", alert_hold_s,
      "s, an alert outlives a loss of hazard geometry this long (no flicker)");
    v("contact_hold_s", contact_hold_s,
      "s, an alert telling 0 m (the user at the wire) ends after this long: the wire is then "
      "above the field of view and no longer measured, and telling 0 m on is no help");
    v("alert_unseen_hold_s", alert_unseen_hold_s,
      "s, an alert whose wire is in the field of view but not observed ends after this long (0 "
      "= only the track timeout ends it): out of view (near contact) it holds to contact");
    v("min_alert_confidence", min_alert_confidence,
      "0..1, minimal evidence confidence of an alert (recent hits x depth sigma x isolation; the "
      "scale confidence only multiplies the reported confidence)");
    v("min_alert_length_m", min_alert_length_m,
      "m, fitted 3D extent a wire track needs before it may start an alert (a wire crossing the "
      "path spans the corridor; short fragments are clutter)");
    v("max_ground_disagreement_m", max_ground_disagreement_m,
      "m, a ground estimate farther than this from camera z - camera_height_m is not trusted "
      "(scale or ground-plane error); heights then come from the configured camera height");
  }
};

}  // namespace twv
