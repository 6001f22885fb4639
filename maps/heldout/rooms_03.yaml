# held-out map rooms_03: HeldoutMap(name='rooms_03', family='rooms', width=9.5, height=8.5, resolution=0.05, seed=1000003, clutter=0.09)
image: rooms_03.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
