# held-out map angled_08: HeldoutMap(name='angled_08', family='angled', width=16.5, height=10.0, resolution=0.05, seed=1000008, clutter=0.0)
image: angled_08.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
