# held-out map angled_02: HeldoutMap(name='angled_02', family='angled', width=16.5, height=13.5, resolution=0.05, seed=1000002, clutter=0.0)
image: angled_02.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
