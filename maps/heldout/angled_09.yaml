# held-out map angled_09: HeldoutMap(name='angled_09', family='angled', width=12.0, height=12.0, resolution=0.05, seed=1000009, clutter=0.122)
image: angled_09.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
