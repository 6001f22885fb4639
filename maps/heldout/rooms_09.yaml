# held-out map rooms_09: HeldoutMap(name='rooms_09', family='rooms', width=20.0, height=15.5, resolution=0.05, seed=1000009, clutter=0.1)
image: rooms_09.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
