# map_server grid written by ../make_office_grid.py from ../office.yaml
image: office.pgm
mode: trinary
resolution: 0.04
origin: [-0.25, -0.25, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.25
