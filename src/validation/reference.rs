//! Published reference data, copied into `experiments/validation/data/` with the source on the
//! first lines of each file and compiled in, so `sphlab validate` needs no other files.

/// Martin & Moyce (1952), Table 2, column n^2 = 2: surge front Z = x/a against T = t sqrt(2g/a).
pub const MARTIN_MOYCE_FRONT: &str =
    include_str!("../../experiments/validation/data/martin_moyce_1952_surge_front.csv");
/// Martin & Moyce (1952), Table 6, n^2 = 2: residual column H = η/(n^2 a) against τ = t sqrt(g/a).
pub const MARTIN_MOYCE_RESIDUAL: &str =
    include_str!("../../experiments/validation/data/martin_moyce_1952_residual_height.csv");
/// Koshizuka & Oka (1996): surge front Z against T, column L x 2L.
pub const KOSHIZUKA_OKA_FRONT: &str =
    include_str!("../../experiments/validation/data/koshizuka_oka_1996_surge_front.csv");
/// He, Chen & Zhang (1999): bubble and spike positions against t* = t sqrt(g/W), A = 0.5.
pub const HE_1999: &str =
    include_str!("../../experiments/validation/data/he_1999_rayleigh_taylor.csv");

/// van Keken et al. (1997), case 1a: the first v_rms peak of each code of the benchmark.
pub const VAN_KEKEN_1997: &str =
    include_str!("../../experiments/validation/data/van_keken_1997_rayleigh_taylor.csv");

/// van Keken et al. (1997), case 1a: `vrms(t)` and the interface's amplitude, crest and
/// trough for t = 0..320 from a solver independent of SPH (`analysis/van_keken_reference.py`:
/// Fourier modes across the box, finite differences in height, a marker chain for the
/// interface); its first peak,
/// 0.0030939 at t = 208.40, lies within 0.1 % and 0.3 % of the benchmark's.
pub const VAN_KEKEN_1A_CURVE: &str =
    include_str!("../../experiments/validation/data/van_keken_1a_reference_curve.csv");

/// The first v_rms peak and the initial growth rate of a Stokes Rayleigh-Taylor case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Peak {
    /// First maximum of v_rms.
    pub vrms_peak: f64,
    /// Its time.
    pub t_peak: f64,
    /// Initial growth rate of v_rms.
    pub growth_rate: f64,
}

/// Case 1a's targets: the peak of the benchmark's finest code (HS 81x81, the first row of
/// [`VAN_KEKEN_1997`]) and the theoretical growth rate in that file's header.
pub const VAN_KEKEN_1A: Peak = Peak {
    vrms_peak: 0.0030916,
    t_peak: 208.99,
    growth_rate: 0.01094019,
};

/// Initial growth rate of the two-layer linear theory (`analysis/van_keken_linear.py`: the
/// Stokes flow of one Fourier mode between no-slip walls, with the interface conditions of
/// layers of different viscosity) for the van Keken box with the upper layer
/// `viscosity_ratio` times as viscous as the buoyant lower one, in the upper layer's velocity
/// scale: case 1a (ratio 1) 0.01094019, the benchmark's value; 1b (10) 0.04705484; 1c (100)
/// 0.10383462. `None` for other ratios.
pub fn van_keken_linear_growth(viscosity_ratio: f64) -> Option<f64> {
    [
        (1.0, VAN_KEKEN_1A.growth_rate),
        (10.0, 0.04705484),
        (100.0, 0.10383462),
    ]
    .iter()
    .find(|(r, _)| *r == viscosity_ratio)
    .map(|&(_, s)| s)
}

/// The `(x, y)` points of columns `x` and `y` of a reference file: `#` lines are comments,
/// then a header line and numeric rows.
///
/// # Panics
/// When the embedded file lacks a column or a number: the data are fixed at compile time, and
/// a test reads every pair used.
pub fn points(text: &str, x: &str, y: &str) -> Vec<(f64, f64)> {
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'));
    let header: Vec<&str> = lines.next().expect("a header line").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("reference data has no column `{name}`"))
    };
    let (ix, iy) = (col(x), col(y));
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let num = |i: usize| -> f64 {
                cells[i]
                    .parse()
                    .unwrap_or_else(|_| panic!("reference data: `{}` is not a number", cells[i]))
            };
            (num(ix), num(iy))
        })
        .collect()
}
