# held-out map rooms_02: HeldoutMap(name='rooms_02', family='rooms', width=12.5, height=15.0, resolution=0.05, seed=1000002, clutter=0.0)
image: rooms_02.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
