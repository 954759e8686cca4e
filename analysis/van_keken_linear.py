"""Linear stability of the van Keken et al. (1997) case 1a Rayleigh-Taylor box.

The reference for the first solve of sphlab's creeping-flow integrator: the Stokes flow
driven by an interface displaced by `A cos(k x)` between two equally viscous layers, with
no-slip walls at y = 0 and y = H and free-slip sides (so the flow is one Fourier mode,
`k = pi / W`). With the stream function `psi = f(y) sin(k x)` (u = psi_y, v = -psi_x),
`f'''' - 2 k^2 f'' + k^4 f = 0` in each layer, so
`f = (a + b y) cosh(k y) + (c + d y) sinh(k y)`; f and f' vanish at both walls; f, f' and f''
(the shear stress) are continuous at the interface y0; f''' jumps by
`-(drho g / eta) A k` (the buoyancy of the displaced sheet). The growth rate is
`s = -k f(y0) / A` and the initial root-mean-square velocity
`vrms^2 = (1 / (W H)) int int (u^2 + v^2) = (1 / (2 H)) int (f'^2 + k^2 f^2) dy`.

For case 1a (W = 0.9142, H = 1, y0 = 0.2, A = 0.02, drho g H^2 / eta = 1) this prints the
growth rate 0.01094019, the benchmark's theoretical value, and vrms = 1.853e-4 at t = 0.

Usage: python3 analysis/van_keken_linear.py [width height interface amplitude]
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


def solve(width: float, height: float, y0: float, amplitude: float):
    """Growth rate and initial vrms for the velocity scale drho g H^2 / eta = 1."""
    k = np.pi / width
    buoyancy = 1.0 / height**2  # drho g / eta with drho g H^2 / eta = 1
    m = np.zeros((8, 8))
    rhs = np.zeros(8)
    bottom, top, mid = basis(k, 0.0), basis(k, height), basis(k, y0)
    m[0, :4], m[1, :4] = bottom[0], bottom[1]
    m[2, 4:], m[3, 4:] = top[0], top[1]
    for n in range(4):
        m[4 + n, :4], m[4 + n, 4:] = mid[n], -mid[n]
    rhs[7] = buoyancy * amplitude * k  # f'''(below) - f'''(above)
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
