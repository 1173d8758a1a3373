threads: 2
max_cells: 1000000
extraction:
  split_distance: 0.04
  min_points: 4
