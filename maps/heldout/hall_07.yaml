# held-out map hall_07: HeldoutMap(name='hall_07', family='hall', width=11.0, height=13.0, resolution=0.05, seed=1000007, clutter=0.125)
image: hall_07.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
