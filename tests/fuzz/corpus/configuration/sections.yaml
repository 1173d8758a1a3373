matcher:
  method: successive+random
  corners:
    vertex_tolerance: 10.0
localizer:
  cell: 0.2
