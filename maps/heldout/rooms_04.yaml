# held-out map rooms_04: HeldoutMap(name='rooms_04', family='rooms', width=16.5, height=12.0, resolution=0.05, seed=1000004, clutter=0.0)
image: rooms_04.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
