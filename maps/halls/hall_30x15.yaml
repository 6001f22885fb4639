# curinav map generate --family hall --size 30x15 --resolution 0.05 --seed 1000500 --clutter 0.1
# floor plan hall_30x15_r0.05_s1000500_c0.1
image: hall_30x15.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
