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
