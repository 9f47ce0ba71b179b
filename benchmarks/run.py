"""Whole-run benchmarks, measured side by side in one run (these machines are noisy, so
the ratios are the figures to quote, not the absolute times).

Usage: python benchmarks/run.py [--quick] [--baseline PYTHON]

Prints, each measured in this run:
1. the Rust (plain) kernel against the pure-Python reference on a small system;
2. the fast kernel against the plain kernel, alternating the two: a deposit of 1500
   disks, one tap at Γ = 0.447, 1.0 and 1.414 (from packings tapped 40 times at that
   Γ), and 10 discharges at D = 2.5 of 5 steady-state packings at Γ = 1.0 and of 5
   at Γ = 0.447 (after 300 taps);
3. replicas on 1 against 2 threads;
4. the cost of the paper's protocol (Table 1: 8 Γ, 6001 taps each, 500 discharges at
   each of 4 openings) extrapolated from the fast kernel's measured times;
5. the peak memory of the process after holding a paper-sized ensemble (500 packings).

``--baseline PYTHON`` names another interpreter (say a virtualenv's ``bin/python``) in
which another granjam is installed, for instance a build of an older commit. Every
measurement then runs in both versions, each in a process of its own, alternated
repetition by repetition on the same inputs (made once, by this granjam), and the
figures print side by side with the ratio baseline / current (above 1: the current
version is faster) and whether the two versions computed the same results. A baseline
from before ``granjam.Model`` (rule options as keywords) is called the old way.
``--n`` and ``--width`` shrink the scene for a quick check of the script itself.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

WIDTH = 24.78
PAPER_GAMMAS = (0.173, 0.224, 0.274, 0.316, 0.447, 0.548, 1.0, 1.414)
TAP_GAMMAS = (0.447, 1.0, 1.414)
STEADY_0447 = 300  # taps before the Γ = 0.447 packings that are discharged
KERNELS = ("plain", "fast")
REPLY = "@@ "  # a worker's replies start with this; anything else it prints is not one


# ------------------------------------------------------------------ one granjam, either API


class Api:
    """The calls the benchmarks make, in the installed granjam's own API: one
    ``granjam.Model`` per call, or (before the model existed) rule keywords."""

    def __init__(self) -> None:
        import granjam
        import granjam.reference

        self.g = granjam
        self.new = hasattr(granjam, "Model")

    def info(self) -> dict:
        path = os.path.dirname(os.path.abspath(self.g.__file__))
        try:
            from importlib.metadata import version

            ver = version("granjam")
        except Exception:
            ver = getattr(self.g, "__version__", "?")
        try:
            commit = subprocess.run(
                ["git", "-C", path, "describe", "--always", "--dirty"],
                capture_output=True,
                text=True,
                timeout=10,
                check=False,
            ).stdout.strip()
        except Exception:
            commit = ""
        return dict(
            path=path,
            version=ver,
            commit=commit,
            api="Model" if self.new else "keywords",
            python=platform.python_version(),
            executable=sys.executable,
        )

    def model_from_args(self, kernel: str | None = None, delta: float | None = None):
        changes = {k: v for k, v in (("kernel", kernel), ("delta", delta)) if v is not None}
        return self.g.Model(**changes)

    @staticmethod
    def _keywords(kernel: str | None = None, delta: float | None = None) -> dict:
        return {k: v for k, v in (("kernel", kernel), ("delta", delta)) if v is not None}

    def packing(self, positions, supports, width):
        return self.g.Packing(positions, supports, width)

    def reference_deposit(self, positions, width, delta, seed):
        if self.new:
            model = self.g.reference.DEFAULT_MODEL.replace(delta=delta)
            return self.g.reference.deposit(positions, width, model, seed=seed)
        return self.g.reference.deposit(positions, width, delta=delta, seed=seed)

    def deposit(self, positions, width, seed, kernel=None, delta=None):
        if self.new:
            return self.g.deposit(positions, width, self.model_from_args(kernel, delta), seed=seed)
        return self.g.deposit(positions, width, seed=seed, **self._keywords(kernel, delta))

    def tap(self, packing, gamma, seed, kernel=None):
        if self.new:
            return self.g.tap(packing, gamma, model=self.model_from_args(kernel), seed=seed)
        return self.g.tap(packing, gamma, seed=seed, **self._keywords(kernel))

    def discharges(self, packings, apertures, seed, threads, kernel=None):
        if self.new:
            return self.g.discharges(
                packings, apertures, model=self.model_from_args(kernel), seed=seed, threads=threads
            )
        return self.g.discharges(packings, apertures, seed=seed, threads=threads, **self._keywords(kernel))

    def steady_state(self, gamma, threads, kernel=None, **protocol):
        if self.new:
            return self.g.steady_state(gamma, model=self.model_from_args(kernel), threads=threads, **protocol)
        return self.g.steady_state(gamma, threads=threads, **self._keywords(kernel), **protocol)


def digest(*items) -> str:
    """A short hash of packings (positions and supports) and arrays."""
    h = hashlib.sha256()
    for item in items:
        if hasattr(item, "positions"):
            h.update(np.ascontiguousarray(item.positions, dtype=np.float64).tobytes())
            h.update(np.ascontiguousarray(item.supports, dtype=np.int64).tobytes())
        else:
            h.update(np.ascontiguousarray(item).tobytes())
    return h.hexdigest()[:12]


def discharge_digest(table) -> str:
    return digest(*(table[c].to_numpy().astype(np.int64) for c in ("s", "jammed", "moves")))


# ------------------------------------------------------------------ the measurements


class Runner:
    """Runs the benchmark cases with one granjam on the shared inputs."""

    def __init__(self, inputs: dict) -> None:
        self.api = Api()
        self.inputs = inputs
        self.width = float(inputs["width"])
        self._packings: dict = {}

    def packing(self, name: str):
        if name not in self._packings:
            self._packings[name] = self.api.packing(
                self.inputs[f"{name}/positions"], self.inputs[f"{name}/supports"], self.width
            )
        return self._packings[name]

    def run(self, case: str, **kw) -> dict:
        try:
            return getattr(self, "case_" + case)(**kw)
        except Exception as exc:  # reported beside the other side's figure
            return {"error": f"{type(exc).__name__}: {exc}"}

    @staticmethod
    def _timed(fn):
        t = time.perf_counter()
        out = fn()
        return time.perf_counter() - t, out

    def case_info(self) -> dict:
        return self.api.info()

    def case_reference(self, delta: float) -> dict:
        pos = self.inputs["small"]
        t, p = self._timed(lambda: self.api.reference_deposit(pos, 8.0, delta, 1))
        return {"seconds": t, "digest": digest(p)}

    def case_rust_small(self, delta: float) -> dict:
        pos = self.inputs["small"]
        t, p = self._timed(lambda: self.api.deposit(pos, 8.0, 1, kernel="plain", delta=delta))
        return {"seconds": t, "digest": digest(p)}

    def case_deposit(self, kernel: str) -> dict:
        pos = self.inputs["start"]
        t, p = self._timed(lambda: self.api.deposit(pos, self.width, 3, kernel=kernel))
        return {"seconds": t, "digest": digest(p)}

    def case_tap(self, gamma: float, taps: int, kernel: str | None = None, seeds: int = 1, seed: int = 9) -> dict:
        p = self.packing(f"gamma_{gamma}_{taps}")

        def go():
            return [self.api.tap(p, gamma, seed + s, kernel=kernel) for s in range(seeds)]

        t, out = self._timed(go)
        return {"seconds": t / seeds, "digest": digest(*out)}

    def case_discharges(self, names: list, kernel: str) -> dict:
        packings = [self.packing(n) for n in names]
        t, table = self._timed(lambda: self.api.discharges(packings, [2.5], 4, 1, kernel=kernel))
        return {"seconds": t, "digest": discharge_digest(table)}

    def case_steady(self, gamma: float, threads: int, **protocol) -> dict:
        t, ens = self._timed(lambda: self.api.steady_state(gamma, threads, **protocol))
        return {"seconds": t, "digest": digest(*ens.packings), "packings": len(ens.packings)}

    def case_memory(self) -> dict:
        return {"peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


# ------------------------------------------------------------------ where each version runs


class Local:
    """The current granjam, in this process."""

    def __init__(self, name: str, inputs: dict) -> None:
        self.name = name
        self.runner = Runner(inputs)

    def run(self, case: str, **kw) -> dict:
        return self.runner.run(case, **kw)

    def close(self) -> None:
        pass


class Worker:
    """A granjam in another process (``python benchmarks/run.py --worker INPUTS``),
    answering one JSON line per request."""

    def __init__(self, name: str, python: str, inputs_path: str) -> None:
        self.name = name
        self.proc = subprocess.Popen(
            [python, os.path.abspath(__file__), "--worker", inputs_path],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            bufsize=1,
        )

    def run(self, case: str, **kw) -> dict:
        self.proc.stdin.write(json.dumps({"case": case, "kw": kw}) + "\n")
        self.proc.stdin.flush()
        while True:
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError(
                    f"the {self.name} worker ({self.proc.args[0]}) stopped (exit code {self.proc.wait()})"
                )
            if line.startswith(REPLY):
                return json.loads(line[len(REPLY) :])
            sys.stderr.write(f"[{self.name}] {line}")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=60)


def worker(inputs_path: str) -> None:
    with np.load(inputs_path) as data:
        inputs = {k: data[k] for k in data.files}
    try:
        runner = Runner(inputs)
        failed = None
    except Exception as exc:  # no granjam here: every request is answered with why
        failed = {"error": f"{type(exc).__name__}: {exc}"}
    out = sys.stdout
    for line in sys.stdin:
        request = json.loads(line)
        reply = failed or runner.run(request["case"], **request["kw"])
        out.write(REPLY + json.dumps(reply) + "\n")
        out.flush()


# ------------------------------------------------------------------ measuring and printing


def measure(sides, case: str, variants: list, repeat: int, **kw) -> dict:
    """Run ``case`` with each of ``variants`` (extra keywords) on every side, ``repeat``
    times, alternating variants and sides; per side and variant: the median seconds,
    the digest of the results (None if they changed between repetitions) and any error."""
    runs: dict = {(s.name, i): [] for s in sides for i in range(len(variants))}
    for _ in range(repeat):
        for i, v in enumerate(variants):
            for s in sides:
                runs[(s.name, i)].append(s.run(case, **kw, **v))
    out: dict = {}
    for s in sides:
        out[s.name] = []
        for i in range(len(variants)):
            rs = runs[(s.name, i)]
            errors = [r["error"] for r in rs if "error" in r]
            if errors:
                out[s.name].append(dict(error=errors[0]))
                continue
            digests = {r["digest"] for r in rs}
            out[s.name].append(
                dict(
                    seconds=statistics.median(r["seconds"] for r in rs),
                    digest=digests.pop() if len(digests) == 1 else None,
                    **{k: v for k, v in rs[0].items() if k not in ("seconds", "digest")},
                )
            )
    return out


def seconds(r: dict, unit: str = "s") -> str:
    if "error" in r:
        return f"n/a ({r['error']})"
    return f"{r['seconds'] * 1e3:.2f} ms" if unit == "ms" else f"{r['seconds']:.3f} s"


def ratio(a: dict, b: dict, digits: int = 1) -> str:
    """a / b of two measurements' seconds."""
    if "error" in a or "error" in b or b["seconds"] <= 0:
        return "n/a"
    return f"{a['seconds'] / b['seconds']:.{digits}f}x"


