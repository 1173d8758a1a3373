# selfloc configuration: metres and radians; a key ending in _deg is in degrees.
threads: 0  # worker threads of every engine object (0: all cores); --threads overrides
max_cells: 134217728  # the most cells of any grid or index (a memory bound: 4 to 13 bytes a cell)
extraction:
  split_distance: 0.05  # m: split-and-merge splits where a point is further from the line
  split_distance_per_metre: 0.005  # m per m of range added to that
  break_distance: 0.25  # m: a range jump breaks a segment
  break_distance_factor: 10.0  # times the ray spacing at that range
  merge_angle: 0.0872664626  # rad: neighbouring segments this parallel are merged
  min_points: 3  # fewer returns make no segment
  min_length: 0.15  # m: shorter segments are dropped
  end_outlier_distance: 0.03  # m
  corner_snap_distance: 0.08  # m
matcher:
  method: all  # generators: successive, random, perpendicular, all, or a '+'-joined union
  corners:
    vertex_tolerance: 20.0  # m: two segments whose lines cross within this of both make a corner
    min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
    max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
  generators:
    amplitude_tolerance: 0.1745329252  # rad: corners paired only when their amplitudes agree this well
    histogram_buckets: 36  # orientation histogram buckets of the perpendicular generator (K)
    histogram_spread: 1  # neighbouring buckets that also count as the principal direction
    random_initial_pool: 8  # longest segments the random generator starts from
    random_draws_per_segment: 4  # random draws per segment of the pool
  test:
    max_angle: 0.0872664626  # rad: matched segments are this parallel
    max_distance: 0.15  # m: each end of the overlap within this of the other line
    min_overlap: 0.05  # m: shorter overlaps do not count
  refine:
    iterations: 8  # Gauss-Newton iterations on the matched segments
    test:
      max_angle: 0.1221730476  # rad: matched segments are this parallel
      max_distance: 0.25  # m: each end of the overlap within this of the other line
      min_overlap: 0.05  # m: shorter overlaps do not count
    converged_translation: 1e-04  # m: a step shorter than this stops
    converged_rotation: 1e-05  # rad: a turn smaller than this stops
    min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
  final_test:
    max_angle: 0.0523598776  # rad: matched segments are this parallel
    max_distance: 0.06  # m: each end of the overlap within this of the other line
    min_overlap: 0.05  # m: shorter overlaps do not count
  free_space_weight: 1.0  # measure lost per metre of segment moved into seen-empty space
  free_space_margin: 0.3  # m: how deep in free space a segment must lie to count
  free_space_step: 0.1  # m: sampling step along segments for the free-space check
  point_refine: true  # polish the winner on the raw returns
  point_refinement:
    iterations: 20  # point-to-line iterations
    max_distance_start: 0.4  # m: correspondence gate at the first iteration
    max_distance_end: 0.1  # m: gate at the last
    max_distance_mid: 0.0  # m: a middle gate held until the step stops (0: none)
    stage_converged: 1e-04  # m: a held gate is left when the step is shorter
    huber_scale: 0.0  # m: Huber kernel scale (0: least squares)
    normal_neighbour_distance: 0.25  # m: neighbours that give a return its line
  point_refine_max_shift: 0.3  # m: the polish may move the winner this far
  prior_free_polish:
    iterations: 60  # point-to-line iterations
    max_distance_start: 0.6  # m: correspondence gate at the first iteration
    max_distance_end: 0.1  # m: gate at the last
    max_distance_mid: 0.3  # m: a middle gate held until the step stops (0: none)
    stage_converged: 1e-04  # m: a held gate is left when the step is shorter
    huber_scale: 0.08  # m: Huber kernel scale (0: least squares)
    normal_neighbour_distance: 0.25  # m: neighbours that give a return its line
  prior_free_polish_max_shift: 0.4  # m: the same without a prior
  point_inlier_distance: 0.05  # m: a return agrees within this
  max_corners: 60  # strongest corners kept per map
  refine_top: 8  # best distinct candidates refined
  segment_ends: true  # segment ends as virtual corners without a prior (corridors)
  segment_end_min_length: 0.3  # m: shorter segments give no end candidate
  segment_end_max_segments: 8  # longest segments per map used for ends
  segment_end_refine: 4  # segment-end candidates refined
  segment_end_point_weight: 0.05  # measure per agreeing raw return in the ranking
  segment_end_point_stride: 4  # every n-th return sampled for that
  prefilter_segments: 8  # longest segments of M2 in the prefilter measure
  prefilter_keep: 64  # candidates kept by the prefilter
  refine_min_eigen_ratio: 0.001  # truncated Gauss-Newton step without a prior
  point_score_weight: 0.05  # score per return on the other scan's surface
  point_score_distance: 0.1  # m: on the surface within this
  point_score_gate: 0.3  # m: the surface is the line through the nearest return within this
  point_conflict_weight: 0.2  # score lost per return moved into free space
  point_conflict_stride: 4  # every n-th return checked for that
  point_vote: true  # correlative point vote for weak or ambiguous winners
  point_vote_below: 0.5  # runs when the winner scores under this share of a perfect overlap
  point_vote_ambiguity: 0.02  # or has a rival elsewhere within this
  point_vote_rotations: 6  # strongest rotation peaks searched
  point_vote_bin: 0.034906585  # rad: rotation vote bins
  point_vote_stride: 4  # every n-th return of M2 votes
  point_vote_search:
    window: 3.5  # m: translations searched either way
    cell: 0.1  # m: translation bins
    per_rotation: 10  # peaks kept per rotation
    nms_translation: 0.3  # m: peaks closer than this are one
  point_vote_refine: 6  # best point-vote peaks refined
  nms_translation: 0.3  # m: candidates closer than this are one
  nms_rotation: 0.0872664626  # rad: and turned less than this
  random_good_fraction: 0.5  # random generator: a draw is good above this share
  random_seed: 42  # seed of the random generator
