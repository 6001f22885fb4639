# held-out map hall_06: HeldoutMap(name='hall_06', family='hall', width=15.5, height=9.0, resolution=0.05, seed=1000006, clutter=0.0)
image: hall_06.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
