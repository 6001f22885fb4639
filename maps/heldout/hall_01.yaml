# held-out map hall_01: HeldoutMap(name='hall_01', family='hall', width=13.0, height=14.5, resolution=0.05, seed=1000001, clutter=0.042)
image: hall_01.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
