//! The cell grid against the all-pairs oracle: for random clouds (several seeds), particles
//! exactly on cell edges and in the domain corners, non-periodic, periodic in x and periodic
//! in every axis, in 2-D and in 3-D, [`CellGrid::for_each_neighbour`] must report exactly the
//! neighbour set of [`all_pairs`], each neighbour once, with the nearest-image `r_ij`. The
//! Verlet lists built from the grid must do the same after every particle has moved (and
//! been wrapped across the periodic sides) by up to half their skin, and call themselves
//! stale once one particle moves further.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use sphlab::sim::domain::Domain;
use sphlab::sim::neighbours::{all_pairs, CellGrid, NeighbourList, WallLists};
use sphlab::sim::particles::{Kind, Particles};
use sphlab::sim::vector::Vector;

/// Cell width along axis `k` as the grid builds it: a hair over the radius, or along a
/// periodic axis the period over the rounded-down cell count.
fn cell_width<const D: usize>(domain: &Domain<D>, radius: f64, k: usize) -> f64 {
    let size = domain.size()[k];
    let cell = radius * (1.0 + 1e-9);
    if domain.periodic[k] {
        size / (size / cell).floor()
    } else {
        cell
    }
}

/// A cloud of `n` random points, plus points on every cell edge crossing of a coarse set of
/// lines, the domain corners, and (non-periodic axes only) a few just outside the domain.
fn cloud<const D: usize>(domain: &Domain<D>, radius: f64, n: usize, seed: u64) -> Vec<Vector<D>> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let (lo, hi) = (domain.lo, domain.hi);
    let mut pts: Vec<Vector<D>> = (0..n)
        .map(|_| Vector(std::array::from_fn(|k| rng.random_range(lo[k]..hi[k]))))
        .collect();
    // Points at multiples of the cell width along each axis (cell edges) and at multiples of
    // the radius (pairs one radius apart, up to rounding), the other coordinates random or on
    // such lines too.
    let widths: [f64; D] = std::array::from_fn(|k| cell_width(domain, radius, k));
    for step in [widths, [radius; D]] {
        for _ in 0..n / 4 {
            let x = Vector(std::array::from_fn(|k| {
                let lines = ((hi[k] - lo[k]) / step[k]).floor() as usize;
                if rng.random_bool(0.7) {
                    (lo[k] + step[k] * rng.random_range(0..=lines) as f64).min(hi[k])
                } else {
                    rng.random_range(lo[k]..hi[k])
                }
            }));
            // A periodic coordinate lives in [lo, hi).
            if (0..D).all(|k| !domain.periodic[k] || x[k] < hi[k]) {
                pts.push(x);
            }
        }
    }
    // Corners: every combination of lo and hi (hi only where the axis is not periodic: a
    // periodic coordinate lives in [lo, hi)); and the corners moved inwards by exactly one
    // cell width, so pairs at exactly the radius occur.
    for c in 0..(1usize << D) {
        let corner = Vector(std::array::from_fn(|k| {
            if c >> k & 1 == 0 {
                lo[k]
            } else if domain.periodic[k] {
                hi[k] - widths[k]
            } else {
                hi[k]
            }
        }));
        pts.push(corner);
        pts.push(Vector(std::array::from_fn(|k| {
            if c >> k & 1 == 0 {
                corner[k] + widths[k]
            } else {
                corner[k] - widths[k]
            }
        })));
    }
    // Just outside a non-periodic domain (the grid keeps them in the edge cells).
    for _ in 0..4 {
        let x = Vector(std::array::from_fn(|k| {
            if domain.periodic[k] {
                rng.random_range(lo[k]..hi[k])
            } else if rng.random_bool(0.5) {
                lo[k] - rng.random_range(0.0..0.4 * radius)
            } else {
                hi[k] + rng.random_range(0.0..0.4 * radius)
            }
        }));
        pts.push(x);
    }
    pts
}

