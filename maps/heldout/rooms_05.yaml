# held-out map rooms_05: HeldoutMap(name='rooms_05', family='rooms', width=16.5, height=13.5, resolution=0.05, seed=1000005, clutter=0.078)
image: rooms_05.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
