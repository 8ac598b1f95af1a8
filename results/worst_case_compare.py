# Sampled, corner and searched maxima of /worst_case in two campaign files of the same study.
import sys, h5py
def read(path):
    out = {}
    with h5py.File(path, 'r') as f:
        wc = f['worst_case']
        method = wc.attrs.get('method', 'compass')
        method = method.decode() if isinstance(method, bytes) else method
        for name in wc.attrs['objectives']:
            name = name.decode() if isinstance(name, bytes) else name
            g = wc[name]
            s = g['summary'][()] if 'summary' in g else [float('nan')] * 2
            ev = int(g['evaluations'][()].sum()) if 'evaluations' in g else 0
            out[name] = dict(sampled=s[0], searched=s[1], corner=g.attrs.get('corner_max', float('nan')), evals=ev)
    return method, out
m0, a = read(sys.argv[1]); m1, b = read(sys.argv[2])
print(f"| objective | sampled max | {m0}: searched max (evaluations) | worst corner | {m1}: searched max (evaluations) | change |")
print("|---|---|---|---|---|---|")
for name in b:
    x = b[name]
    if name in a:
        y = a[name]
        print(f"| {name} | {x['sampled']:.5g} | {y['searched']:.5g} ({y['evals']}) | {x['corner']:.5g} | {x['searched']:.5g} ({x['evals']}) | {100*(x['searched']/y['searched']-1):+.2f} % |")
    else:
        print(f"| {name} | {x['sampled']:.5g} | not searched | {x['corner']:.5g} | {x['searched']:.5g} ({x['evals']}) | |")