localizer:
  map_corners:
    vertex_tolerance: 1.5  # m: two segments whose lines cross within this of both make a corner
    min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
    max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
  partial_corners:
    vertex_tolerance: 20.0  # m: two segments whose lines cross within this of both make a corner
    min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
    max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
  max_amplitude_difference: 0.1745329252  # rad: corner pairs of similar amplitude (section 2.4)
  max_partial_corners: 60  # strongest corners of the partial map
  hypothesis_weight: 10.0  # eq. 11's 10
  cell: 0.1  # m: the Gaussian sum's array
  sigma: 0.2  # m: each hypothesis' Gaussian
  gaussian_cutoff: 3.0  # sigmas where a Gaussian is cut
  margin: 1.0  # m: array margin around the map
  max_maxima: 0  # local maxima examined (0: all)
  orientations_per_maximum: 0  # orientations per maximum (0: all)
  coarse_field:
    cell: 0.05  # m
    sigma: 0.25  # m
    max_distance: 0.6  # m
    max_angle: 0.5235987756  # rad
  field:
    cell: 0.05  # m
    sigma: 0.1  # m
    max_distance: 0.3  # m
    max_angle: 0.5235987756  # rad
  coarse_step: 0.25  # m
  max_coarse_samples: 64
  screen_samples: 8
  screen_fraction: 0.5
  fine_step: 0.05  # m
  refine_top: 20
  conflict_weight: 0.3
  conflict_margin: 0.3  # m
  conflict_ray_stride: 4
  orientation_bin: 0.0872664626  # rad
  refine:
    iterations: 12  # Gauss-Newton iterations on the matched segments
    test:
      max_angle: 0.1745329252  # rad: matched segments are this parallel
      max_distance: 0.3  # m: each end of the overlap within this of the other line
      min_overlap: 0.05  # m: shorter overlaps do not count
    converged_translation: 1e-04  # m: a step shorter than this stops
    converged_rotation: 1e-05  # rad: a turn smaller than this stops
    min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
  refine_tight:
    iterations: 8  # Gauss-Newton iterations on the matched segments
    test:
      max_angle: 0.0872664626  # rad: matched segments are this parallel
      max_distance: 0.1  # m: each end of the overlap within this of the other line
      min_overlap: 0.05  # m: shorter overlaps do not count
    converged_translation: 1e-04  # m: a step shorter than this stops
    converged_rotation: 1e-05  # rad: a turn smaller than this stops
    min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
  K: 10.0  # eq. 12
  K1: 180.0  # eq. 12 (degrees of amplitude, as the paper writes it)
  K2: 0.1  # eq. 12 (m)
  pair_max_angle: 0.0872664626  # rad
  pair_max_distance: 0.2  # m
  distinct_translation: 0.5  # m: the runner-up is another place beyond this
  distinct_rotation: 0.1745329252  # rad
  decide: likelihood  # likelihood or eq12
