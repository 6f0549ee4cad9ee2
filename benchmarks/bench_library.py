"""Library performance ratios, each against a baseline measured in the same process.

1. Monte Carlo throughput vs numpy generating the same number of standard normals
   (same PCG64 generator, in place, block by block: numpy's fastest rate), for the kernel with
   the pipeline's inputs and for ``stereo_uq.moments`` as a user calls it. Target >= 0.8.
2. Batch UT and batch linearisation vs a per-point filterpy loop
   (MerweScaledSigmaPoints + unscented_transform) on 200k points, in interleaved rounds
   (best of 7 each). Target >= 300. Printed for covariances as the pipeline builds them
   (``pixel_covariance``, stored coordinate-major) and as a C-ordered (N, 4, 4) array.
3. Monte Carlo peak memory (tracemalloc) for 1e8 vs 1e6 samples. Target <= 1.2.
4. The validated batched Cholesky (``stereo_uq.core.cholesky.cholesky``, as the propagators call it on
   chunks of 16384 covariances) vs ``np.linalg.cholesky`` on the same (N, 4, 4) stack (which
   validates nothing and returns point-major); best of 7 interleaved.

Run: python benchmarks/bench_library.py [--tuned] [--quick]
"""

import argparse
import tracemalloc

import numpy as np
from _common import interleaved_best, machine

import stereo_uq
from stereo_uq.core.cholesky import CHUNK, cholesky
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.propagation.propagators import linearised, unscented

RIG = RectifiedStereo(718.856, 0.5372, 607.1928, 185.2157)


