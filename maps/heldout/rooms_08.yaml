# held-out map rooms_08: HeldoutMap(name='rooms_08', family='rooms', width=15.0, height=9.5, resolution=0.05, seed=1000008, clutter=0.0)
image: rooms_08.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
