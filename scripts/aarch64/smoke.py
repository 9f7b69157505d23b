"""Cross-architecture smoke test: the same cases on the x86_64 build and on the aarch64 wheel.

``python smoke.py run OUT.json`` runs every case and writes its results; ``python smoke.py compare
A.json B.json`` compares two such files and exits non-zero on any difference beyond a case's
declared tolerance. Runs on Python 3.8+ and NumPy 1.21+ (the qemu rig has Python 3.9 and the NumPy
JetPack 5's Python 3.8 gets from pip), so it uses nothing newer.

Inputs are made bit-reproducibly in pure Python (SplitMix64 bits turned into floats by exact
arithmetic), never with NumPy's random generators or libm, so both architectures feed the
extension exactly the same numbers. Each result is stored as ``float.hex`` values and a SHA-256 of
its little-endian float64 bytes.

Adding a case: write a function taking a :class:`Context` and returning a dict of name -> array
(or float/int), and decorate it with ``@case(tolerance)``. ``tolerance`` is ``None`` where the
computation is pure IEEE arithmetic (+ - * / sqrt, no fused multiply-add: Rust never contracts) and
must match bit for bit; it is a max ulp count where the result goes through libm's
transcendental functions (sin, cos, ...), which glibc computes with different code on x86_64
(FMA variants picked at run time) and aarch64, so the last bit may differ. Cases that need data
(the Pandar40P capture, later) find it under ``ctx.shared`` and return ``SKIP`` when it is absent.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import platform
import sys
from pathlib import Path
from typing import Callable

import numpy as np

import octopath as op

SKIP = "skip"
CASES: list[tuple] = []


class Context:
    """What a case may use: the deterministic input generator and the shared data folder."""

    def __init__(self, shared: Path) -> None:
        self.shared = shared

    @staticmethod
    def uniform(seed: int, n: int, lo: float, hi: float) -> np.ndarray:
        """``n`` floats in ``[lo, hi)`` from SplitMix64; identical on every platform."""
        mask = (1 << 64) - 1
        state = seed & mask
        out = []
        for _ in range(n):
            state = (state + 0x9E3779B97F4A7C15) & mask
            z = state
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
            z ^= z >> 31
            out.append(lo + (hi - lo) * ((z >> 11) * 2.0**-53))
        return np.array(out, dtype=np.float64)


def case(tolerance_ulp: int | None = None) -> Callable:
    """Registers a case; ``tolerance_ulp=None`` demands bit-identical results."""

    def register(fn: Callable) -> Callable:
        CASES.append((fn.__name__, tolerance_ulp, fn))
        return fn

    return register


# --- kinematics: pure arithmetic, bit-exact ----------------------------------------------------


@case()
def scout2_parameters(ctx: Context) -> dict[str, object]:
    r = op.SkidSteer.scout2()
    names = ["wheel_radius", "track", "y_icr0", "chi", "v_max", "omega_max", "wheel_omega_max"]
    return {n: getattr(r, n) for n in names}


@case()
def body_velocity(ctx: Context) -> dict[str, object]:
    wl, wr = ctx.uniform(1, 257, -9.0, 9.0), ctx.uniform(2, 257, -9.0, 9.0)
    general = op.SkidSteer(0.15, 0.6, x_icr=0.07, y_icr_l=0.41, y_icr_r=-0.33)
    return {
        "scout2": op.SkidSteer.scout2().body_velocity(wl, wr),
        "general": general.body_velocity(wl, wr),
    }


@case()
def wheel_speeds_broadcast(ctx: Context) -> dict[str, object]:
    v = ctx.uniform(3, 60, -1.5, 1.5).reshape(4, 15)
    w = ctx.uniform(4, 15, -0.8, 0.8)
    return {"wheels": op.SkidSteer.scout2().wheel_speeds(v, w)}


@case()
def saturate(ctx: Context) -> dict[str, object]:
    r = op.SkidSteer(
        0.165, 0.583, chi=1.5, v_min=-1, v_max=1.5, omega_max=0.8, accel_max=1.0, alpha_max=2.0
    )
    v, w = ctx.uniform(5, 300, -4.0, 4.0), ctx.uniform(6, 300, -3.0, 3.0)
    controls = np.stack([v, w], axis=1)
    return {"saturate": r.saturate(v, w), "sequence": r.saturate_sequence(controls, 0.1)}


@case()
def fit_icr(ctx: Context) -> dict[str, object]:
    truth = op.SkidSteer(0.165, 0.583, chi=1.7)
    n = 2000
    v, w = ctx.uniform(7, n, 0.2, 1.4), ctx.uniform(8, n, -0.7, 0.7)
    wheels = truth.wheel_speeds(v, w) + ctx.uniform(9, 2 * n, -0.05, 0.05).reshape(n, 2)
    gyro = w + ctx.uniform(10, n, -0.02, 0.02)
    fit = op.SkidSteer(0.165, 0.583).fit_icr(wheels[:, 0], wheels[:, 1], gyro)
    with_radius = op.SkidSteer(0.165, 0.583).fit_icr(wheels[:, 0], wheels[:, 1], gyro, v)
    out: dict[str, object] = {}
    for tag, f in (("yaw", fit), ("radius", with_radius)):
        for name in ("y_icr0", "chi", "wheel_radius", "rms_yaw_rate", "samples"):
            out[tag + "." + name] = getattr(f, name)
    return out


# --- kinematics through sin/cos (libm): last-ulp differences allowed -------------------------


@case(tolerance_ulp=64)
def rollout(ctx: Context) -> dict[str, object]:
    r = op.SkidSteer.scout2()
    n = 400
    controls = np.stack([ctx.uniform(11, n, -0.5, 1.5), ctx.uniform(12, n, -0.8, 0.8)], axis=1)
    return {
        "free": r.rollout([0.5, -1.0, 0.25], controls, 0.05),
        "saturated": r.rollout([0.0, 0.0, 0.0], controls * 3.0, 0.05, saturate=True),
    }


@case(tolerance_ulp=64)
def odometry_ekf(ctx: Context) -> dict[str, object]:
    robot = op.SkidSteer.scout2()
    n = 1000
    controls = np.stack([ctx.uniform(13, n, 0.3, 1.2), ctx.uniform(14, n, -0.4, 0.4)], axis=1)
    wheels = robot.wheel_speeds(controls[:, 0], controls[:, 1])
    wheels = wheels * (1.0 + ctx.uniform(15, 2 * n, -0.05, 0.05).reshape(n, 2))
    gyro = controls[:, 1] + ctx.uniform(16, n, -0.01, 0.01)
    ekf = op.OdometryEKF(robot, sigma_wheel=0.35, sigma_gyro=0.01)
    states = ekf.run(wheels, gyro, 0.02)
    return {"states": states, "covariance": ekf.covariance}


# --- the octree from the real Pandar40P capture: integer keys and f32 log-odds arithmetic ---


@case()
def octree_real_capture(ctx: Context) -> object:
    from octopath.data import read_pcd

    pcd = ctx.shared / "data" / "lidar" / "pandar40p" / "1673400149711850138.pcd"
    if not pcd.is_file():
        return SKIP
    points = read_pcd(pcd).xyz()
    tree = op.Octree(0.1, threads=2)
    tree.insert_point_cloud(points, (0.0, 0.0, 0.0))
    probe = np.stack([ctx.uniform(21 + i, 20000, -15.0, 15.0) for i in range(3)], axis=1)
    probe = np.ascontiguousarray(probe, dtype=np.float32)
    window = tree.dense_window((2.0, 0.0), 0.0, (64, 64), 0.25, (-0.5, 1.5))
    grid, origin = tree.projection_2d(-0.5, 1.5)
    return {
        "nodes": tree.num_nodes(),
        "leaves": tree.num_leaves(),
        "classes": tree.classify(probe),
        "log_odds": np.nan_to_num(tree.log_odds(probe), nan=-99.0),
        "window": window,
        "projection": grid,
        "projection_origin": np.array(origin),
    }


@case(tolerance_ulp=4)
def range_image_chunks(ctx: Context) -> dict[str, object]:
    """A recording's range-image chunk (zstd, the C library built for the target) written
    and read back; the bytes must match the host's exactly, the points to libm's last bits
    (the beam directions come from sin/cos)."""
    elevation = [15.0 - 0.75 * i for i in range(40)]
    offsets = [(-1.042, 3.125, 1.042)[i % 3] for i in range(40)]
    codec = op.RangeCodec(elevation, offsets, azimuth_step=2.0)
    units = np.floor(ctx.uniform(31, 40 * 180, 0.0, 20000.0)).astype(np.uint16)
    units[units < 3000] = 0  # no returns
    points, ring = codec.decode(units.reshape(40, 180))
    data, columns, kind, raw_bytes, crc = codec.encode_chunk(points, ring)
    back, back_ring, _ = codec.decode_chunk(
        np.frombuffer(data, np.uint8), codec=kind, raw_bytes=raw_bytes, crc32=crc,
        columns=columns, count=len(points), has_intensity=False,
    )  # fmt: skip
    return {
        "stored": np.frombuffer(data, np.uint8).astype(np.int64),
        "crc32": crc,
        "points": back.astype(np.float64),
        "same_points": int(np.array_equal(back.view(np.uint32), points.view(np.uint32))),
        "ring": back_ring.astype(np.int64),
    }


# --- hybrid A* and Reeds-Shepp: trigonometry in the search, so libm's last bit may differ ---


@case(tolerance_ulp=64)
def hybrid_astar_real_capture(ctx: Context) -> object:
    from octopath.data import read_pcd

    pcd = ctx.shared / "data" / "lidar" / "pandar40p" / "1673400149711850138.pcd"
    if not pcd.is_file():
        return SKIP
    tree = op.Octree(0.1, threads=2)
    tree.insert_point_cloud(read_pcd(pcd).xyz(), (0.0, 0.0, 0.0))
    grid, origin = tree.projection_2d(-0.9, 0.5)  # the sensor's height band of obstacles
    planner = op.HybridAStar(op.SkidSteer.scout2(), footprint=(0.6, 0.5), safety_margin=0.0,
                             unknown_is_occupied=False)  # fmt: skip
    result = planner.plan(grid, origin, 0.1, (2.0, -1.0, 0.0), (-14.0, 6.0, 0.0))
    return {
        "found": int(result.found),
        "poses": result.poses if result else np.zeros((0, 3)),
        "length": result.length,
    }


@case(tolerance_ulp=64)
def hybrid_astar(ctx: Context) -> dict[str, object]:
    grid = np.zeros((160, 160), dtype=np.float32)  # 80 x 80 m at 0.5 m
    xs, ys = ctx.uniform(31, 40, 10, 150), ctx.uniform(32, 40, 10, 150)
    for x, y in zip(xs.astype(int), ys.astype(int)):
        grid[y : y + 4, x : x + 4] = 1.0
    planner = op.HybridAStar(op.SkidSteer.scout2(), footprint=(0.93, 0.7))
    result = planner.plan(grid, (0.0, 0.0), 0.5, (2.0, 2.0, 0.0), (76.0, 70.0, 1.5))
    rs = op.ReedsShepp(2.0)
    q0 = np.stack([ctx.uniform(33, 50, -5, 5), ctx.uniform(34, 50, -5, 5),
                   ctx.uniform(35, 50, -3, 3)], axis=1)  # fmt: skip
    return {
        "found": int(result.found),
        "poses": result.poses if result else np.zeros((0, 3)),
        "length": result.length,
        "reeds_shepp": rs.distances(q0, np.zeros(3)),
    }


# --- the experiment config: loaded and checked as on the robot (no torch there) ----------------


@case()
def experiment_config(ctx: Context) -> dict[str, object]:
    """The shipped demo config loads on the target's Python and NumPy (without torch its
    ``rrt`` section is checked for its keys only), comes back from its plain form, plans the same
    drives with the same simulator seeds, and a typo is refused with its key path."""
    from octopath.evaluate.config import config_from_dict, load_config
    from octopath.evaluate.drives import episode_seed, plan_drives

    cfg = load_config("demo")
    drives = plan_drives(cfg)
    seeds = ",".join(str(episode_seed(cfg, d)) for d in drives).encode()
    typo = cfg.to_dict()
    typo["hybrid_astar"] = {"step_lenght": 0.5}
    try:
        config_from_dict(typo)
        refused = 0
    except ValueError as e:
        refused = int(str(e).startswith("config.hybrid_astar.step_lenght: unknown key"))
    grid = cfg.dataset.grid
    return {
        "drives": len(drives),
        "seeds_sha256_head": int(hashlib.sha256(seeds).hexdigest()[:12], 16),
        "round_trip": int(config_from_dict(cfg.to_dict()) == cfg),
        "typo_refused": refused,
        "model_sizes": np.array(
            [
                cfg.octopath.model.rows,
                cfg.octopath.model.cols,
                cfg.octopath.model.tau_in,
                cfg.octopath.model.tau_out,
            ]
        ),
        "dataset": np.array([cfg.dataset.resolution, cfg.dataset.max_range, grid.cell]),
    }


def encode(value: object) -> dict[str, object]:
    """A result as hex floats (exact), with its shape, dtype and a hash of its bytes."""
    if isinstance(value, (bool, int, np.integer)) and not isinstance(value, np.floating):
        return {"dtype": "int", "shape": [], "values": [int(value)], "sha256": str(int(value))}
    arr = np.ascontiguousarray(np.asarray(value, dtype=np.float64))
    raw = arr.astype("<f8").tobytes()
    return {
        "dtype": "float64",
        "shape": list(arr.shape),
        "values": [float(x).hex() for x in arr.ravel()],
        "sha256": hashlib.sha256(raw).hexdigest(),
    }


def run(out: Path, shared: Path) -> int:
    ctx = Context(shared)
    results: dict[str, object] = {}
    for name, tol, fn in CASES:
        got = fn(ctx)
        if got == SKIP:
            results[name] = SKIP
            print(f"smoke: {name}: skipped")
            continue
        results[name] = {
            "tolerance_ulp": tol,
            "outputs": {k: encode(v) for k, v in got.items()},
        }
        print(f"smoke: {name}: {len(got)} outputs")
    doc = {
        "machine": platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "octopath": op.__version__,
        "cases": results,
    }
    out.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    print(f"smoke: {len(CASES)} cases on {doc['machine']} -> {out}")
    return 0


def ulps(a: float, b: float) -> float:
    """Distance in units in the last place of the larger magnitude (0 when equal)."""
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    spacing = np.spacing(max(abs(a), abs(b)))
    return abs(a - b) / float(spacing)


def compare(path_a: Path, path_b: Path) -> int:
    a, b = (json.loads(p.read_text()) for p in (path_a, path_b))
    print(
        f"compare: {a['machine']} (Python {a['python']}, NumPy {a['numpy']}) vs "
        f"{b['machine']} (Python {b['python']}, NumPy {b['numpy']})"
    )
    failures = compared = 0
    for name in sorted(set(a["cases"]) | set(b["cases"])):
        ca, cb = a["cases"].get(name), b["cases"].get(name)
        if ca is None or cb is None or SKIP in (ca, cb):
            status = "missing on one side" if ca is None or cb is None else "skipped"
            failures += ca != cb
            print(f"compare: {name}: {status}")
            continue
        tol = ca["tolerance_ulp"]
        for key in sorted(set(ca["outputs"]) | set(cb["outputs"])):
            oa, ob = ca["outputs"].get(key), cb["outputs"].get(key)
            label = f"{name}.{key}"
            compared += 1
            if oa is None or ob is None or oa["shape"] != ob["shape"]:
                print(f"compare: {label}: FAIL, missing or shapes differ")
                failures += 1
                continue
            if oa["sha256"] == ob["sha256"]:
                print(f"compare: {label}: bit-identical ({len(oa['values'])} values)")
                continue
            if oa["dtype"] == "int":
                print(f"compare: {label}: FAIL, {oa['values']} != {ob['values']}")
                failures += 1
                continue
            va = [float.fromhex(x) for x in oa["values"]]
            vb = [float.fromhex(x) for x in ob["values"]]
            dist = [ulps(x, y) for x, y in zip(va, vb)]
            worst = max(range(len(dist)), key=dist.__getitem__)
            ndiff = sum(d > 0 for d in dist)
            detail = (
                f"{ndiff}/{len(dist)} values differ, worst {dist[worst]:.0f} ulp at "
                f"{worst}: {va[worst]!r} vs {vb[worst]!r} (abs {abs(va[worst] - vb[worst]):.3g})"
            )
            if tol is not None and dist[worst] <= tol:
                print(f"compare: {label}: within {tol} ulp (libm), {detail}")
            else:
                print(f"compare: {label}: FAIL (tolerance {tol} ulp), {detail}")
                failures += 1
    if compared == 0:
        print("compare: FAIL, no outputs to compare")
        return 1
    verdict = f"FAILED, {failures} differences" if failures else "OK"
    print(f"compare: {verdict} ({compared} outputs)")
    return 1 if failures else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="run every case, write the results as JSON")
    p_run.add_argument("out", type=Path)
    p_run.add_argument(
        "--shared",
        type=Path,
        default=Path(__file__).resolve().parents[2] / ".." / "shared",
        help="the shared data folder (default: ../shared relative to the repository)",
    )
    p_cmp = sub.add_parser("compare", help="compare two result files")
    p_cmp.add_argument("a", type=Path)
    p_cmp.add_argument("b", type=Path)
    args = parser.parse_args(argv)
    if args.command == "run":
        return run(args.out, args.shared)
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