def same(a: dict, b: dict) -> str:
    if "error" in a or "error" in b or a.get("digest") is None or b.get("digest") is None:
        return "n/a"
    return "same results" if a["digest"] == b["digest"] else "DIFFERENT results"


def against_baseline(results: dict, labels: list, current: str = "current", baseline: str = "baseline") -> None:
    """One line: for each variant, baseline / current and whether the results agree."""
    if baseline not in results:
        return
    parts = [
        f"{label} {ratio(b, c, 2)} ({same(b, c)})" for label, c, b in zip(labels, results[current], results[baseline])
    ]
    print("    baseline / current: " + ", ".join(parts), flush=True)


def kernels_side_by_side(sides, label: str, case: str, repeat: int, **kw) -> dict:
    """Plain against fast on every side, alternated; prints each side's figures and the
    ratios against the baseline."""
    results = measure(sides, case, [{"kernel": k} for k in KERNELS], repeat, **kw)
    print(f"{label}:", flush=True)
    for s in sides:
        plain, fast = results[s.name]
        print(f"  {s.name:8s}: plain {seconds(plain)}, fast {seconds(fast)}, ratio {ratio(plain, fast)}", flush=True)
    against_baseline(results, list(KERNELS))
    return results


# ------------------------------------------------------------------ the inputs, made once


