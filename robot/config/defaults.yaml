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