def mc_throughput(n_samples, block_size=mc.DEFAULT_BLOCK_SIZE, rounds=7):
    """Rates of the Monte Carlo kernel (``block_statistics`` with the pipeline's inputs: covariances
    from ``pixel_covariance``) and of the public ``stereo_uq.moments`` as a user calls it (mean
    ``(4,)``, a C-ordered ``(4, 4)`` covariance, default arguments), each as a ratio to numpy
    generating the same number of standard normals; interleaved rounds, best of each. The baseline
    fills (4, 65536) buffers, the kernel (4, SUB_BLOCK) ones: numpy's rate is the same for both
    (measured here: 1.00x for 8192 to 131072 samples per call)."""
    mu = RIG.project(np.array([[1.0, 0.5, 30.0]]))
    cov = pixel_covariance(np.array([0.5]))
    mu_user, cov_user = mu[0].copy(), np.diag([0.25] * 4)
    rng = np.random.default_rng(0)
    buf = np.empty((4, block_size))
    blocks = -(-n_samples // block_size)

    def baseline():
        for _ in range(blocks):
            rng.standard_normal(out=buf)

    runs = {"rng": baseline,
            "kernel": lambda: mc.block_statistics(RIG.triangulate, mu, cov, n_samples, 1, block_size),
            "moments": lambda: stereo_uq.moments(RIG.triangulate, mu_user, cov_user, n_samples, 1)}
    best = interleaved_best(runs, rounds)
    return {k: (best["rng"] / best[k], n_samples / best[k]) for k in ("kernel", "moments")}


def ut_vs_filterpy(n_points, loop_points=1000, rounds=7):
    """Per-point times of batch UT / linearised and of the filterpy loop on the same inputs.

    Covariances as the pipeline builds them (``pixel_covariance``: stored coordinate-major) and,
    for comparison, the same values as a C-ordered ``(N, 4, 4)`` array (one transposing copy more).
    """
    from filterpy.kalman import MerweScaledSigmaPoints, unscented_transform

    rng = np.random.default_rng(1)
    P = np.column_stack([rng.uniform(-5, 5, n_points), rng.uniform(-1, 1, n_points), rng.uniform(3, 60, n_points)])
    mu = RIG.project(P)
    cov = pixel_covariance(np.full(n_points, 0.5))
    cov_c = np.ascontiguousarray(cov)
    pts = MerweScaledSigmaPoints(4, alpha=1.0, beta=2.0, kappa=0.0)

    def loop():
        for i in range(loop_points):
            s = pts.sigma_points(mu[i], cov_c[i])
            unscented_transform(RIG.triangulate(s), pts.Wm, pts.Wc)

    runs = {
        "UT": lambda: unscented(RIG.triangulate, mu, cov),
        "linearised": lambda: linearised(RIG.triangulate, mu, cov, jacobian=RIG.jacobian),
        "UT, C-ordered cov": lambda: unscented(RIG.triangulate, mu, cov_c),
        "linearised, C-ordered cov": lambda: linearised(RIG.triangulate, mu, cov_c, jacobian=RIG.jacobian),
        "loop": loop,
    }
    best = interleaved_best(runs, rounds)
    t_loop = best.pop("loop") / loop_points
    return {k: t / n_points for k, t in best.items()}, t_loop


def cholesky_vs_lapack(n_points, rounds=7):
    """Per-matrix times of :func:`stereo_uq.core.cholesky.cholesky` (chunked, as the propagators call it)
    and of ``np.linalg.cholesky`` on the same C-ordered ``(N, 4, 4)`` stack."""
    rng = np.random.default_rng(2)
    A = rng.normal(size=(n_points, 4, 4))
    S = A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(4)

    def ours():
        for i in range(0, n_points, CHUNK):
            cholesky(S[i:i + CHUNK])

    best = interleaved_best({"ours": ours, "lapack": lambda: np.linalg.cholesky(S)}, rounds)
    return best["ours"] / n_points, best["lapack"] / n_points


def mc_peak_memory(n_samples):
    mu = RIG.project(np.array([[1.0, 0.5, 30.0]]))
    cov = pixel_covariance(np.array([0.5]))
    tracemalloc.start()
    mc.moments(RIG.triangulate, mu, cov, n_samples, 1)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def main(quick=False, tuned=False):
    print(f"machine: {machine()}")
    if tuned:
        from stereo_uq import tune_allocator

        print(f"allocator tuned (stereo_uq.tune_allocator, as in every pipeline job): {tune_allocator()}")
    else:
        print("default glibc allocator (pass --tuned for the setting every pipeline job uses)")
    n = 2**22 if quick else 2**24
    for name, (ratio, rate) in mc_throughput(n, rounds=3 if quick else 7).items():
        what = "block_statistics, pipeline inputs" if name == "kernel" else "stereo_uq.moments as a user calls it"
        print(f"MC throughput ({what}): {rate / 1e6:.1f} M samples/s; ratio vs numpy standard normals = "
              f"{ratio:.2f} (target >= 0.8)")
    t, t_loop = ut_vs_filterpy(20_000 if quick else 200_000, 300 if quick else 1000, 3 if quick else 7)
    print(f"filterpy loop (MerweScaledSigmaPoints + unscented_transform): {1e6 * t_loop:.1f} us/point")
    for name, tb in t.items():
        print(f"batch {name}: {1e9 * tb:.0f} ns/point; speed-up vs filterpy loop = {t_loop / tb:.0f}x (target >= 300)")
    t_ours, t_lapack = cholesky_vs_lapack(20_000 if quick else 200_000, 3 if quick else 7)
    print(f"batched Cholesky (validated, coordinate-major): {1e9 * t_ours:.0f} ns/matrix; np.linalg.cholesky "
          f"(no validation): {1e9 * t_lapack:.0f} ns/matrix; speed-up = {t_lapack / t_ours:.1f}x")
    small, large = mc_peak_memory(10**6), mc_peak_memory(10**7 if quick else 10**8)
    print(f"MC peak memory: {small / 2**20:.2f} MiB at 1e6 samples, {large / 2**20:.2f} MiB at "
          f"{'1e7' if quick else '1e8'}; ratio = {large / small:.3f} (target <= 1.2)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="smaller sizes (about 20 s)")
    ap.add_argument("--tuned", action="store_true", help="call stereo_uq.tune_allocator() first, as pipeline jobs do")
    a = ap.parse_args()
    main(a.quick, a.tuned)
