# held-out map rooms_01: HeldoutMap(name='rooms_01', family='rooms', width=14.5, height=13.0, resolution=0.05, seed=1000001, clutter=0.051)
image: rooms_01.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
