#!/usr/bin/env python3
"""A scaling model of the distributed particle model for a cluster, from the
figures measured on this machine (README, "Distributed runs").

Per step, each process computes the bond passes of its n = N / P particles
(measured: seconds per particle-step on one core) and exchanges its halo twice
(displacements, then the force factors: 2 doubles per ghost each time, one
message to and from each neighbouring piece), plus one sum of two doubles over all
processes (the work of the loads and the NaN probe). Recursive bisection gives near-square pieces of
side s = sqrt(n) spacings; with a bond reach of r spacings a piece has
(s + 2 r)^2 - s^2 ghosts. Without overlap of the exchange and the interior
work, the efficiency is t_compute / (t_compute + t_halo + t_sum).

The DSIF extraction is split over the processes: at each output the
near-tip particles' fields (displacement, velocity, acceleration: 48 bytes a
particle) are gathered to rank 0 and broadcast to all, and each process sums
its share of every q-domain's samples (its MLS work and sums shrink as 1 / P);
the shares' K go to rank 0 (a gather and a broadcast of a few doubles). The
gather moves the near-tip bytes once into rank 0, the broadcast about twice
(scatter then allgather, as MPI does for large messages), plus log2(P)
latencies. The DSIF time and the near-tip particles are given measured at case
1's full resolution (d = 0.05 mm) and scaled by the particles in the
q-domains, (0.05 / 0.0125)^2 = 16, for both plates (the same tip resolution).

usage: scaling_model.py --seconds-per-particle-step T --dsif-seconds-per-step D
                        --dsif-particles M [--steps-per-output S]
                        [--reach R] [--latency L] [--bandwidth B]
"""
import argparse
import math


def model(n_total, ranks, t_particle, reach, latency, bandwidth, neighbours=8):
    n = n_total / ranks
    s = math.sqrt(n)
    ghosts = (s + 2 * reach) ** 2 - s ** 2 if ranks > 1 else 0.
    compute = n * t_particle
    bytes_per_step = 2 * 16 * ghosts  # received (the same sent)
    messages = 2 * neighbours if ranks > 1 else 0
    halo = messages * latency + bytes_per_step / bandwidth
    reduction = math.ceil(math.log2(ranks)) * latency if ranks > 1 else 0.
    return n, ghosts, bytes_per_step, messages, compute, halo + reduction


def main():
    a = argparse.ArgumentParser()
    a.add_argument("--seconds-per-particle-step", type=float, required=True,
                   help="measured force loop + integration, one core (s)")
    a.add_argument("--reach", type=float, default=4.5, help="bond reach in spacings")
    a.add_argument("--latency", type=float, default=2e-6, help="message latency (s)")
    a.add_argument("--bandwidth", type=float, default=1e10, help="link bandwidth (bytes/s)")
    a.add_argument("--dsif-seconds-per-step", type=float, required=True,
                   help="the DSIF time per step of one process at d = 0.05 mm (s)")
    a.add_argument("--dsif-particles", type=float, required=True,
                   help="the near-tip particles of the DSIF at d = 0.05 mm")
    a.add_argument("--steps-per-output", type=float, default=8.,
                   help="time steps per DSIF output (case 1: 1e-7 s / 1.2e-8 s)")
    args = a.parse_args()
    print(f"t = {args.seconds_per_particle_step:.3g} s per particle-step per core, reach "
          f"{args.reach} d, latency {args.latency * 1e6:.1f} us, bandwidth "
          f"{args.bandwidth / 1e9:.0f} GB/s")
    dsif = 16 * args.dsif_seconds_per_step
    near_bytes = 16 * args.dsif_particles * 48
    print(f"DSIF on one process: {dsif * 1e3:.1f} ms per step at d = 0.0125 mm; "
          f"{near_bytes / 1e6:.1f} MB of near-tip fields per output")

    def dsif_per_step(ranks):
        if ranks == 1:
            return dsif
        moves = 3 * near_bytes / args.bandwidth + 4 * math.log2(ranks) * args.latency
        return dsif / ranks + moves / args.steps_per_output
    print("| plate | ranks | particles per rank | ghosts per rank | halo kB per step "
          "| messages per step | compute (ms) | communication (ms) | efficiency | with the DSIF |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, n_total in [("case 1, d = 0.0125 mm", 11.5e6), ("100 M particles", 1e8)]:
        for ranks in [64, 1024, 16384]:
            n, ghosts, b, m, tc, th = model(n_total, ranks, args.seconds_per_particle_step,
                                            args.reach, args.latency, args.bandwidth)
            print(f"| {name} | {ranks} | {n:,.0f} | {ghosts:,.0f} | {b / 1e3:.1f} | {m} "
                  f"| {tc * 1e3:.3f} | {th * 1e3:.3f} | {tc / (tc + th):.0%} "
                  f"| {tc / (tc + th + dsif_per_step(ranks)):.0%} |")


if __name__ == "__main__":
    main()
