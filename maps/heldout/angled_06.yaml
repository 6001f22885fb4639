# held-out map angled_06: HeldoutMap(name='angled_06', family='angled', width=16.0, height=8.0, resolution=0.05, seed=1000006, clutter=0.0)
image: angled_06.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
