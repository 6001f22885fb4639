# held-out map rooms_07: HeldoutMap(name='rooms_07', family='rooms', width=18.0, height=13.5, resolution=0.05, seed=1000007, clutter=0.027)
image: rooms_07.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
