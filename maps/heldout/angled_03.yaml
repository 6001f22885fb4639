# held-out map angled_03: HeldoutMap(name='angled_03', family='angled', width=15.0, height=12.5, resolution=0.05, seed=1000003, clutter=0.09)
image: angled_03.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