/// Checks the grid against the oracle for the points `pts`.
fn check<const D: usize>(domain: &Domain<D>, radius: f64, pts: &[Vector<D>], label: &str) {
    let oracle = all_pairs(pts, domain, radius);
    let mut particles = Particles::<D>::default();
    for &x in pts {
        particles.push(x, 1.0, 1.0, Kind::fluid(0));
    }
    let mut grid = CellGrid::new(domain, radius);
    grid.sort(&mut particles);
    // The sort is a permutation of the particles.
    let mut ids: Vec<u32> = particles.id.clone();
    ids.sort_unstable();
    assert!(
        ids.iter().enumerate().all(|(i, &id)| id as usize == i),
        "{label}: sorting lost or duplicated particles"
    );
    for i in 0..particles.len() {
        let me = particles.id[i] as usize;
        assert_eq!(
            particles.pos[i], pts[me],
            "{label}: sort scrambled positions"
        );
        let mut found = Vec::new();
        grid.for_each_neighbour(&particles.pos, i, |j, rij, r2| {
            let other = particles.id[j] as usize;
            let want = domain.delta(pts[me], pts[other]);
            assert!(
                (rij - want).norm() <= 1e-12 * (1.0 + want.norm()),
                "{label}: r_ij of {me}-{other} is {rij:?}, nearest image {want:?}"
            );
            assert!(
                (r2 - rij.norm2()).abs() <= 1e-12 * (1.0 + r2),
                "{label}: r2 = {r2} but |r_ij|^2 = {}",
                rij.norm2()
            );
            found.push(other);
        });
        found.sort_unstable();
        if found != oracle[me] {
            let missing: Vec<_> = oracle[me].iter().filter(|j| !found.contains(j)).collect();
            let extra: Vec<_> = found.iter().filter(|j| !oracle[me].contains(j)).collect();
            panic!(
                "{label}: particle {me} at {:?}: the grid found {} neighbours, all-pairs {}; \
                 missing {missing:?} (at {:?}, distances {:?}), extra or duplicated \
                 {extra:?} (radius {radius}, cell widths {:?})",
                pts[me],
                found.len(),
                oracle[me].len(),
                missing.iter().map(|&&j| pts[j]).collect::<Vec<_>>(),
                missing
                    .iter()
                    .map(|&&j| domain.delta(pts[me], pts[j]).norm())
                    .collect::<Vec<_>>(),
                (0..D)
                    .map(|k| cell_width(domain, radius, k))
                    .collect::<Vec<_>>(),
            );
        }
    }
}

fn domain_2d(periodic: [bool; 2]) -> Domain<2> {
    Domain {
        lo: Vector([-1.0, -0.5]),
        hi: Vector([1.0, 1.0]),
        periodic,
    }
}

fn domain_3d(periodic: [bool; 3]) -> Domain<3> {
    Domain {
        lo: Vector([-0.5, 0.0, -0.25]),
        hi: Vector([0.5, 0.75, 0.5]),
        periodic,
    }
}

const PERIODIC_2D: [[bool; 2]; 3] = [[false, false], [true, false], [true, true]];
const PERIODIC_3D: [[bool; 3]; 3] = [[false, false, false], [true, false, false], [true; 3]];

#[test]
fn cell_grid_matches_all_pairs_in_2d() {
    for periodic in PERIODIC_2D {
        let domain = domain_2d(periodic);
        // A dyadic radius (the cells tile the domain exactly and edge points are exact) and
        // one that does not divide the domain.
        for radius in [0.25, 0.1737] {
            for seed in 0..4 {
                let pts = cloud(&domain, radius, 400, seed);
                let label = format!("2-D periodic {periodic:?} radius {radius} seed {seed}");
                check(&domain, radius, &pts, &label);
            }
        }
    }
}

#[test]
fn cell_grid_matches_all_pairs_in_3d() {
    for periodic in PERIODIC_3D {
        let domain = domain_3d(periodic);
        for radius in [0.125, 0.1411] {
            for seed in 0..3 {
                let pts = cloud(&domain, radius, 500, 50 + seed);
                let label = format!("3-D periodic {periodic:?} radius {radius} seed {seed}");
                check(&domain, radius, &pts, &label);
            }
        }
    }
}

#[test]
fn cell_grid_matches_all_pairs_on_a_lattice_of_cell_corners() {
    // Every particle on a cell corner: the worst case for the cell assignment, and pairs at
    // exactly the radius (not neighbours: the test is r < radius on both sides).
    for periodic in PERIODIC_2D {
        let domain = domain_2d(periodic);
        let radius = 0.25;
        let (nx, ny) = (8, 6);
        let mut pts = Vec::new();
        for j in 0..=ny {
            for i in 0..=nx {
                let x = Vector([-1.0 + 0.25 * i as f64, -0.5 + 0.25 * j as f64]);
                if (periodic[0] && i == nx) || (periodic[1] && j == ny) {
                    continue;
                }
                pts.push(x);
            }
        }
        check(&domain, radius, &pts, &format!("2-D corners {periodic:?}"));
    }
}

#[test]
fn cell_grid_matches_all_pairs_with_three_periodic_cells() {
    // The fewest cells a periodic axis can have: three, with the radius up to a third of the
    // period, so every cell neighbours every other across the wrap on both sides.
    let domain = Domain {
        lo: Vector([0.0, 0.0]),
        hi: Vector([1.0, 2.0]),
        periodic: [true, false],
    };
    for radius in [0.25, 0.3, 0.333] {
        for seed in 0..3 {
            let pts = cloud(&domain, radius, 200, 90 + seed);
            let label = format!("2-D three periodic cells, radius {radius} seed {seed}");
            check(&domain, radius, &pts, &label);
        }
    }
}

#[test]
#[should_panic(expected = "shorter than three neighbour radii")]
fn cell_grid_refuses_a_period_shorter_than_three_radii() {
    // With fewer than three cells along a periodic axis the 3-cell stencil would visit a cell
    // twice; the grid refuses (and scene validation refuses such definitions first).
    let domain = Domain {
        lo: Vector([0.0, 0.0]),
        hi: Vector([1.0, 2.0]),
        periodic: [true, false],
    };
    let _ = CellGrid::<2>::new(&domain, 0.34);
}

