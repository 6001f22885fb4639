# held-out map angled_04: HeldoutMap(name='angled_04', family='angled', width=18.5, height=12.5, resolution=0.05, seed=1000004, clutter=0.0)
image: angled_04.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
