# curinav map generate --family angled --size 16x12 --resolution 0.05 --seed 900002 --clutter 0.05
# floor plan angled_16x12_r0.05_s900002_c0.05
image: angled.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
