# held-out map hall_02: HeldoutMap(name='hall_02', family='hall', width=18.5, height=15.5, resolution=0.05, seed=1000002, clutter=0.0)
image: hall_02.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
