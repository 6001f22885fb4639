# held-out map hall_00: HeldoutMap(name='hall_00', family='hall', width=12.5, height=13.0, resolution=0.05, seed=1000000, clutter=0.0)
image: hall_00.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
