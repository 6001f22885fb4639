# held-out map angled_07: HeldoutMap(name='angled_07', family='angled', width=8.5, height=8.5, resolution=0.05, seed=1000007, clutter=0.044)
image: angled_07.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