integrate:
  use_odometry: true  # ODOM increments as the prior
  local_map_scans: 5  # previous scans whose segments form the local map
  min_measure_fraction: 0.3
  prior_max_translation: 0.5  # m: odometry gate
  prior_max_rotation_deg: 15.0  # deg
  loop_closure: true
  loops:
    stride: 2  # every n-th scan looks for a loop
    min_gap: 30  # scans between the two ends of a loop
    candidates: 3  # nearest older scans tried
    radius: 4.0  # m: older scans within this of the estimate
    gate_translation: 1.5  # m
    gate_rotation_deg: 30.0  # deg
    relocalize_stride: 4  # every n-th scan relocalized prior-free
    relocalize_half: 1  # scans either side in the query
    relocalize_rebuild: 50  # scans between rebuilds of the old map
    relocalize_radius: 2.0  # m
    relocalize_max_gate: 15.0  # m: the part of the old map searched, around the estimate
    track_loops: false  # later loop ends searched where the last loop puts the estimate
    relocalize_reuse: 3.0  # m: a localizer serves while the estimate stays this near
    relocalize_cell: 2.0  # m: square of scan positions
    relocalize_cell_scans: 3  # most recent scans of each square in the old map
    localizer:
      map_corners:
        vertex_tolerance: 1.5  # m: two segments whose lines cross within this of both make a corner
        min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
        max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
      partial_corners:
        vertex_tolerance: 20.0  # m: two segments whose lines cross within this of both make a corner
        min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
        max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
      max_amplitude_difference: 0.1745329252  # rad: corner pairs of similar amplitude (section 2.4)
      max_partial_corners: 60  # strongest corners of the partial map
      hypothesis_weight: 10.0  # eq. 11's 10
      cell: 0.1  # m: the Gaussian sum's array
      sigma: 0.2  # m: each hypothesis' Gaussian
      gaussian_cutoff: 3.0  # sigmas where a Gaussian is cut
      margin: 1.0  # m: array margin around the map
      max_maxima: 0  # local maxima examined (0: all)
      orientations_per_maximum: 0  # orientations per maximum (0: all)
      coarse_field:
        cell: 0.05  # m
        sigma: 0.25  # m
        max_distance: 0.6  # m
        max_angle: 0.5235987756  # rad
      field:
        cell: 0.05  # m
        sigma: 0.1  # m
        max_distance: 0.3  # m
        max_angle: 0.5235987756  # rad
      coarse_step: 0.25  # m
      max_coarse_samples: 64
      screen_samples: 8
      screen_fraction: 0.5
      fine_step: 0.05  # m
      refine_top: 20
      conflict_weight: 0.3
      conflict_margin: 0.3  # m
      conflict_ray_stride: 4
      orientation_bin: 0.0872664626  # rad
      refine:
        iterations: 12  # Gauss-Newton iterations on the matched segments
        test:
          max_angle: 0.1745329252  # rad: matched segments are this parallel
          max_distance: 0.3  # m: each end of the overlap within this of the other line
          min_overlap: 0.05  # m: shorter overlaps do not count
        converged_translation: 1e-04  # m: a step shorter than this stops
        converged_rotation: 1e-05  # rad: a turn smaller than this stops
        min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
      refine_tight:
        iterations: 8  # Gauss-Newton iterations on the matched segments
        test:
          max_angle: 0.0872664626  # rad: matched segments are this parallel
          max_distance: 0.1  # m: each end of the overlap within this of the other line
          min_overlap: 0.05  # m: shorter overlaps do not count
        converged_translation: 1e-04  # m: a step shorter than this stops
        converged_rotation: 1e-05  # rad: a turn smaller than this stops
        min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
      K: 10.0  # eq. 12
      K1: 180.0  # eq. 12 (degrees of amplitude, as the paper writes it)
      K2: 0.1  # eq. 12 (m)
      pair_max_angle: 0.0872664626  # rad
      pair_max_distance: 0.2  # m
      distinct_translation: 0.5  # m: the runner-up is another place beyond this
      distinct_rotation: 0.1745329252  # rad
      decide: likelihood  # likelihood or eq12
    submap_half: 3
    min_point_inliers: 0.5
    max_free_conflict: 0.08
    free_margin: 0.2  # m
    max_refine_shift: 0.3  # m
    marginal_min_point_inliers: 0.4
    marginal_max_free_conflict: 0.2
    max_correction: 0.3  # m
    drift_per_metre: 0.05
    rounds: 2
    covariance_from_points: true
    point_sigma: 0.1  # m
    min_sigma_translation: 0.01  # m
    min_sigma_rotation: 0.002  # rad
    max_sigma_translation: 0.3  # m
    max_sigma_rotation: 0.05  # rad
    sequential_sigma_translation: 0.05  # m
    sequential_sigma_rotation: 0.01  # rad
    fallback_sigma_translation: 0.3  # m
    fallback_sigma_rotation: 0.1  # rad
    loop_sigma_translation: 0.1  # m
    loop_sigma_rotation: 0.03  # rad
    consistency_translation: 0.3  # m
    consistency_rotation_deg: 3.0  # deg
    alternative_cost_ratio: 0.7
    alternative_cost_tie: 0.05
  submap: true  # refine on the returns of the last scans
  submap_scans: 20
  submap_min_inliers: 0.5
  submap_max_shift: 0.3  # m
  submap_odometry_margin: 0.0
  submap_guess_margin: 0.05
  weak_match_margin: 0.03
  recovery: true
  recovery_gate_translation: 1.0  # m
  recovery_gate_rotation_deg: 45.0  # deg
  recovery_rotation_step_deg: 10.0  # deg
  recovery_max_rotation_deg: 40.0  # deg
  recovery_min_inliers: 0.6
  odometry_sigma_translation: 0.1  # m
  odometry_sigma_rotation_deg: 5.0  # deg
  search_without_odometry: true
  search:
    window_translation: 3.5  # m: searched either way
    window_rotation: 2.0943951024  # rad: searched either way
    resolution: 0.1  # m: translation step
    rotation_step: 0.034906585  # rad
    sigma: 0.15  # m: score kernel
    max_points: 90  # returns scored per pose
    per_rotation: 3  # peaks kept per rotation
    candidates: 10  # poses returned
    nms_translation: 0.4  # m
    nms_rotation: 0.1  # rad
    max_cells: 20000000  # largest search grid (memory bound)
  search_conflict_weight: 2.0
  search_conflict_scans: 5
  search_free_margin: 0.2  # m
  search_min_inliers: 0.2
  search_motion_weight_rotation: 0.2  # per rad
  search_motion_weight_translation: 0.03  # per m
  search_guess_margin: 0.05
  search_trigger_inliers: 0.9
  anchored_min_inliers: 0.0  # odometry-anchored refinement before a fallback (0: never)
  anchored_max_shift: 0.3  # m: the most it may move the odometry
  anchored_max_rotation_deg: 15.0  # deg
  anchored_weak: false  # weigh anchored steps like fallbacks in the pose graph
  step_check: false  # before a fallback: the odometry-anchored refinement if consistent with the odometry
  check_weak: false  # weigh checked steps like fallbacks in the pose graph
  check_min_inliers: 0.1
  check_max_chi2: 11.34  # of the correction under the odometry sigmas (3 dof)
  check_max_conflict: 0.05  # returns in free space, at most
  guess_sigma_translation: 0.0  # m: last motion as a prior of the hypotheses (0: none)
  guess_sigma_rotation_deg: 20.0  # deg
  search_restart_offset: 0.2  # m
  search_restart_rotation_deg: 2.8647889757  # deg
  alternative_margin: 0.12
  alternative_min_distance: 0.5  # m
  point_map:
    voxel: 0.03  # m: returns thinned to one per voxel
    normal_radius: 0.2  # m: neighbours that fit a return's line
    normal_min_points: 4  # fewer neighbours: no line
    max_thickness: 0.05  # m: a thicker neighbourhood is not a line
    cell: 0.3  # m: lookup grid
  point_match:
    iterations: 15  # Gauss-Newton iterations against the point map
    final_iterations: 10  # iterations at the final gate
    max_distance_start: 0.3  # m: first gate
    max_distance_end: 0.08  # m: last gate
    robust_scale: 0.03  # m: robust kernel scale
    point_to_point_weight: 0.1  # weight of returns with no line
    damping: 0.001  # Levenberg damping
    converged_translation: 1e-05  # m
    converged_rotation: 1e-06  # rad
    inlier_distance: 0.05  # m: a return agrees within this
    point_sigma: 0.1  # m: noise of a return, for the covariance
  matcher:
    method: all  # generators: successive, random, perpendicular, all, or a '+'-joined union
    corners:
      vertex_tolerance: 20.0  # m: two segments whose lines cross within this of both make a corner
      min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
      max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
    generators:
      amplitude_tolerance: 0.1745329252  # rad: corners paired only when their amplitudes agree this well
      histogram_buckets: 36  # orientation histogram buckets of the perpendicular generator (K)
      histogram_spread: 1  # neighbouring buckets that also count as the principal direction
      random_initial_pool: 8  # longest segments the random generator starts from
      random_draws_per_segment: 4  # random draws per segment of the pool
    test:
      max_angle: 0.0872664626  # rad: matched segments are this parallel
      max_distance: 0.15  # m: each end of the overlap within this of the other line
      min_overlap: 0.05  # m: shorter overlaps do not count
    refine:
      iterations: 8  # Gauss-Newton iterations on the matched segments
      test:
        max_angle: 0.1221730476  # rad: matched segments are this parallel
        max_distance: 0.25  # m: each end of the overlap within this of the other line
        min_overlap: 0.05  # m: shorter overlaps do not count
      converged_translation: 1e-04  # m: a step shorter than this stops
      converged_rotation: 1e-05  # rad: a turn smaller than this stops
      min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
    final_test:
      max_angle: 0.0523598776  # rad: matched segments are this parallel
      max_distance: 0.06  # m: each end of the overlap within this of the other line
      min_overlap: 0.05  # m: shorter overlaps do not count
    free_space_weight: 1.0  # measure lost per metre of segment moved into seen-empty space
    free_space_margin: 0.3  # m: how deep in free space a segment must lie to count
    free_space_step: 0.1  # m: sampling step along segments for the free-space check
    point_refine: true  # polish the winner on the raw returns
    point_refinement:
      iterations: 20  # point-to-line iterations
      max_distance_start: 0.4  # m: correspondence gate at the first iteration
      max_distance_end: 0.1  # m: gate at the last
      max_distance_mid: 0.0  # m: a middle gate held until the step stops (0: none)
      stage_converged: 1e-04  # m: a held gate is left when the step is shorter
      huber_scale: 0.0  # m: Huber kernel scale (0: least squares)
      normal_neighbour_distance: 0.25  # m: neighbours that give a return its line
    point_refine_max_shift: 0.3  # m: the polish may move the winner this far
    prior_free_polish:
      iterations: 60  # point-to-line iterations
      max_distance_start: 0.6  # m: correspondence gate at the first iteration
      max_distance_end: 0.1  # m: gate at the last
      max_distance_mid: 0.3  # m: a middle gate held until the step stops (0: none)
      stage_converged: 1e-04  # m: a held gate is left when the step is shorter
      huber_scale: 0.08  # m: Huber kernel scale (0: least squares)
      normal_neighbour_distance: 0.25  # m: neighbours that give a return its line
    prior_free_polish_max_shift: 0.4  # m: the same without a prior
    point_inlier_distance: 0.05  # m: a return agrees within this
    max_corners: 60  # strongest corners kept per map
    refine_top: 8  # best distinct candidates refined
    segment_ends: true  # segment ends as virtual corners without a prior (corridors)
    segment_end_min_length: 0.3  # m: shorter segments give no end candidate
    segment_end_max_segments: 8  # longest segments per map used for ends
    segment_end_refine: 4  # segment-end candidates refined
    segment_end_point_weight: 0.05  # measure per agreeing raw return in the ranking
    segment_end_point_stride: 4  # every n-th return sampled for that
    prefilter_segments: 8  # longest segments of M2 in the prefilter measure
    prefilter_keep: 64  # candidates kept by the prefilter
    refine_min_eigen_ratio: 0.001  # truncated Gauss-Newton step without a prior
    point_score_weight: 0.05  # score per return on the other scan's surface
    point_score_distance: 0.1  # m: on the surface within this
    point_score_gate: 0.3  # m: the surface is the line through the nearest return within this
    point_conflict_weight: 0.2  # score lost per return moved into free space
    point_conflict_stride: 4  # every n-th return checked for that
    point_vote: true  # correlative point vote for weak or ambiguous winners
    point_vote_below: 0.5  # runs when the winner scores under this share of a perfect overlap
    point_vote_ambiguity: 0.02  # or has a rival elsewhere within this
    point_vote_rotations: 6  # strongest rotation peaks searched
    point_vote_bin: 0.034906585  # rad: rotation vote bins
    point_vote_stride: 4  # every n-th return of M2 votes
    point_vote_search:
      window: 3.5  # m: translations searched either way
      cell: 0.1  # m: translation bins
      per_rotation: 10  # peaks kept per rotation
      nms_translation: 0.3  # m: peaks closer than this are one
    point_vote_refine: 6  # best point-vote peaks refined
    nms_translation: 0.3  # m: candidates closer than this are one
    nms_rotation: 0.0872664626  # rad: and turned less than this
    random_good_fraction: 0.5  # random generator: a draw is good above this share
    random_seed: 42  # seed of the random generator
