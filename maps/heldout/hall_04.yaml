# held-out map hall_04: HeldoutMap(name='hall_04', family='hall', width=11.5, height=11.0, resolution=0.05, seed=1000004, clutter=0.0)
image: hall_04.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
