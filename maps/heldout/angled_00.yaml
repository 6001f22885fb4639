# held-out map angled_00: HeldoutMap(name='angled_00', family='angled', width=8.5, height=9.0, resolution=0.05, seed=1000000, clutter=0.0)
image: angled_00.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
