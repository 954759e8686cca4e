"""Linear stability of the van Keken et al. (1997) Rayleigh-Taylor box, cases 1a-1c.

The reference for the first solve of sphlab's creeping-flow integrator: the Stokes flow
driven by an interface displaced by `A cos(k x)` between two layers of constant viscosity,
with no-slip walls at y = 0 and y = H and free-slip sides (so the flow is one Fourier mode,
`k = pi / W`). With the stream function `psi = f(y) sin(k x)` (u = psi_y, v = -psi_x),
`f'''' - 2 k^2 f'' + k^4 f = 0` in each layer, so
`f = (a + b y) cosh(k y) + (c + d y) sinh(k y)`; f and f' vanish at both walls. At the
interface y0 the velocity (f, f') and the shear stress `eta (f'' + k^2 f)` are continuous,
and the normal stress `(eta / k) (f''' - 3 k^2 f')` jumps by the buoyancy of the displaced
sheet, `drho g A` (the viscous two-layer problem of Chandrasekhar 1961, ch. X, without
inertia). The growth rate is `s = -k f(y0) / A` and the initial root-mean-square velocity
`vrms^2 = (1 / (W H)) int int (u^2 + v^2) = (1 / (2 H)) int (f'^2 + k^2 f^2) dy`.

Velocities are in the scale `drho g H^2 / eta_above`; the fifth argument is the lower
(buoyant) layer's viscosity over the upper one's. For W = 0.9142, H = 1, y0 = 0.2, A = 0.02
this prints the growth rate 0.01094019 at ratio 1 (case 1a, the benchmark's theoretical
value; vrms = 1.853e-4 at t = 0), 0.04705484 at 0.1 (case 1b; vrms 6.766e-4) and 0.10383462
at 0.01 (case 1c; vrms 1.444e-3).

Usage: python3 analysis/van_keken_linear.py [width height interface amplitude [ratio]]
"""

import sys

import numpy as np


def basis(k: float, y: float) -> np.ndarray:
    """Rows f, f', f'', f''' of the four solutions cosh, y cosh, sinh, y sinh at y."""
    ch, sh = np.cosh(k * y), np.sinh(k * y)
    # n-th derivatives of cosh(ky) and sinh(ky).
    dc = [k**n * (ch if n % 2 == 0 else sh) for n in range(4)]
    ds = [k**n * (sh if n % 2 == 0 else ch) for n in range(4)]
    rows = np.zeros((4, 4))
    for n in range(4):
        rows[n] = [
            dc[n],
            y * dc[n] + (n * dc[n - 1] if n > 0 else 0.0),
            ds[n],
            y * ds[n] + (n * ds[n - 1] if n > 0 else 0.0),
        ]
    return rows


def solve(width: float, height: float, y0: float, amplitude: float, ratio: float = 1.0):
    """Growth rate and initial vrms for the velocity scale drho g H^2 / eta_above = 1, with
    the lower layer `ratio` times as viscous as the upper one."""
    k = np.pi / width
    buoyancy = 1.0 / height**2  # drho g / eta_above with drho g H^2 / eta_above = 1
    m = np.zeros((8, 8))
    rhs = np.zeros(8)
    bottom, top, mid = basis(k, 0.0), basis(k, height), basis(k, y0)
    m[0, :4], m[1, :4] = bottom[0], bottom[1]
    m[2, 4:], m[3, 4:] = top[0], top[1]
    # Interface rows: f, f', the shear stress eta (f'' + k^2 f) and the normal stress
    # eta (f''' - 3 k^2 f') / k, below minus above; only the last has a source.
    shear = mid[2] + k**2 * mid[0]
    normal = mid[3] - 3.0 * k**2 * mid[1]
    rows = [(mid[0], mid[0]), (mid[1], mid[1]), (ratio * shear, shear), (ratio * normal, normal)]
    for n, (below, above) in enumerate(rows):
        m[4 + n, :4], m[4 + n, 4:] = below, -above
    rhs[7] = buoyancy * amplitude * k
    coeff = np.linalg.solve(m, rhs)

    def f(y: float, der: int) -> float:
        c = coeff[:4] if y < y0 else coeff[4:]
        return float(basis(k, y)[der] @ c)

    growth = -k * f(y0, 0) / amplitude
    ys = np.linspace(0.0, height, 20001)
    fs = np.array([f(y, 0) for y in ys])
    dfs = np.array([f(y, 1) for y in ys])
    energy = 0.5 * dfs**2 + 0.5 * k**2 * fs**2
    # Trapezoidal rule (np.trapezoid needs numpy 2).
    vrms = np.sqrt(np.sum(0.5 * (energy[1:] + energy[:-1]) * np.diff(ys)) / height)
    return growth, vrms


def main() -> None:
    args = [float(a) for a in sys.argv[1:]] or [0.9142, 1.0, 0.2, 0.02]
    growth, vrms = solve(*args)
    print(f"growth_rate,{growth:.8f}")
    print(f"vrms_initial,{vrms:.6e}")


if __name__ == "__main__":
    main()
