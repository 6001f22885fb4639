# held-out map rooms_00: HeldoutMap(name='rooms_00', family='rooms', width=8.0, height=9.0, resolution=0.05, seed=1000000, clutter=0.0)
image: rooms_00.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
