"""Benchmark of exact Q-gradients on random sparse MDPs (`make bench`, or
`python -m bench.bench_tabular [--sizes 1000 10000] [--full]`).

For S*A in 10^3..10^6 (A = 4, 10 successors per state-action, d = 64, gamma = 0.99) it times, each
in a fresh subprocess so peak memory (max RSS above the process's state after building the MDP) is
per method:
  - soft value iteration (Newton / soft policy iteration, the policy all methods need);
  - the Q-gradient by the sparse linear solve (`method="solve"`);
  - score iteration (Algorithm 1, to max-change 1e-12);
  - torch autograd (forward mode, jacfwd) through soft value iteration run to convergence;
  - central finite differences through soft VI (2d solves);
  - `products`: one sparse product of the chain M_pi (1e7 nonzeros at 1e6) with a float64 vector,
    64 float32 columns and 64 float64 columns. With the number of each that soft VI and the solve
    make (counted in their own processes), the solve's products alone give a floor on solve /
    soft VI for a solver that makes the same products (the table's last columns).
Costly baselines above `--full-max` state-actions are timed on a prefix of their iterations (or
directions) and extrapolated linearly; the table marks those "(extrap.)". Results:
bench/results/tabular.json and bench/results/tabular.md.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import scipy.sparse as sp

RESULTS = Path(__file__).resolve().parent / "results"
A, SUCCESSORS, DIM, GAMMA = 4, 10, 64, 0.99
VI_TOL = 1e-10
METHODS = ["soft_vi", "solve", "iteration", "autograd", "finite_diff", "products"]


def random_problem(num_state_actions: int, seed: int = 0):
    """A random sparse MDP with a linear reward: (mdp, reward, theta, successor idx, probs)."""
    from gac.tabular import LinearReward, TabularMDP

    rng = np.random.default_rng(seed)
    S = num_state_actions // A
    idx = rng.integers(S, size=(S * A, SUCCESSORS))
    prob = rng.random((S * A, SUCCESSORS))
    prob /= prob.sum(axis=1, keepdims=True)
    P = sp.csr_matrix(
        (prob.ravel(), idx.ravel(), np.arange(0, S * A * SUCCESSORS + 1, SUCCESSORS)),
        shape=(S * A, S),
    )
    mdp = TabularMDP(P, np.full(S, 1.0 / S), GAMMA)
    features = rng.normal(size=(S, A, DIM)) / math.sqrt(DIM)
    theta = rng.normal(size=DIM)
    return mdp, LinearReward(features), theta, idx, prob


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def vi_iterations_needed() -> int:
    """Iterations of plain (soft) value iteration for gamma^K below 1e-10 relative error."""
    return int(math.ceil(math.log(1e-10 * (1 - GAMMA)) / math.log(GAMMA)))


def measure_one(size: int, method: str, full: bool, threads: int = 1) -> dict:
    import torch

    import gac.tabular as gt
    from gac.tabular.score import policy_q_gradient

    mdp, reward, theta, idx, prob = random_problem(size)
    base_rss = _rss_mb()
    torch.set_num_threads(threads)  # torch's CSR products; scipy's are single-threaded
    out: dict = {"size": size, "method": method, "extrapolated": False, "threads": threads}
    if method == "products":
        return {**out, **_time_products(mdp, gt.soft_policy(gt.soft_q(mdp, reward, theta)))}
    with counted_products() as counts:
        start = time.perf_counter()
        if method == "soft_vi":
            gt.soft_q(mdp, reward, theta)
        else:
            q = gt.soft_q(mdp, reward, theta)
            policy = gt.soft_policy(q)
            jac = reward.jacobian(theta)
            reference_needed = method in ("iteration", "autograd", "finite_diff")
            if reference_needed:
                ref = policy_q_gradient(mdp, jac, policy, method="solve")
            base_rss = _rss_mb()
            counts.clear()  # only the measured method's products
            start = time.perf_counter()
            if method == "solve":
                g = policy_q_gradient(mdp, jac, policy, method="solve")
            elif method == "iteration":
                if full:
                    g = policy_q_gradient(mdp, jac, policy, method="iteration", tol=1e-12)
                else:
                    g = _extrapolate_iteration(mdp, jac, policy, out)
            elif method == "autograd":
                g = _autograd(reward.features, theta, idx, prob, mdp, full, out)
            elif method == "finite_diff":
                g = _finite_differences(mdp, reward, theta, full, out)
            if reference_needed and g is not None:
                out["max_abs_diff_vs_solve"] = float(np.max(np.abs(g - ref)))
    out["products"] = dict(counts)
    out["seconds"] = time.perf_counter() - start if "seconds" not in out else out["seconds"]
    out["peak_mb"] = max(_rss_mb() - base_rss, 0.0)
    return out


def _product_kind(dtype: np.dtype, X: np.ndarray) -> str:
    """'float64 x1', 'float32 x64', ...: a product's precision and number of columns."""
    columns = X.shape[0] * X.shape[2] if X.ndim == 3 else (X.shape[1] if X.ndim == 2 else 1)
    return f"{np.dtype(dtype).name} x{columns}"


