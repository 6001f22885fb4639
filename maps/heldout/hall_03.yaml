# held-out map hall_03: HeldoutMap(name='hall_03', family='hall', width=10.5, height=15.0, resolution=0.05, seed=1000003, clutter=0.145)
image: hall_03.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
