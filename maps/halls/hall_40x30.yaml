# curinav map generate --family hall --size 40x30 --resolution 0.05 --seed 1000501 --clutter 0.1 --slam
# floor plan hall_40x30_r0.05_s1000501_c0.1_slam
image: hall_40x30.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