@contextmanager
def counted_products() -> Iterator[dict[str, int]]:
    """Count every `SparseProduct` product made inside the block by kind (`_product_kind`);
    yields the live counts. Soft VI's single-vector products of P (its `next_expectation`) go
    through scipy directly and are not counted: the floor is a floor."""
    from gac.tabular.linalg import SparseProduct

    counts: dict[str, int] = {}
    product = SparseProduct.__matmul__

    def counted(self, X):
        kind = _product_kind(self.dtype, X)
        counts[kind] = counts.get(kind, 0) + 1
        return product(self, X)

    SparseProduct.__matmul__ = counted
    try:
        yield counts
    finally:
        SparseProduct.__matmul__ = product


def _time_products(mdp, policy, repeats: int = 3) -> dict:
    """Seconds of one product of M_pi of each kind the solvers use (the best of `repeats`)."""
    from gac.tabular.linalg import SparseProduct, to_column_blocks

    rng = np.random.default_rng(0)
    chain = SparseProduct(mdp.state_transition(policy))
    low = SparseProduct(chain.sort_indices(), dtype=np.float32)
    n = chain.M.shape[0]
    operands = {
        "float64 x1": (chain, rng.random(n)),
        f"float32 x{DIM}": (low, to_column_blocks(rng.random((n, DIM)).astype(np.float32))),
        f"float64 x{DIM}": (chain, to_column_blocks(rng.random((n, DIM)))),
    }
    seconds = {}
    for kind, (product, X) in operands.items():
        product @ X  # the lazy torch copy of M is built here, not timed
        best = math.inf
        for _ in range(repeats):
            start = time.perf_counter()
            product @ X
            best = min(best, time.perf_counter() - start)
        seconds[kind] = best
    return {"product_seconds": seconds, "seconds": sum(seconds.values()), "nnz": chain.M.nnz}


def product_floor(solve: dict, soft_vi: dict, products: dict) -> float | None:
    """The solve's products' time (its counts x one product's seconds) over soft VI's measured
    time: solve / soft VI cannot fall below it with the same products. None if a count's kind
    was not timed."""
    seconds = products.get("product_seconds", {})
    counts = solve.get("products", {})
    if not counts or any(kind not in seconds for kind in counts) or not soft_vi.get("seconds"):
        return None
    return sum(n * seconds[kind] for kind, n in counts.items()) / soft_vi["seconds"]


def _record(out: dict, elapsed: float, done: int, total: int, result):
    """Store the time of `done` of `total` units of work; a prefix is scaled up linearly and
    its (partial) result dropped, a full run keeps its result for the agreement check."""
    out["seconds"] = elapsed * total / done
    out["extrapolated"] = done < total
    return None if done < total else result


def _extrapolate_iteration(mdp, jac, policy, out, sample_iters: int = 30):
    from gac.tabular.score import score_operator

    g = jac.copy()
    start = time.perf_counter()
    for _ in range(sample_iters):
        g = score_operator(mdp, jac, policy, g)
    return _record(out, time.perf_counter() - start, sample_iters, vi_iterations_needed(), None)


