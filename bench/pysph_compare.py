#!/usr/bin/python3
"""kelvin's fixed-kernel SPH step against PySPH on the same case (optional).

Needs Debian's python3-pysph (run with /usr/bin/python3, which has Debian's packages); it is
not part of the build, the tests or CI. `make bench-pysph` runs it.

The case is bench/bench_sph.cpp's: a doubly periodic box L = 2 pi, an n x n lattice (spacing
a = L/n) jittered by up to +-0.35 a, masses H a^2 (1 + 20% variation), smoothing length
hs = 1.3 a, the Wendland C2 kernel with support 2 hs (PySPH: WendlandQuintic, the same
function (1 - q/2)^4 (2q + 1) * 7 / (4 pi hs^2), q = r / hs), about 21 neighbours.
One "step" is what BM_SphStep<WendlandC2> times: the depth summation h_k = sum_j m_j W_kj
(paper eq. 3.2) and the force -c0 sum_j m_j grad W_kj (eq. 3.6) at every particle, with the
neighbour search rebuilt. PySPH does the same with two Equation groups in an SPHEvaluator,
LinkedListNNPS and a periodic DomainManager, on one thread (OMP_NUM_THREADS=1, serial Cython).

The jitter comes from numpy's generator here, not from kelvin's: the two cases are statistically
the same, not particle for particle; the script checks that both have about 21 neighbours and
that PySPH's depth at the particles averages to about H.

Usage: bench/pysph_compare.py --kelvin-bench build/bench/bench_sph --out reports/bench/pysph.md
       [--n 128] [--repeats 20]
"""
import argparse
import datetime
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time


def fail(msg):
    print("pysph_compare: " + msg, file=sys.stderr)
    sys.exit(2)


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kelvin-bench", required=True, help="kelvin's bench_sph executable")
    ap.add_argument("--out", required=True, help="Markdown report to write (atomically)")
    ap.add_argument("--n", type=int, default=128, help="particles per side (16..512, default 128)")
    ap.add_argument("--repeats", type=int, default=20, help="timed PySPH steps (1..1000, default 20)")
    a = ap.parse_args()
    if not 16 <= a.n <= 512:
        fail("--n is %d; allowed: 16..512 particles per side" % a.n)
    if not 1 <= a.repeats <= 1000:
        fail("--repeats is %d; allowed: 1..1000" % a.repeats)
    if a.n not in (64, 128, 256):
        fail("--n is %d; kelvin's bench_sph measures 64, 128 and 256 only" % a.n)
    if not os.access(a.kelvin_bench, os.X_OK):
        fail("--kelvin-bench %s is not an executable (build it with make build)" % a.kelvin_bench)
    return a


