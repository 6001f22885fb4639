# curinav map generate --family hall --size 25x15 --resolution 0.05 --seed 900001 --clutter 0.1
# floor plan hall_25x15_r0.05_s900001_c0.1
image: hall.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