vote_grid:
  resolution: 0.05  # m: cell size (section 2.3: 5 cm)
  free_vote: 1  # added when a cell is seen free
  occupied_vote: 3  # subtracted when a return falls in it
  min_vote: -100
  max_vote: 100
  hit_margin: 0.05  # m
  max_hit_margin: 1.0  # m
  max_surface_gap: 0.5  # m
  free_threshold: 2  # votes at or above: free
  occupied_threshold: -5  # votes at or below: obstacle
  neighbour_support: true
segment_map:
  max_angle: 0.0872664626  # rad
  max_distance: 0.08  # m
  max_gap: 0.2  # m
  min_support: 1
  max_rounds: 16
vectorize:
  min_length: 0.3  # m
  max_line_distance: 1.0  # m
  max_angle_difference: 0.17453292519943295  # rad
  min_cells: 4
  fill_unknown_gaps: true
  close_obstacle_gaps: true
  fill_seams: true
floorcam:
  analysis:
    moments:
      window_px: 7  # px: side of the moment window of eq. 9 (odd, 1..15)
      grid_step_px: 4  # px: the sparse kernel's grid spacing (1: dense)
      threads: 0  # threads of the moment kernel (0: all cores); --threads overrides
    sparse_moments: true  # moments on the sparse grid (false: every pixel); --dense overrides
    threshold:
      l_static: 0.07  # HSL lightness (0..1): the static part of eq. 10's threshold on L
      l_dynamic: 3.0  # times the floor sample's robust spread of L
      h_static_deg: 10.0  # deg: the static part of the threshold on hue
      h_dynamic: 3.0  # times the sample's robust circular spread of hue
      min_saturation_for_hue: 0.1  # HSL S (0..1): hue is tested only above this
      s_static: 0.05  # HSL S (0..1): the static part of the threshold on saturation
      s_dynamic: 3.0  # times the sample's robust spread of S
      moment_gain: 6.0  # eq. 10: moment_max = this times the sample's moment percentile
      moment_percentile: 0.95  # (0..1] the percentile of the sample's 4th moments
      min_filter: 0.15  # (0..1): eq. 10's filter below this is an obstacle whatever the colour
      illumination_fit: true  # reference L as a quadratic surface from a first pass
    sample_size_px: 64  # px: side of the floor sample square at the bottom centre
    morphology_px: 5  # px: opening and closing square (odd, 1: none)
    min_region_px: 400  # px: smaller free blobs and obstacle holes are removed
    polygon_epsilon_px: 2.0  # px: the free-floor polygon is simplified by at most this
    polygon_max_range_m: 10.0  # m: the polygon's rays are clipped to this
  calibration:
    square_side_m: 0.21  # m: side of the white square (the paper's 21 cm); --square overrides
    min_images: 4  # fewer calibration images are refused
    max_iterations: 200  # Levenberg-Marquardt iterations of each stage
    joint_refinement: true  # refine M and T together at the end
    min_pose_information: 0.01  # m per m (and per rad): the poses must determine T at least this well
    homography:
      max_iterations: 100  # Levenberg-Marquardt iterations
      relative_tolerance: 1e-12  # stop when the squared error improves by less than this share
  square:
    min_area_px: 150.0  # px^2: the square's smallest image area
    max_area_fraction: 0.5  # its largest share of the image
    min_fill: 0.85  # contour area / quadrilateral area of a candidate
    min_contrast: 20.0  # grey levels between the square's inside and its surroundings
    border_margin_px: 2  # px: vertices closer to the border are refused
    max_edge_rms_px: 0.6  # px: edge points' spread about a side's fitted line
  mapping:
    column_step_px: 4  # px: every n-th image column is a ray; --column-step overrides
    max_range_m: 4.0  # m: floor farther than this is not mapped; --max-range overrides
    min_obstacle_px: 3  # px: shorter non-free runs up a column are skipped