#[test]
fn cell_grid_sort_is_stable_and_repeatable() {
    // Sorting an already sorted set changes nothing, and equal inputs give equal orders.
    let domain = domain_2d([true, false]);
    let pts = cloud(&domain, 0.2, 300, 3);
    let mut a = Particles::<2>::default();
    for &x in &pts {
        a.push(x, 1.0, 1.0, Kind::fluid(0));
    }
    let mut b = a.clone();
    let mut grid = CellGrid::new(&domain, 0.2);
    grid.sort(&mut a);
    let once = a.id.clone();
    grid.sort(&mut a);
    assert_eq!(a.id, once, "sorting a sorted set must not reorder it");
    let mut other = CellGrid::new(&domain, 0.2);
    other.sort(&mut b);
    assert_eq!(b.id, once, "two grids sort the same particles differently");
}

/// Builds Verlet lists with skin `skin` on the points `pts`, moves every particle by a random
/// displacement of up to 0.49 skins (wrapped into the domain), and checks the lists against
/// the oracle at the moved positions; then moves one particle by 0.51 skins and checks that
/// the lists are stale. With [`WallLists::FluidOnly`] every third particle is a wall, and a
/// wall's list must hold exactly its fluid neighbours (a fluid particle's, all of them).
fn check_lists<const D: usize>(
    domain: &Domain<D>,
    radius: f64,
    skin: f64,
    pts: &[Vector<D>],
    seed: u64,
    walls: WallLists,
    label: &str,
) {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut particles = Particles::<D>::default();
    for (n, &x) in pts.iter().enumerate() {
        let kind = if walls == WallLists::FluidOnly && n % 3 == 0 {
            Kind::BOUNDARY
        } else {
            Kind::fluid(0)
        };
        particles.push(domain.wrap(x), 1.0, 1.0, kind);
    }
    let mut grid = CellGrid::new(domain, radius + skin);
    let mut lists = NeighbourList::new(&grid, radius, skin);
    assert!(
        lists.update(&mut grid, &mut particles, walls),
        "{label}: first update builds"
    );
    let built = particles.pos.clone();
    for x in particles.pos.iter_mut() {
        let dir = Vector::<D>(std::array::from_fn(|_| rng.random_range(-1.0..1.0)));
        let len = rng.random_range(0.0..0.49 * skin);
        *x = domain.wrap(*x + dir * (len / dir.norm().max(1e-12)));
    }
    assert!(
        !lists.update(&mut grid, &mut particles, walls),
        "{label}: moves under half the skin keep the lists"
    );
    let moved: Vec<Vector<D>> = particles.pos.clone();
    let mut oracle = all_pairs(&moved, domain, radius);
    let kind = &particles.kind;
    for (i, want) in oracle.iter_mut().enumerate() {
        if walls == WallLists::FluidOnly && !kind[i].is_fluid() {
            want.retain(|&j| kind[j].is_fluid());
        }
        let mut found = Vec::new();
        lists.for_each_neighbour(&particles.pos, i, |j, rij, r2| {
            let exact = domain.delta(moved[i], moved[j]);
            assert!(
                (rij - exact).norm() <= 1e-12 * (1.0 + exact.norm()),
                "{label}: r_ij of {i}-{j} is {rij:?}, nearest image {exact:?}"
            );
            assert!(
                (r2 - rij.norm2()).abs() <= 1e-12 * (1.0 + r2),
                "{label}: r2 of {i}-{j}"
            );
            found.push(j);
        });
        found.sort_unstable();
        assert_eq!(&found, &*want, "{label}: particle {i} at {:?}", moved[i]);
    }
    particles.pos[0] = domain.wrap(built[0] + Vector::axis(D - 1, 0.51 * skin));
    assert!(
        lists.stale(&particles.pos),
        "{label}: a move over half the skin makes the lists stale"
    );
}

#[test]
fn verlet_lists_match_all_pairs_after_moves_within_half_the_skin() {
    for periodic in PERIODIC_2D {
        let domain = domain_2d(periodic);
        for seed in 0..3 {
            let pts = cloud(&domain, 0.2, 400, 100 + seed);
            for walls in [WallLists::All, WallLists::FluidOnly] {
                let label = format!("2-D lists periodic {periodic:?} seed {seed} {walls:?}");
                check_lists(&domain, 0.2, 0.04, &pts, seed, walls, &label);
            }
        }
    }
    for periodic in PERIODIC_3D {
        let domain = domain_3d(periodic);
        for seed in 0..2 {
            let pts = cloud(&domain, 0.11, 500, 200 + seed);
            for walls in [WallLists::All, WallLists::FluidOnly] {
                let label = format!("3-D lists periodic {periodic:?} seed {seed} {walls:?}");
                check_lists(&domain, 0.11, 0.02, &pts, seed, walls, &label);
            }
        }
    }
}
