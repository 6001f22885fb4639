# held-out map hall_05: HeldoutMap(name='hall_05', family='hall', width=15.0, height=8.5, resolution=0.05, seed=1000005, clutter=0.143)
image: hall_05.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