omni:
  edges:
    panorama:
      azimuth_step_deg: 0.25  # deg: row spacing of the unwrapped image
      radius_step_px: 1.0  # px: column spacing
      inner_radius_px: 10.0  # px: the first column's image radius
      rim_margin_px: 1.0  # px: the last column stays this far inside the rim
      pad_rows: 8  # rows repeated at both ends (no wrap-around in the filters)
    min_run_px: 8.0  # px: shortest radial run of gradient that makes an edge
    max_gap_px: 2.0  # px: weak samples bridged inside a run
    hysteresis: 0.5  # a run extends over samples above this share of the threshold
    max_drift_rows: 1.5  # rows: a line drifting more over its run is not radial
    noise_factor: 3.0  # gradient threshold in robust noise units of its radius
    min_contrast: 5.0  # grey levels: and at least this step
    rim_reach_px: 4.0  # px: a line must reach this close to the rim ...
    long_run_px: 30.0  # px: ... unless it is at least this long
    suppression_deg: 0.6  # deg: non-maximum suppression across azimuth
    contact_search_px: 4.0  # px: the floor contact is looked for this far out of the run's end
    contact_samples: 6  # floor/wall boundary samples on each side of the line ...
    contact_first_arc_px: 2.0  # px: ... from this arc away from it, 1 px apart
    contact_agree_px: 1.0  # px: the two sides' floor contacts are averaged when this close
    blind_margin_px: 0.5  # px: an end this close to a mirror part boundary is no contact
  localizer:
    tracker:
      azimuth_sigma_rad: 0.0087  # rad: detector azimuth noise
      azimuth_process_sigma_rad: 0.0035  # rad per frame: what the motion model misses
      distance_sigma_rel: 0.02  # share of the distance (paper 3.2: about 2%)
      distance_sigma_floor_m: 0.01  # m
      initial_inverse_distance_per_m: 0.3  # 1/m: an edge first seen without a floor contact
      initial_inverse_distance_sigma_per_m: 0.35  # 1/m
      max_inverse_distance_per_m: 5.0  # 1/m: nothing is nearer than its inverse
      odometry:
        trans_sigma_per_m: 0.05  # m per m driven: along-track and lateral error
        rot_sigma_per_m: 0.035  # rad per m driven: heading drift
        rot_sigma_per_rad: 0.05  # rad per rad turned
        trans_sigma_floor_m: 0.002  # m per increment (keeps P positive definite)
        rot_sigma_floor_rad: 0.001  # rad per increment
      gate_probability: 0.997  # chi-square gate of a detection against a track
      max_gate_rad: 0.14  # rad: and at most this far, however uncertain the track
      min_birth_separation_rad: 0.017  # rad: no new track this close to a prediction
      confirm_hits: 3  # hits before a track counts as an edge
      tentative_max_misses: 1  # an unconfirmed track dies at this many misses
      max_misses: 4  # a confirmed track dies after this many misses in a row
      common_rotation_min_tracks: 3  # confirmed tracks agreeing on a common rotation (0: never)
      keep_finished: false  # keep dead tracks (omni tracks keeps them anyway)
    odometry:
      trans_sigma_per_m: 0.05  # m per m driven: along-track and lateral error
      rot_sigma_per_m: 0.035  # rad per m driven: heading drift
      rot_sigma_per_rad: 0.05  # rad per rad turned
      trans_sigma_floor_m: 0.002  # m per increment (keeps P positive definite)
      rot_sigma_floor_rad: 0.001  # rad per increment
    initial_sigma_xy_m: 0.02  # m: the initial pose's position uncertainty
    initial_sigma_theta_rad: 0.0087  # rad
    bearing_sigma_rad: 0.0122  # rad: an edge's azimuth noise in the update; --bearing-sigma-deg overrides
    use_distance: true  # floor-contact distances in the update; --no-distance overrides
    distance_sigma_floor_m: 0.01  # m: sigma(D) = floor + rel D + quad D^2
    distance_sigma_rel: 0.02  # share of D
    distance_sigma_quad_per_m: 0.01  # 1/m
    min_landmark_range_m: 0.15  # m: map edges considered lie beyond this ...
    max_landmark_range_m: 8.0  # m: ... and within this of the predicted pose
    gate_probability: 0.99  # chi-square gate of a track against a map edge
    ambiguity_margin: 4.0  # Mahalanobis^2 the runner-up must exceed the best by
    min_track_hits: 2  # a track is used from this many hits on
    label_max_failures: 2  # failed gates before a track forgets its map edge
    triangulation_views: 8  # views of a track triangulated for its distance
    triangulated_range_max_rel_sigma: 0.3  # share of D a triangulated sigma must stay below
    triangulation:
      azimuth_sigma_rad: 0.0087  # rad: for the result's covariance
      min_parallax_rad: 0.035  # rad: rays closer to parallel fix no point
      max_iterations: 10  # Gauss-Newton iterations on the azimuth residuals
    selection:
      max_references: 12  # edges per frame at most (section 3.3)
      sectors: 8  # azimuth sectors they are spread over
      min_age_frames: 2  # frames an edge must have been tracked
      near_distance_m: 1.0  # m: nearer edges score fully, farther ones as 1/D
      ahead_weight: 0.3  # score of an edge ahead or behind (1: lateral)
    recovery:
      enabled: true  # detect a lost pose filter and re-localize from the map
      min_ranged_tracks: 3  # tracks with a distance a frame needs to test the filter
      min_consistent_share: 0.34  # a frame is inconsistent when fewer of them fit a map edge
      lost_frames: 4  # inconsistent frames in a row: lost
      confirm_frames: 2  # re-localizations on consecutive frames that must agree ...
      agree_position_m: 0.15  # m: ... to within this ...
      agree_heading_rad: 0.07  # rad: ... and this
      restart_sigma_xy_m: 0.05  # m: the restarted filter's position sigma (at least)
      restart_sigma_theta_rad: 0.02  # rad: its heading sigma (at least)
      relocalization:
        gate_sigmas: 3.0  # a detection is explained within this many sigmas
        ambiguity_margin: 4.0  # a match refines the pose only if no other map edge fits within this
        min_pair_separation_m: 0.25  # m: two points this close fix no heading
        min_range_m: 0.15  # m: map edges considered lie beyond this ...
        max_range_m: 8.0  # m: ... and within this of a hypothesis
        min_inliers: 5  # detections the answer must explain ...
        min_distance_inliers: 2  # ... of which this many with a matching distance
        min_inlier_share: 0.5  # ... and this share of the detections with a distance
        min_score_margin: 2.0  # score the best must beat every distinct pose by
        distinct_position_m: 0.3  # m: poses further apart are distinct ...
        distinct_heading_rad: 0.17  # rad: ... or turned more
        refine_best: 24  # hypotheses refined after the first scoring