def make_inputs(n: int, width: float) -> dict:
    """The starting placements and tapped packings every side measures on, made with this
    granjam (its default model): chains deposited from a placement of seed 2 and tapped
    with seeds 1000, 1001, ..., saved after 20 and 40 taps (and 40 to 44 at Γ = 1.0, 300 to 304 at Γ = 0.447)."""
    api = Api()
    g = api.g
    inputs = {
        "width": np.float64(width),
        "small": g.random_initial(60, 8.0, seed=1),
        "start": g.random_initial(n, width, seed=3),
    }
    for gamma in sorted(set(PAPER_GAMMAS) | set(TAP_GAMMAS)):
        keep = {20} if gamma not in TAP_GAMMAS else {20, 40}
        if gamma == 1.0:
            keep |= {40, 41, 42, 43, 44}
        if gamma == 0.447:
            # The ordered regime takes 100-300 taps to reach its steady state
            # (docs/notebook/performance.md, "Equilibration taps"): its discharges start after 300.
            keep |= set(range(STEADY_0447, STEADY_0447 + 5))
        p = api.deposit(g.random_initial(n, width, seed=2), width, 2)
        for s in range(max(keep)):
            p = api.tap(p, gamma, 1000 + s)
            if s + 1 in keep:
                inputs[f"gamma_{gamma}_{s + 1}/positions"] = p.positions
                inputs[f"gamma_{gamma}_{s + 1}/supports"] = p.supports
    return inputs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions, no memory measurement")
    ap.add_argument(
        "--baseline", metavar="PYTHON", help="an interpreter with another granjam installed, measured beside this one"
    )
    ap.add_argument("--n", type=int, default=1500, help="disks of the scenes (1500: the paper's)")
    ap.add_argument("--width", type=float, default=WIDTH, help="box width")
    ap.add_argument("--worker", metavar="INPUTS", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        worker(args.worker)
        return
    if args.baseline and shutil.which(args.baseline) is None:
        raise SystemExit(f"--baseline: no interpreter {args.baseline!r}")
    rep = 1 if args.quick else 3
    n, width = args.n, args.width
    print(
        f"granjam benchmarks on {platform.machine()} {platform.processor() or ''}, python {platform.python_version()}, "
        f"{time.strftime('%Y-%m-%d')}",
        flush=True,
    )
    t0 = time.perf_counter()
    inputs = make_inputs(n, width)
    print(
        f"inputs (placements, packings tapped 20 and 40 times, {STEADY_0447} at gamma=0.447): "
        f"{time.perf_counter() - t0:.1f} s",
        flush=True,
    )

    tmp = tempfile.TemporaryDirectory(prefix="granjam-bench-")
    sides: list = []
    try:
        if args.baseline:
            path = os.path.join(tmp.name, "inputs.npz")
            np.savez(path, **inputs)
            # Both versions in processes of their own, so that they are measured alike.
            sides.append(Worker("current", sys.executable, path))
            sides.append(Worker("baseline", args.baseline, path))
        else:
            sides.append(Local("current", inputs))
        infos = {s.name: s.run("info") for s in sides}
        for name, info in infos.items():
            if "error" in info:
                raise SystemExit(f"{name}: granjam could not be imported: {info['error']}")
            print(
                f"{name:8s}: granjam {info['version']} {info['commit']} ({info['api']} API) from {info['path']}, "
                f"python {info['python']}",
                flush=True,
            )
        if args.baseline and infos["current"]["path"] == infos["baseline"]["path"]:
            print("warning: the baseline imports the same granjam as the current version (PYTHONPATH?)", flush=True)
        run_all(sides, rep, n, width, args.quick)
    finally:
        for s in sides:
            s.close()
        tmp.cleanup()


def run_all(sides, rep: int, n: int, width: float, quick: bool) -> None:
    names = [s.name for s in sides]

    # 1. Rust against the reference kernel, same input, same result.
    ref = measure(sides, "reference", [{}], 1, delta=0.0062)
    rust = measure(sides, "rust_small", [{}], rep * 5, delta=0.0062)
    print("deposit 60 disks (W=8, delta=0.0062):", flush=True)
    for name in names:
        r, k = ref[name][0], rust[name][0]
        agree = (
            "n/a"
            if "error" in r or "error" in k
            else ("identical" if r["digest"] == k["digest"] else "KERNELS DISAGREE")
        )
        print(
            f"  {name:8s}: reference {seconds(r)}, Rust plain {seconds(k, 'ms')}, ratio {ratio(r, k, 0)}; {agree}",
            flush=True,
        )
        if agree == "KERNELS DISAGREE":
            raise SystemExit(f"{name}: the Rust plain kernel and the reference disagree")
    if "baseline" in ref:
        against_baseline(rust, ["Rust plain"])

    # 2. Fast against plain on the paper's box.
    kernels_side_by_side(sides, f"deposit {n} disks from a random placement (packing 0.35)", "deposit", rep)
    for g in TAP_GAMMAS:
        kernels_side_by_side(sides, f"one tap, {n} disks, gamma={g}", "tap", rep, gamma=g, taps=40)
    discharges = kernels_side_by_side(
        sides,
        "10 discharges at D=2.5 (5 packings at gamma=1.0, 2 seeds)",
        "discharges",
        max(1, rep - 1),
        names=[f"gamma_1.0_{t}" for t in range(40, 45)] * 2,
    )
    kernels_side_by_side(
        sides,
        f"10 discharges at D=2.5 (5 packings at gamma=0.447 after {STEADY_0447} taps, 2 seeds)",
        "discharges",
        max(1, rep - 1),
        names=[f"gamma_0.447_{t}" for t in range(STEADY_0447, STEADY_0447 + 5)] * 2,
    )

    # 3. Replicas on 1 and 2 threads: same results, throughput ratio.
    kw = dict(n=n, width=width, equilibration_taps=2, production_taps=8, save_every=2, replicas=4, seed=5)
    threads = measure(sides, "steady", [{"threads": 1}, {"threads": 2}], 1, gamma=1.0, **kw)
    print("4 replicas x 11 deposits (fast, gamma=1.0):", flush=True)
    for name in names:
        one, two = threads[name]
        if "error" not in one and "error" not in two and one["digest"] != two["digest"]:
            raise SystemExit(f"{name}: the thread count changed the results")
        print(
            f"  {name:8s}: 1 thread {seconds(one)}, 2 threads {seconds(two)}, throughput ratio {ratio(one, two, 2)}",
            flush=True,
        )
    against_baseline(threads, ["1 thread", "2 threads"])

    # 4. The paper's protocol at the fast kernel's measured speed.
    taps = measure(sides, "tap", [{"gamma": g} for g in PAPER_GAMMAS], 1, taps=20, seeds=5, seed=0)
    for i, g in enumerate(PAPER_GAMMAS):
        print(
            f"  fast tap at gamma={g}: " + ", ".join(f"{name} {seconds(taps[name][i])}" for name in names), flush=True
        )
    against_baseline(taps, [f"{g}" for g in PAPER_GAMMAS])
    hours = {}
    for name in names:
        if any("error" in r for r in taps[name]) or "error" in discharges[name][1]:
            print(f"  {name:8s}: paper protocol n/a", flush=True)
            continue
        total_tap = sum(r["seconds"] for r in taps[name])
        t_dis = discharges[name][1]["seconds"] / 10
        hours[name] = (6001 * total_tap + len(PAPER_GAMMAS) * 4 * 500 * t_dis) / 3600
        print(
            f"  {name:8s}: paper protocol (8 gammas x 6001 taps + 8 x 4 x 500 discharges at {t_dis:.3f} s, N={n}): "
            f"{hours[name]:.2f} core-hours ({6001 * total_tap / 3600:.2f} in taps)",
            flush=True,
        )
    if len(hours) == 2:
        print(f"    baseline / current: {hours['baseline'] / hours['current']:.2f}x", flush=True)

    # 5. Memory of a paper-sized ensemble: 500 saved packings of 1500 disks.
    if not quick:
        held = measure(
            sides,
            "steady",
            [{}],
            1,
            gamma=0.173,
            threads=None,
            n=n,
            width=width,
            equilibration_taps=0,
            production_taps=500,
            save_every=1,
            seed=6,
        )
        for name in names:
            r = held[name][0]
            print(f"  {name:8s}: 500 saved packings held: {r.get('packings', r.get('error'))}", flush=True)
    for s in sides:
        peak = s.run("memory")
        print(f"  {s.name:8s}: peak memory of its process: {peak['peak_mb']:.0f} MB", flush=True)


if __name__ == "__main__":
    main()