def _autograd(features, theta, idx, prob, mdp, full, out):
    """Forward-mode autograd (torch.func.jacfwd) through K soft Bellman backups, Eq. 2."""
    import torch

    S = mdp.num_states
    F = torch.as_tensor(features)
    successors = torch.as_tensor(idx)
    W = torch.as_tensor(prob)
    K = vi_iterations_needed()
    iters = K if full else min(K, 50)

    def soft_vi(th: torch.Tensor) -> torch.Tensor:
        r = F @ th
        q = r / (1 - GAMMA)
        for _ in range(iters):
            v = torch.logsumexp(q, dim=-1)  # (S,)
            q = r + GAMMA * (W * v[successors]).sum(-1).reshape(S, A)
        return q

    start = time.perf_counter()
    jac = torch.func.jacfwd(soft_vi)(torch.as_tensor(theta)).numpy()
    return _record(out, time.perf_counter() - start, iters, K, jac)


def _finite_differences(mdp, reward, theta, full, out, eps: float = 1e-5):
    import gac.tabular as gt

    dirs = DIM if full else min(DIM, 2)
    start = time.perf_counter()
    cols = []
    for e in np.eye(DIM)[:dirs]:
        cols.append(
            (gt.soft_q(mdp, reward, theta + eps * e) - gt.soft_q(mdp, reward, theta - eps * e))
            / (2 * eps)
        )
    return _record(out, time.perf_counter() - start, dirs, DIM, np.stack(cols, axis=-1))


def run(
    sizes: list[int], methods: list[str], full_max: int, autograd_full_max: int, threads: int = 1
) -> list[dict]:
    rows = []
    for size in sizes:
        for method in methods:
            full = size <= (autograd_full_max if method == "autograd" else full_max)
            if method == "finite_diff" and size > 10**5:
                continue
            if method == "autograd" and size > 10**5:
                continue  # even 50 iterations of jacfwd take over 20 minutes here
            cmd = [sys.executable, "-m", "bench.bench_tabular", "--one", str(size), method]
            cmd += ["--threads", str(threads)]
            if full:
                cmd.append("--full")
            res = subprocess.run(cmd, capture_output=True, text=True, cwd=RESULTS.parent.parent)
            if res.returncode != 0:
                rows.append({"size": size, "method": method, "error": res.stderr[-500:]})
                continue
            rows.append(json.loads(res.stdout.strip().splitlines()[-1]))
            print(rows[-1], flush=True)
    return rows