def kelvin_ns_per_particle(exe, n):
    """Median over 5 repetitions of BM_SphStep<WendlandC2>/n, ns per particle, and neighbours."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [exe, "--benchmark_filter=BM_SphStep<WendlandC2>/%d$" % n, "--benchmark_repetitions=5",
           "--benchmark_report_aggregates_only=true", "--benchmark_format=json"]
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    for b in json.loads(out)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            return b["ns_per_particle"], b.get("neighbours", float("nan")), " ".join(cmd)
    fail("no median of BM_SphStep<WendlandC2>/%d in bench_sph's output" % n)


def pysph_ns_per_particle(n, repeats):
    os.environ["OMP_NUM_THREADS"] = "1"
    try:
        import numpy as np
        import pysph
        from pysph.base.kernels import WendlandQuintic
        from pysph.base.nnps import DomainManager
        from pysph.base.utils import get_particle_array
        from pysph.sph.equation import Equation, Group
        from pysph.tools.sph_evaluator import SPHEvaluator
    except ImportError as e:
        fail("PySPH is not importable (%s): apt-get install python3-pysph, run with /usr/bin/python3" % e)

    class Depth(Equation):
        """h_k = sum_j m_j W_kj (eq. 3.2)."""

        def initialize(self, d_idx, d_rho):
            d_rho[d_idx] = 0.0

        def loop(self, d_idx, d_rho, s_idx, s_m, WIJ):
            d_rho[d_idx] += s_m[s_idx] * WIJ

    class Force(Equation):
        """-c0 grad hbar_k = -c0 sum_j m_j grad W_kj (eq. 3.6)."""

        def __init__(self, dest, sources, c0):
            self.c0 = c0
            super().__init__(dest, sources)

        def initialize(self, d_idx, d_au, d_av):
            d_au[d_idx] = 0.0
            d_av[d_idx] = 0.0

        def loop(self, d_idx, d_au, d_av, s_idx, s_m, DWIJ):
            d_au[d_idx] += -self.c0 * s_m[s_idx] * DWIJ[0]
            d_av[d_idx] += -self.c0 * s_m[s_idx] * DWIJ[1]

    L, H, c0 = 2 * math.pi, 1.0, 1.0
    a = L / n
    rng = np.random.default_rng(12345)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x = ((i + 0.5) * a + rng.uniform(-0.35, 0.35, i.shape) * a).ravel() % L
    y = ((j + 0.5) * a + rng.uniform(-0.35, 0.35, j.shape) * a).ravel() % L
    m = H * a * a * (1 + 0.2 * rng.uniform(-1, 1, x.size))
    pa = get_particle_array(name="fluid", x=x, y=y, m=m, h=np.full(x.size, 1.3 * a), rho=np.zeros(x.size))
    for prop in ("au", "av"):
        if prop not in pa.properties:
            pa.add_property(prop)
    dm = DomainManager(xmin=0, xmax=L, ymin=0, ymax=L, periodic_in_x=True, periodic_in_y=True)
    eqs = [Group(equations=[Depth(dest="fluid", sources=["fluid"])]),
           Group(equations=[Force(dest="fluid", sources=["fluid"], c0=c0)])]
    t0 = time.perf_counter()
    ev = SPHEvaluator(arrays=[pa], equations=eqs, dim=2, kernel=WendlandQuintic(dim=2), domain_manager=dm)
    compile_s = time.perf_counter() - t0
    ev.update()
    ev.evaluate()  # warm-up
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        ev.update()   # neighbour search rebuilt, as kelvin's update() rebuilds its cell list
        ev.evaluate()
        times.append(time.perf_counter() - t)
    times.sort()
    med = times[len(times) // 2] if len(times) % 2 else 0.5 * (times[len(times) // 2 - 1] + times[len(times) // 2])
    # Neighbours within the support, as bench_sph counts them (other particles with r < 2 hs), by
    # minimum image over the real particles, for a sample of them.
    total = 0
    sample = range(0, x.size, max(1, x.size // 1000))
    for k in sample:
        dx = (x - x[k] + L / 2) % L - L / 2
        dy = (y - y[k] + L / 2) % L - L / 2
        total += int(np.count_nonzero(dx * dx + dy * dy < (2 * 1.3 * a) ** 2)) - 1
    nb = total / len(sample)
    mean_depth = float(np.mean(pa.rho[: x.size]))
    return {"ns": med * 1e9 / x.size, "min_ns": times[0] * 1e9 / x.size, "max_ns": times[-1] * 1e9 / x.size,
            "neighbours": nb, "mean_depth": mean_depth, "compile_s": compile_s, "version": pysph.__version__}


def commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], check=True, capture_output=True,
                              text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main():
    a = parse_args()
    load = os.getloadavg()
    k_ns, k_nb, k_cmd = kelvin_ns_per_particle(a.kelvin_bench, a.n)
    p = pysph_ns_per_particle(a.n, a.repeats)
    if not (15 <= p["neighbours"] <= 27):
        fail("PySPH's case has %.1f neighbours per particle, not about 21: not the same case" % p["neighbours"])
    # Summation depth sampled at the particles is biased upwards (each includes its own m W(0)):
    # about 5% here. A wrong kernel normalisation or support would be off by a factor.
    if abs(p["mean_depth"] - 1.0) > 0.1:
        fail("PySPH's mean depth is %.4f, not about H = 1: the kernel or masses differ" % p["mean_depth"])
    ratio = p["ns"] / k_ns
    lines = [
        "# kelvin against PySPH: fixed-kernel SPH step",
        "",
        "Generated by `make bench-pysph` (`bench/pysph_compare.py --kelvin-bench %s --out %s --n %d --repeats %d`) "
        "on %s, commit %s." % (a.kelvin_bench, a.out, a.n, a.repeats,
                               datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), commit()),
        "",
        "Machine: %s, %d CPUs, Python %s, PySPH %s; load average at the start: %.2f %.2f %.2f. One thread each "
        "(OMP_NUM_THREADS=1)." % (platform.machine(), os.cpu_count() or 0, platform.python_version(), p["version"],
                                   *load),
        "",
        "Case (bench/bench_sph.cpp): N = %d^2 particles, periodic box L = 2 pi, jittered lattice, hs = 1.3 a, "
        "Wendland C2 (support 2 hs). A step: depth summation and force at every particle, neighbour search "
        "rebuilt." % a.n,
        "",
        "| code | ns per particle and step (median) | spread | neighbours |",
        "|---|---:|---|---:|",
        "| kelvin (`BM_SphStep<WendlandC2>/%d`, 5 repetitions) | %.1f | see reports/bench/README.md | %.1f |"
        % (a.n, k_ns, k_nb),
        "| PySPH (SPHEvaluator, LinkedListNNPS, %d steps) | %.1f | %.1f - %.1f | %.1f |"
        % (a.repeats, p["ns"], p["min_ns"], p["max_ns"], p["neighbours"]),
        "",
        "**PySPH / kelvin = %.1f** (PySPH's mean depth at the particles %.4f against H = 1, the summation's self term included; its one-off Cython compilation took "
        "%.0f s and is not timed)." % (ratio, p["mean_depth"], p["compile_s"]),
        "",
        "kelvin command: `%s`" % k_cmd,
        "",
    ]
    out_dir = os.path.dirname(os.path.abspath(a.out))
    os.makedirs(out_dir, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".pysph.", suffix=".tmp", dir=out_dir)
    with os.fdopen(fd, "w") as f:
        f.write("\n".join(lines))
    os.replace(tmp, a.out)
    print("kelvin %.1f ns, PySPH %.1f ns per particle and step: PySPH / kelvin = %.1f (%s)" % (k_ns, p["ns"], ratio,
                                                                                           a.out))


if __name__ == "__main__":
    main()
