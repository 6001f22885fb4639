# held-out map hall_09: HeldoutMap(name='hall_09', family='hall', width=15.0, height=9.0, resolution=0.05, seed=1000009, clutter=0.044)
image: hall_09.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
