# held-out map angled_05: HeldoutMap(name='angled_05', family='angled', width=14.5, height=11.5, resolution=0.05, seed=1000005, clutter=0.007)
image: angled_05.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
