# held-out map rooms_06: HeldoutMap(name='rooms_06', family='rooms', width=18.0, height=15.5, resolution=0.05, seed=1000006, clutter=0.0)
image: rooms_06.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
