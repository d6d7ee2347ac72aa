#!/usr/bin/env python3
"""The communication model of docs/parallel.md: the coupled step per step pair (two fluid steps)
and rank, for the z-slabs as built (grains replicated) and for what is not built yet (3-D blocks,
grains owned by rank). Costs measured on the project's machine (docs/parallel.md lists where
each comes from); run `python3 docs/comm_model.py`."""
import math

T_CELL, T_LINK, T_FACE = 12e-9, 16e-9, 200e-9   # s per fluid step: vector cell, grain link, face cell
T_DEM, T_CPL, T_JOB = 0.29e-6, 3.5e-6, 2.6e-6   # s per grain and pair: DEM, coupling, shaking job
CPL_REPLICATED = 0.6                             # part of the coupling every slab repeats
LINKS_PER_FLUID = 4.3                            # in the deposit at 6 cells per diameter
HALO = 3                                         # planes per shared side (moving grains)
POP_BYTES = 15 * 8
NETS = {"node": (0.5e-6, 5e9), "ib": (1.5e-6, 12e9)}   # latency (s), bandwidth (B/s)


def column(grains):
    """The default column's shape at `grains` grains: (nx, ny, nz, fluid cells, grain links)."""
    v = grains * math.pi / 6 * 6**3 / 0.56
    side = (v / 1.9) ** (1 / 3)
    nx = ny = round(side)
    nzd = round(1.9 * side)
    fluid_dep = 0.44 * nx * ny * nzd
    return nx, ny, nzd + 14, fluid_dep + nx * ny * 14, LINKS_PER_FLUID * fluid_dep


def one_rank(grains):
    nx, ny, nz, fluid, links = column(grains)
    lattice = 2 * (fluid * T_CELL + links * T_LINK + 2 * nx * ny * T_FACE)
    return lattice + grains * (T_DEM + T_CPL + T_JOB)


def slabs(grains, p, net):
    a, b = NETS[net]
    nx, ny, nz, fluid, links = column(grains)
    plane, cells = nx * ny, nx * ny * nz
    if p > 1 and nz / p < HALO:
        return None
    sides = 0 if p == 1 else (1 if p == 2 else 2)
    per_plane = 2 * plane * (fluid / cells * T_CELL + links / cells * T_LINK)
    lattice = 2 * (fluid * T_CELL + links * T_LINK + 2 * plane * T_FACE) / p + sides * HALO * per_plane
    cpl = T_CPL * (CPL_REPLICATED + (1 - CPL_REPLICATED) / p) if p > 1 else T_CPL
    grain = grains * (T_DEM + T_JOB + cpl)
    lg = math.log2(p) if p > 1 else 0
    halo_b = sides * HALO * plane * POP_BYTES
    msgs = 0.0
    loads = 0.0
    if p > 1:
        msgs += 2 * (a + halo_b / 2 / b)                 # two shifts
        msgs += 3 * 2 * a * lg                            # flags and guard
        msgs += 3 * 2 * a * lg + 2 * lg * ny * nz * 8 / b # covering's gathers
        loads = (p - 1 + lg) * (a + 48 * grains / b)      # loads along the ranks, then broadcast
        msgs += loads
    return dict(planes=nz / p, lattice=lattice, grains=grain, msgs=msgs, loads=loads,
                halo_mb=halo_b / 1e6, eff=one_rank(grains) / p / (lattice + grain + msgs))


def blocks(grains, p, net):
    """3-D cubic blocks, grains owned by rank (ghosts ignored), loads reduced in fixed point."""
    a, b = NETS[net]
    nx, ny, nz, fluid, links = column(grains)
    edge = (nx * ny * nz / p) ** (1 / 3)
    stepped = (edge + 2 * HALO) ** 3 / edge**3
    lattice = 2 * (fluid * T_CELL + links * T_LINK + 2 * nx * ny * T_FACE) / p * stepped
    grain = grains / p * (T_DEM + T_CPL + T_JOB)
    lg = math.log2(p)
    halo_b = 6 * HALO * edge**2 * POP_BYTES
    msgs = 6 * (a + halo_b / 6 / b) + 4 * 2 * a * lg
    return dict(edge=edge, lattice=lattice, grains=grain, msgs=msgs, halo_mb=halo_b / 1e6,
                eff=one_rank(grains) / p / (lattice + grain + msgs))


if __name__ == "__main__":
    for grains, p, net in [(425, 2, "node"), (1e5, 2, "node"), (1e5, 8, "ib"), (1e5, 64, "ib"), (1e5, 1024, "ib")]:
        m = slabs(grains, p, net)
        if m is None:
            print(f"slabs  {grains:>7.0f} grains {p:>5} ranks: impossible (fewer than {HALO} planes per rank)")
            continue
        print(f"slabs  {grains:>7.0f} grains {p:>5} ranks ({net}): {m['planes']:.1f} planes/rank, lattice "
              f"{m['lattice']*1e3:.2f} ms, grains {m['grains']*1e3:.2f} ms, messages {m['msgs']*1e3:.2f} ms "
              f"(loads {m['loads']*1e3:.2f}), halo {m['halo_mb']:.1f} MB per side, efficiency {m['eff']:.2f}")
    for p in [64, 1024]:
        m = blocks(1e5, p, "ib")
        print(f"blocks 100000 grains {p:>5} ranks (ib): edge {m['edge']:.0f} cells, lattice {m['lattice']*1e3:.2f} ms, "
              f"grains {m['grains']*1e3:.2f} ms, messages {m['msgs']*1e3:.2f} ms, halo {m['halo_mb']:.1f} MB, "
              f"efficiency {m['eff']:.2f}")