def markdown(rows: list[dict]) -> str:
    sizes = sorted({r["size"] for r in rows})
    by = {(r["size"], r["method"]): r for r in rows}
    lines = [
        "| S*A | soft VI (s) | Q-grad solve (s) | solve / soft VI | score iteration (s) | autograd (s) "
        "| finite diff (s) | autograd / solve | iteration / solve | solve peak MB "
        "| max abs diff vs solve: iteration, autograd, finite diff |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]

    def cell(r):
        if r is None or "seconds" not in r:
            return "-"
        return f"{r['seconds']:.3g}" + (" (extrap.)" if r.get("extrapolated") else "")

    for n in sizes:
        solve = by.get((n, "solve"))

        def ratio(method: str, n=n, solve=solve) -> str:
            other = by.get((n, method))
            if not solve or not other or "seconds" not in other:
                return "-"
            return f"{other['seconds'] / solve['seconds']:.0f}x"

        vi = by.get((n, "soft_vi"))
        over_vi = (
            f"{solve['seconds'] / vi['seconds']:.1f}x"
            if solve and vi and "seconds" in solve and "seconds" in vi
            else "-"
        )
        diffs = []
        for m in ("iteration", "autograd", "finite_diff"):
            d = by.get((n, m), {}).get("max_abs_diff_vs_solve")
            diffs.append("-" if d is None else f"{d:.1e}")
        lines.append(
            f"| {n:.0e} | {cell(vi)} | {cell(solve)} | {over_vi} | {cell(by.get((n, 'iteration')))} "
            f"| {cell(by.get((n, 'autograd')))} | {cell(by.get((n, 'finite_diff')))} | {ratio('autograd')} "
            f"| {ratio('iteration')} | {solve['peak_mb'] if solve else 0:.0f} "
            f"| {', '.join(diffs)} |"
        )
    lines += ["", *_floor_table(sizes, by)]
    threads = sorted({r.get("threads", "?") for r in rows}, key=str)
    cpus = sorted({r.get("cpu", {}).get("model", "?") for r in rows})
    lines.append("")
    lines.append(
        f"A={A}, {SUCCESSORS} successors per state-action, d={DIM}, gamma={GAMMA}; "
        f"torch threads {', '.join(map(str, threads))}; CPU {', '.join(cpus)}; "
        "times on this machine, each method in its own process; '(extrap.)' = timed on a "
        f"prefix of the {vi_iterations_needed()} iterations (or of the d directions) and "
        "scaled linearly; max abs diff covers the fully-run baselines."
    )
    return "\n".join(lines) + "\n"


def _floor_table(sizes: list[int], by: dict) -> list[str]:
    """Markdown lines: each size's product counts, one product's time and the floor they put
    on solve / soft VI (`product_floor`), beside the measured ratio."""
    lines = [
        "| S*A | soft VI's products | the solve's products | one product of M_pi (ms): "
        "float64 x1, float32 x64, float64 x64 | floor of solve / soft VI | measured |",
        "|---|---|---|---|---|---|",
    ]
    kinds = ("float64 x1", f"float32 x{DIM}", f"float64 x{DIM}")
    for n in sizes:
        vi, solve, products = (by.get((n, m), {}) for m in ("soft_vi", "solve", "products"))
        if not products.get("product_seconds"):
            continue
        seconds = products["product_seconds"]

        def counts(r: dict) -> str:
            return ", ".join(f"{k}: {v}" for k, v in sorted(r.get("products", {}).items())) or "-"

        floor = product_floor(solve, vi, products)
        measured = solve.get("seconds", 0) / vi["seconds"] if vi.get("seconds") else None
        lines.append(
            f"| {n:.0e} | {counts(vi)} | {counts(solve)} "
            f"| {', '.join(f'{1e3 * seconds[k]:.3g}' for k in kinds if k in seconds)} "
            f"| {'-' if floor is None else f'{floor:.1f}x'} "
            f"| {'-' if measured is None else f'{measured:.1f}x'} |"
        )
    lines += [
        "",
        "The floor: the solve's products alone (counts x one product's best of three, timed in "
        "the `products` process), over soft VI's whole measured time; soft VI's products of P "
        "through scipy are not counted. A block of 64 columns costs less than 64 vectors, "
        "but the solve makes ~20 of them to soft VI's single vectors.",
    ]
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", type=int, nargs="*", default=[10**3, 10**4, 10**5, 10**6])
    parser.add_argument(
        "--full-max",
        type=int,
        default=10**4,
        help="run baselines fully up to this many state-actions",
    )
    parser.add_argument(
        "--autograd-full-max",
        type=int,
        default=10**3,
        help="run autograd fully up to this many state-actions (the slowest baseline)",
    )
    parser.add_argument("--methods", nargs="*", default=METHODS, choices=METHODS)
    parser.add_argument(
        "--merge",
        action="store_true",
        help="replace only the measured (size, method) rows of an existing tabular.json",
    )
    parser.add_argument("--one", nargs=2, metavar=("SIZE", "METHOD"))
    parser.add_argument("--full", action="store_true")
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    args = parser.parse_args(
        argv if argv is not None else (sys.argv[1:] if __name__ == "__main__" else [])
    )
    if args.one:
        print(json.dumps(measure_one(int(args.one[0]), args.one[1], args.full, args.threads)))
        return
    from gac.run.provenance import cpu_info  # here: the measured processes stay lean

    cpu = cpu_info()
    rows = [
        {**r, "cpu": cpu}
        for r in run(args.sizes, args.methods, args.full_max, args.autograd_full_max, args.threads)
    ]
    existing = RESULTS / "tabular.json"
    if args.merge and existing.exists():
        new = {(r["size"], r["method"]) for r in rows}
        kept = [r for r in json.loads(existing.read_text()) if (r["size"], r["method"]) not in new]
        rows = sorted(kept + rows, key=lambda r: (r["size"], METHODS.index(r["method"])))
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "tabular.json").write_text(json.dumps(rows, indent=2) + "\n")
    (RESULTS / "tabular.md").write_text(markdown(rows))
    print(markdown(rows))


if __name__ == "__main__":
    main()