planning:
  obstacles:
    unknown_is_obstacle: true  # unknown cells are obstacles; --unknown overrides
    closing_cells: 1  # cells: closing joins wall fragments up to twice this apart; --closing
    min_obstacle_area_m2: 0.01  # m^2: smaller obstacle components are dropped; --min-obstacle
    min_hole_area_m2: 0.1  # m^2: smaller enclosed free pockets are filled; --min-hole
    smoothing_m: 0.04  # m: outline notches up to this deep are filled; --smoothing
  grow:
    robot_width_m: 0.5  # m: obstacles grow by half of it; --robot-width overrides
    max_arc_step_rad: 0.39269908169872414  # rad: largest angle one edge of a grown corner covers
  visibility:
    bucket_m: 0.5  # m: side of the buckets that index the grown obstacles
    contact_tolerance_m: 1e-07  # m: a segment is blocked only deeper than this
  grid_planner:
    max_expansions: 50000000  # cells the A* baseline expands before it gives up
coop:
  filter:
    threads: 1  # threads of a robot's cross-correlation update (0: all cores); --threads overrides
    grain: 2048  # robots per parallel chunk of that update
service:
  map:
    segment_point_step_m: 0.03  # m: a segment map becomes wall points this far apart
    point_map:
      voxel: 0.03  # m: returns thinned to one per voxel
      normal_radius: 0.2  # m: neighbours that fit a return's line
      normal_min_points: 4  # fewer neighbours: no line
      max_thickness: 0.05  # m: a thicker neighbourhood is not a line
      cell: 0.3  # m: lookup grid
    vectorize:
      min_length: 0.3  # m
      max_line_distance: 1.0  # m
      max_angle_difference: 0.17453292519943295  # rad
      min_cells: 4
      fill_unknown_gaps: true
      close_obstacle_gaps: true
      fill_seams: true
    localizer:
      map_corners:
        vertex_tolerance: 1.5  # m: two segments whose lines cross within this of both make a corner
        min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
        max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
      partial_corners:
        vertex_tolerance: 20.0  # m: two segments whose lines cross within this of both make a corner
        min_amplitude: 0.3490658504  # rad: flatter corners are not landmarks
        max_amplitude: 2.7925268032  # rad: sharper corners are not landmarks
      max_amplitude_difference: 0.1745329252  # rad: corner pairs of similar amplitude (section 2.4)
      max_partial_corners: 60  # strongest corners of the partial map
      hypothesis_weight: 10.0  # eq. 11's 10
      cell: 0.1  # m: the Gaussian sum's array
      sigma: 0.2  # m: each hypothesis' Gaussian
      gaussian_cutoff: 3.0  # sigmas where a Gaussian is cut
      margin: 1.0  # m: array margin around the map
      max_maxima: 0  # local maxima examined (0: all)
      orientations_per_maximum: 0  # orientations per maximum (0: all)
      coarse_field:
        cell: 0.05  # m
        sigma: 0.25  # m
        max_distance: 0.6  # m
        max_angle: 0.5235987756  # rad
      field:
        cell: 0.05  # m
        sigma: 0.1  # m
        max_distance: 0.3  # m
        max_angle: 0.5235987756  # rad
      coarse_step: 0.25  # m
      max_coarse_samples: 64
      screen_samples: 8
      screen_fraction: 0.5
      fine_step: 0.05  # m
      refine_top: 20
      conflict_weight: 0.3
      conflict_margin: 0.3  # m
      conflict_ray_stride: 4
      orientation_bin: 0.0872664626  # rad
      refine:
        iterations: 12  # Gauss-Newton iterations on the matched segments
        test:
          max_angle: 0.1745329252  # rad: matched segments are this parallel
          max_distance: 0.3  # m: each end of the overlap within this of the other line
          min_overlap: 0.05  # m: shorter overlaps do not count
        converged_translation: 1e-04  # m: a step shorter than this stops
        converged_rotation: 1e-05  # rad: a turn smaller than this stops
        min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
      refine_tight:
        iterations: 8  # Gauss-Newton iterations on the matched segments
        test:
          max_angle: 0.0872664626  # rad: matched segments are this parallel
          max_distance: 0.1  # m: each end of the overlap within this of the other line
          min_overlap: 0.05  # m: shorter overlaps do not count
        converged_translation: 1e-04  # m: a step shorter than this stops
        converged_rotation: 1e-05  # rad: a turn smaller than this stops
        min_eigen_ratio: 0.0  # directions weaker than this share of the strongest are not moved
      K: 10.0  # eq. 12
      K1: 180.0  # eq. 12 (degrees of amplitude, as the paper writes it)
      K2: 0.1  # eq. 12 (m)
      pair_max_angle: 0.0872664626  # rad
      pair_max_distance: 0.2  # m
      distinct_translation: 0.5  # m: the runner-up is another place beyond this
      distinct_rotation: 0.1745329252  # rad
      decide: likelihood  # likelihood or eq12
  tracker:
    match:
      iterations: 15  # Gauss-Newton iterations against the point map
      final_iterations: 10  # iterations at the final gate
      max_distance_start: 0.3  # m: first gate
      max_distance_end: 0.08  # m: last gate
      robust_scale: 0.03  # m: robust kernel scale
      point_to_point_weight: 0.1  # weight of returns with no line
      damping: 0.001  # Levenberg damping
      converged_translation: 1e-05  # m
      converged_rotation: 1e-06  # rad
      inlier_distance: 0.05  # m: a return agrees within this
      point_sigma: 0.1  # m: noise of a return, for the covariance
    min_inliers: 0.5  # share of a frame's returns on the walls to be TRACKED; --track-min-inliers
    max_correction_m: 0.5  # m: a larger correction of the prior is a jump
    max_correction_rad: 0.35  # rad
    odometry_sigma_m: 0.1  # m per frame: the prior's standard deviation
    odometry_sigma_rad: 0.0872664626  # rad per frame
    lost_after: 1  # frames in a row that fail to track before relocalizing
    relocalize_candidates: 8  # the voting localizer's best answers refined
    relocalize_min_inliers: 0.6  # share of returns agreeing for a relocalization
    relocalize_conflict_per_m: 0.05  # score lost per m of wall in seen-free space
    relocalize_conflict_margin_m: 0.3  # m: how deep in free space that wall lies
    relocalize_scans: 5  # frames localized together; --relocalize-scans overrides
    relocalize_min_scans: 3  # frames before one is tried; --relocalize-min-scans
    relocalize_min_confidence: 0.1  # 1 - runner-up / winner; --relocalize-min-confidence
    extraction:
      split_distance: 0.05  # m: split-and-merge splits where a point is further from the line
      split_distance_per_metre: 0.005  # m per m of range added to that
      break_distance: 0.25  # m: a range jump breaks a segment
      break_distance_factor: 10.0  # times the ray spacing at that range
      merge_angle: 0.0872664626  # rad: neighbouring segments this parallel are merged
      min_points: 3  # fewer returns make no segment
      min_length: 0.15  # m: shorter segments are dropped
      end_outlier_distance: 0.03  # m
      corner_snap_distance: 0.08  # m
