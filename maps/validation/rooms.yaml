# curinav map generate --family rooms --size 16x12 --resolution 0.05 --seed 900000 --clutter 0.05
# floor plan rooms_16x12_r0.05_s900000_c0.05
image: rooms.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
