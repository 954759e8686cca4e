"""A reference solution of van Keken et al. (1997) case 1a, independent of SPH.

The isoviscous Stokes Rayleigh-Taylor box (width W = 0.9142, height H = 1, no-slip top and
bottom, free-slip sides, buoyant layer below the interface y = 0.2 + 0.02 cos(pi x / W),
velocity scale drho g H^2 / eta = 1) solved the way a spectral code would:

- Stream function `psi` (u = psi_y, v = -psi_x). Curl of the Stokes equations with equal
  viscosities: `lap^2 psi = dC/dx` (C = 1 in the buoyant layer, 0 above).
- Free-slip sides make `psi = sum_n f_n(y) sin(k_n x)`, `k_n = n pi / W`, exact; each mode
  solves `f'''' - 2 k^2 f'' + k^4 f = b_n(y)` with `f = f' = 0` at y = 0 and H (no slip),
  by second-order central differences on a uniform grid (a pentadiagonal system, factorised
  once per mode by banded LDL^T).
- The buoyancy `dC/dx` is a line source on the interface: with the chain traversed from
  x = 0 to x = W, `int b_n(y) g(y) dy = (2/W) int_chain sin(k_n x) g(y) dy`, integrated
  exactly against the grid's hat functions by 4-point Gauss rules on every chain segment.
- The interface is a marker chain advected by classical Runge-Kutta (fourth order); a
  segment longer than 1.5 times the initial spacing is split at its midpoint.
- `vrms^2 = (1/(W H)) int int (u^2 + v^2) = (1/H) sum_n (1/2) int (f_n'^2 + k_n^2 f_n^2) dy`.

Measured with the defaults (64 modes, 1000 grid intervals, 400 chain segments, dt = 1):
the first vrms peak 0.0030939 at t = 208.40, against the benchmark's 0.0030916 at 208.99
(HS, 81 x 81) and 0.0030943 at 208.5 (CND); vrms(0) = 1.8530e-4 against linear theory's
1.8530e-4 (analysis/van_keken_linear.py). The curve it writes is
experiments/validation/data/van_keken_1a_reference_curve.csv.

Usage: python3 analysis/van_keken_reference.py [--modes 64] [--cells 1000] [--chain 400]
       [--dt 1] [--end 320] [--every 1] > curve.csv
"""

import argparse
import sys

import numpy as np

WIDTH, HEIGHT, INTERFACE, AMPLITUDE = 0.9142, 1.0, 0.2, 0.02


