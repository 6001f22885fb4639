# held-out map angled_01: HeldoutMap(name='angled_01', family='angled', width=14.5, height=13.5, resolution=0.05, seed=1000001, clutter=0.131)
image: angled_01.pgm
mode: trinary
resolution: 0.05
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
