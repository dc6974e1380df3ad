#!/usr/bin/env python3
"""The MPI scaling model of docs/PERFORMANCE.md, "Training over MPI ranks" (issue #20).

T(P) = s(lambda) + ceil(lambda E / P) t_ep + 4 ceil(log2 P) alpha + lambda E 88 B / beta,
one rank per core; the inputs are the measured figures named there."""
import math
t_ep = 0.154     # s CPU per 700-step episode, measured (user time / episodes)
B = 88           # bytes per episode result
def comm(P, jobs, alpha, beta):
    if P == 1: return 0.0
    L = math.ceil(math.log2(P))
    return 4 * L * alpha + jobs * B / beta + 2 * P * 8 / beta
def T(P, lam, E, serial, alpha, beta):
    jobs = lam * E
    return serial(lam) + math.ceil(jobs / P) * t_ep + comm(P, jobs, alpha, beta)
nets = {"Ethernet (alpha 50 us, 1 GB/s)": (50e-6, 1e9), "InfiniBand (alpha 2 us, 10 GB/s)": (2e-6, 1e10)}
strategies = {
  # full CMA-ES n=4803: ask+tell 135 ms + eigendecomposition 274 ms amortised + checkpoint 376 ms (rank 0)
  "cmaes-full": (8, 3, lambda lam: 0.135 * lam / 8 + 0.274 + 0.376),
  # sep-CMA-ES: 0.56 ms at lambda 8 (~0.07 ms per candidate), checkpoint ~5 ms
  "cmaes-sep": (29, 3, lambda lam: 0.00007 * lam + 0.005),
  # OpenAI-ES / PGPE: 37 ms at lambda 200 (0.185 ms per candidate), checkpoint ~5 ms
  "es": (200, 1, lambda lam: 0.000185 * lam + 0.005),
}
Ps = [1, 2, 8, 16, 32, 64, 128, 256, 512]
for net, (a, b) in nets.items():
    print("##", net)
    for name, (lam, E, s) in strategies.items():
        t1 = T(1, lam, E, s, a, b)
        row = []
        for P in Ps:
            tp = T(P, lam, E, s, a, b)
            row.append(f"P{P}: {1/tp:.2f} gen/s {t1/tp:.1f}x")
        print(name, f"lam {lam} E {E}", " | ".join(row))
    # population (E episodes each) from which P runs at >= 50 % efficiency
    for name, (lam0, E, s) in strategies.items():
        out = []
        for P in Ps[2:]:
            lam_min = None
            for lam in range(2, 200001, 2):
                t1 = T(1, lam, E, s, a, b); tp = T(P, lam, E, s, a, b)
                if t1 / tp / P >= 0.5:
                    lam_min = lam; break
            # and the best speed-up over all lam (efficiency limit)
            out.append(f"P{P}: {lam_min}")
        print("lam_50%", name, " ".join(out))
    # largest useful P at the default population: the P after which doubling gains < 10 %
    for name, (lam, E, s) in strategies.items():
        P = 1
        while True:
            if T(P, lam, E, s, a, b) / T(2 * P, lam, E, s, a, b) < 1.10: break
            P *= 2
        print("stops", name, f"lam {lam}: doubling past P = {P} gains < 10 %; speed-up there {T(1,lam,E,s,a,b)/T(P,lam,E,s,a,b):.1f}x")