class Modes:
    """The Fourier modes' banded systems on a grid of `cells` intervals in y."""

    def __init__(self, modes: int, cells: int):
        self.k = np.arange(1, modes + 1) * np.pi / WIDTH
        self.cells = cells
        self.dy = HEIGHT / cells
        self.y = np.linspace(0.0, HEIGHT, cells + 1)
        dy, k = self.dy, self.k
        m = cells - 1  # unknowns f_1 .. f_{cells-1}; f = 0 on the walls
        # Central differences of D^4 - 2 k^2 D^2 + k^4 (columns: modes).
        diag = np.tile(6 / dy**4 + 4 * k**2 / dy**2 + k**4, (m, 1))
        off1 = np.tile(-4 / dy**4 - 2 * k**2 / dy**2, (m - 1, 1))
        off2 = np.full((m - 2, len(k)), 1 / dy**4)
        # f' = 0 on a wall: the ghost value equals the first interior one.
        diag[0] += 1 / dy**4
        diag[-1] += 1 / dy**4
        # LDL^T with L unit lower triangular of bandwidth 2: L[i, i-1] = e, L[i, i-2] = f.
        d = np.zeros((m, len(k)))
        e = np.zeros((m, len(k)))
        f = np.zeros((m, len(k)))
        for i in range(m):
            if i >= 2:
                f[i] = off2[i - 2] / d[i - 2]
            if i >= 1:
                e[i] = off1[i - 1] / d[i - 1]
                if i >= 2:
                    e[i] -= f[i] * e[i - 1] * d[i - 2] / d[i - 1]
            d[i] = diag[i]
            if i >= 1:
                d[i] -= e[i] ** 2 * d[i - 1]
            if i >= 2:
                d[i] -= f[i] ** 2 * d[i - 2]
        self.d, self.e, self.f = d, e, f

    def solve_banded(self, b: np.ndarray) -> np.ndarray:
        """Solves every mode's system for right-hand sides `b` (rows: grid points)."""
        d, e, f = self.d, self.e, self.f
        m = len(d)
        z = np.array(b, dtype=float)
        for i in range(1, m):
            z[i] -= e[i] * z[i - 1]
            if i >= 2:
                z[i] -= f[i] * z[i - 2]
        z /= d
        for i in range(m - 2, -1, -1):
            z[i] -= e[i + 1] * z[i + 1]
            if i + 2 < m:
                z[i] -= f[i + 2] * z[i + 2]
        return z

    def loads(self, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
        """`(1/dy) int b_n phi_j dy` at every interior grid point j (rows) and mode n."""
        g, gw = np.polynomial.legendre.leggauss(4)
        s = 0.5 * (g + 1.0)
        x1, y1, dx, dy_seg = cx[:-1], cy[:-1], np.diff(cx), np.diff(cy)
        xg = (x1[:, None] + s * dx[:, None]).ravel()
        yg = (y1[:, None] + s * dy_seg[:, None]).ravel()
        wg = (0.5 * gw * dy_seg[:, None]).ravel()
        t = np.clip(yg / self.dy, 0.0, self.cells - 1e-9)
        j = np.floor(t).astype(int)
        w = t - j
        sk = np.sin(np.outer(xg, self.k)) * wg[:, None]
        out = np.zeros((self.cells + 1, len(self.k)))
        for n in range(len(self.k)):
            out[:, n] = np.bincount(
                j, weights=(1 - w) * sk[:, n], minlength=self.cells + 1
            ) + np.bincount(j + 1, weights=w * sk[:, n], minlength=self.cells + 1)
        return out[1:-1] * (2.0 / WIDTH) / self.dy

    def stream(self, cx: np.ndarray, cy: np.ndarray):
        """`f_n(y)` and `f_n'(y)` on the grid (rows: grid points, columns: modes)."""
        f = np.zeros((self.cells + 1, len(self.k)))
        f[1:-1] = self.solve_banded(self.loads(cx, cy))
        df = np.gradient(f, self.dy, axis=0)
        df[0] = df[-1] = 0.0
        return f, df

    def vrms(self, f: np.ndarray, df: np.ndarray) -> float:
        energy = 0.5 * (df**2 + (f * self.k) ** 2).sum(axis=1)
        return float(np.sqrt(np.sum(0.5 * (energy[1:] + energy[:-1])) * self.dy / HEIGHT))

    def velocity(self, f, df, x, y):
        """`(u, v)` at the points `(x, y)`, linear in y between grid points."""
        t = np.clip(y / self.dy, 0.0, self.cells - 1e-9)
        j = np.floor(t).astype(int)
        w = (t - j)[:, None]
        fv = f[j] * (1 - w) + f[j + 1] * w
        dfv = df[j] * (1 - w) + df[j + 1] * w
        kx = np.outer(x, self.k)
        u = (dfv * np.sin(kx)).sum(axis=1)
        v = -(fv * self.k * np.cos(kx)).sum(axis=1)
        return u, v


def refine(cx: np.ndarray, cy: np.ndarray, longest: float):
    """Splits every chain segment longer than `longest` at its midpoint."""
    long = np.hypot(np.diff(cx), np.diff(cy)) > longest
    if not long.any():
        return cx, cy
    at = np.nonzero(long)[0] + 1
    return (
        np.insert(cx, at, 0.5 * (cx[at - 1] + cx[at])),
        np.insert(cy, at, 0.5 * (cy[at - 1] + cy[at])),
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", type=int, default=64)
    ap.add_argument("--cells", type=int, default=1000)
    ap.add_argument("--chain", type=int, default=400)
    ap.add_argument("--dt", type=float, default=1.0)
    ap.add_argument("--end", type=float, default=320.0)
    ap.add_argument("--every", type=int, default=1, help="write every this many steps")
    a = ap.parse_args()
    modes = Modes(a.modes, a.cells)
    cx = np.linspace(0.0, WIDTH, a.chain + 1)
    cy = INTERFACE + AMPLITUDE * np.cos(np.pi * cx / WIDTH)
    longest = 1.5 * WIDTH / a.chain

    def rate(x, y):
        f, df = modes.stream(x, y)
        u, v = modes.velocity(f, df, x, y)
        u[0] = u[-1] = 0.0  # the chain's ends stay on the free-slip sides
        return u, v, modes.vrms(f, df)

    out = sys.stdout
    out.write(
        "# van Keken et al. (1997) case 1a by analysis/van_keken_reference.py: "
        f"{a.modes} modes, {a.cells} cells, {a.chain} chain segments, dt = {a.dt}\n"
    )
    out.write("t,vrms,amplitude,crest,trough\n")
    steps = int(round(a.end / a.dt))
    for step in range(steps + 1):
        t = step * a.dt
        u1, v1, vr = rate(cx, cy)
        if step % a.every == 0:
            # amplitude: half the height difference between the interface's ends, the crest
            # (x = 0, the rising diapir's top) and the trough (x = W).
            out.write(f"{t:g},{vr:.7e},{0.5 * (cy[0] - cy[-1]):.7e},{cy[0]:.7e},{cy[-1]:.7e}\n")
            out.flush()
        if step == steps:
            break
        h = a.dt
        u2, v2, _ = rate(cx + 0.5 * h * u1, cy + 0.5 * h * v1)
        u3, v3, _ = rate(cx + 0.5 * h * u2, cy + 0.5 * h * v2)
        u4, v4, _ = rate(cx + h * u3, cy + h * v3)
        cx = cx + h / 6 * (u1 + 2 * u2 + 2 * u3 + u4)
        cy = cy + h / 6 * (v1 + 2 * v2 + 2 * v3 + v4)
        cx, cy = refine(cx, cy, longest)


if __name__ == "__main__":
    main()
