# held-out map hall_08: HeldoutMap(name='hall_08', family='hall', width=16.5, height=13.5, resolution=0.05, seed=1000008, clutter=0.0)
image: hall_08.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
