"""What the benchmark scripts share: the median wall time of repeated calls (the machine is shared and noisy, so
every figure is a median, and every comparison a ratio measured in the same run), the case arguments of the
shock-model experiments, their cold starts and how they print shock positions."""
from __future__ import annotations

import statistics
import time


def median_time(fn, repeats: int = 3) -> tuple[float, object]:
    """Median wall time of ``repeats`` calls of fn, and the last call's value."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), value


def print_header(title: str, columns: str) -> None:
    """A table's title, header line and rule; ``columns`` is 'name:width ...' (a negative width aligns left, ~ stands for a space)."""
    cells = [c.rsplit(":", 1) for c in columns.split()]
    header = " ".join(f"{name:<{-int(w)}}" if int(w) < 0 else f"{name:>{w}}" for name, w in cells)
    print(title)
    print(header.replace("~", " "))
    print("-" * len(header), flush=True)


def add_case_arguments(ap, mach: float = 0.85, alpha: float = 1.0, grid: str = "129x51") -> None:
    """--airfoil, --mach, --alpha and --grid of the shock-model experiments (default NACA 0012, M 0.85, alpha 1,
    129x51: AGARD AR-211's strong case)."""
    ap.add_argument("--airfoil", default="naca0012")
    ap.add_argument("--mach", type=float, default=mach)
    ap.add_argument("--alpha", type=float, default=alpha)
    ap.add_argument("--grid", default=grid)


def euler_shocks(solution) -> str:
    """An Euler solution's shocks as 'upper / lower' (x/c to 3 digits, '-' where a surface has none)."""
    return " / ".join("-" if v is None else f"{v:.3f}" for v in (solution.upper_shock, solution.lower_shock))


def shock_list(surface) -> list:
    """The shocks of a core.loads.SurfaceLoads as a list of x/c to 3 digits, upper surface first."""
    return [round(s["x"], 3) for s in surface.shocks()]


def cold_start(grid, mach: float, alpha: float, model: str):
    """(the core.steady.SteadyFlow of the case on ``grid`` with this shock model from a cold start, or None; its c_l
    and shocks, or why it did not converge, as printed)."""
    from eigenfoil.core.steady import ConvergenceError, solve_steady  # noqa: PLC0415 (timing itself stays light)

    try:
        flow = solve_steady(grid, mach, alpha, shock_model=model)
    except ConvergenceError as err:
        return None, f"no convergence ({str(err)[:40]}...)"
    return flow, f"{flow.cl:.4f} {shock_list(flow.surface)}"
