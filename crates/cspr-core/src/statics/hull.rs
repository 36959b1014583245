//! The workspace hull: a star-shaped surface around a centre, found by ray
//! bisection, with its volume and surface (`docs/statics.md`).
//!
//! The rays go from the centre through the vertices of an octahedron whose
//! faces are subdivided `subdivisions` times (each triangle into four, the
//! new vertices pushed out to the unit sphere): `4^s * 4 + 2` rays and
//! `8 * 4^s` triangles (258 and 512 for `s = 3`). Along each ray the
//! distance `lambda` to the boundary is bisected on `[0, search_max]`: the
//! first test is at `search_max`, then at the midpoints, moving the lower
//! end up where the pose is feasible and the upper end down where not,
//! while the bracket is wider than `tol` and a float lies between its
//! ends; the vertex is at the last midpoint. This is WireX's `CWorkspaceHull` (octahedron subdivision,
//! line search, properties), so that its published numbers can be matched
//! exactly. The hull is exact only for a star-shaped workspace seen from
//! the centre.
//!
//! ```
//! use cspr_core::statics::hull::{workspace_hull, HullOptions};
//! // The ball of radius 2 m about (0, 0, 1): every vertex at 2 m within tol.
//! let c = [0.0, 0.0, 1.0];
//! let inside = |p: &[f64; 3]| (p[0] - c[0]).powi(2) + p[1].powi(2) + (p[2] - c[2]).powi(2) <= 4.0;
//! let hull = workspace_hull(c, &HullOptions::default(), inside).unwrap();
//! assert_eq!(hull.vertices.len(), 258);
//! let volume_ball = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
//! assert!(hull.volume < volume_ball && hull.volume > 0.95 * volume_ball);
//! ```

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::error::{check_at_most, check_finite, check_positive, Result};

/// Most subdivisions of the octahedron (`8 * 4^8` = 524 288 triangles).
pub const MAX_SUBDIVISIONS: usize = 8;

/// Options of the hull.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HullOptions {
    /// Subdivisions of the octahedron, `0..=MAX_SUBDIVISIONS`. Default 3
    /// (258 rays).
    pub subdivisions: usize,
    /// Bisection stops when the bracket is at most this wide, m (> 0).
    /// Default 1e-4.
    pub tol: f64,
    /// Upper end of the bisection interval along each ray, m (> 0).
    /// Default 12.
    pub search_max: f64,
}

impl Default for HullOptions {
    fn default() -> Self {
        HullOptions {
            subdivisions: 3,
            tol: 1e-4,
            search_max: 12.0,
        }
    }
}

impl HullOptions {
    /// Checks the options; the error names the field.
    pub fn validate(&self) -> Result<()> {
        check_at_most(
            "subdivisions",
            self.subdivisions,
            MAX_SUBDIVISIONS,
            "subdivisions",
        )?;
        check_positive("tol", self.tol)?;
        check_positive("search_max", self.search_max)?;
        Ok(())
    }
}

/// A workspace hull.
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// The centre the rays start from, m.
    pub center: [f64; 3],
    /// Whether the centre itself is feasible (if not, the hull means
    /// little).
    pub center_feasible: bool,
    /// The vertices, one per ray, world frame, m.
    pub vertices: Vec<[f64; 3]>,
    /// The triangles, indices into `vertices`, counter-clockwise seen from
    /// outside.
    pub triangles: Vec<[usize; 3]>,
    /// The volume enclosed, m^3 (the sum of the tetrahedra centre-triangle).
    pub volume: f64,
    /// The surface area, m^2.
    pub surface: f64,
}

/// An edge of the subdivision: from `v1` to `v2`, and its two halves once
/// split.
#[derive(Debug, Clone, Copy)]
struct Edge {
    v1: usize,
    v2: usize,
    halves: Option<(usize, usize)>,
}

impl Edge {
    fn new(v1: usize, v2: usize) -> Self {
        Edge {
            v1,
            v2,
            halves: None,
        }
    }

    /// Turns the edge round (the next triangle that uses it runs it the
    /// other way).
    fn invert(&mut self) {
        std::mem::swap(&mut self.v1, &mut self.v2);
        self.halves = self.halves.map(|(a, b)| (b, a));
    }
}

struct Sphere {
    vertices: Vec<Vector3<f64>>,
    edges: Vec<Edge>,
    triangles: Vec<[usize; 3]>,
}

impl Sphere {
    /// Subdivides the triangle of the edges `e` (each running
    /// counter-clockwise) `depth` times.
    fn patch(&mut self, e: [usize; 3], depth: usize) {
        if depth == 0 {
            self.triangles.push([
                self.edges[e[0]].v1,
                self.edges[e[1]].v1,
                self.edges[e[2]].v1,
            ]);
        } else {
            let mut mid = [0; 3];
            for (k, &id) in e.iter().enumerate() {
                mid[k] = match self.edges[id].halves {
                    Some((first, _)) => self.edges[first].v2,
                    None => {
                        let Edge { v1, v2, .. } = self.edges[id];
                        self.vertices
                            .push((self.vertices[v1] + self.vertices[v2]).normalize());
                        let v = self.vertices.len() - 1;
                        self.edges.push(Edge::new(v1, v));
                        self.edges.push(Edge::new(v, v2));
                        let n = self.edges.len();
                        self.edges[id].halves = Some((n - 2, n - 1));
                        v
                    }
                };
            }
            let half = |s: &Sphere, id: usize| s.edges[id].halves.expect("split above");
            let mut inner = [0; 3];
            for (k, (a, b)) in [(0, 2), (1, 0), (2, 1)].into_iter().enumerate() {
                self.edges.push(Edge::new(mid[a], mid[b]));
                inner[k] = self.edges.len() - 1;
                let first = half(self, e[k]).0;
                let second = half(self, e[(k + 2) % 3]).1;
                self.patch([first, inner[k], second], depth - 1);
            }
            self.patch(inner, depth - 1);
        }
        for id in e {
            self.edges[id].invert();
        }
    }
}

/// The unit sphere's vertices and triangles: the octahedron subdivided
/// `subdivisions` times, in WireX's order.
pub fn unit_sphere(subdivisions: usize) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let vertices = vec![
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.0, 0.0, -1.0),
    ];
    let edges = [
        (0, 1),
        (1, 2),
        (2, 0),
        (4, 0),
        (4, 5),
        (0, 5),
        (3, 4),
        (2, 4),
        (2, 3),
        (1, 3),
        (5, 1),
        (3, 5),
    ]
    .map(|(a, b)| Edge::new(a, b))
    .to_vec();
    let mut s = Sphere {
        vertices,
        edges,
        triangles: Vec::new(),
    };
    for face in [
        [0, 1, 2],
        [3, 2, 7],
        [6, 7, 8],
        [9, 8, 1],
        [0, 5, 10],
        [5, 3, 4],
        [4, 6, 11],
        [11, 9, 10],
    ] {
        s.patch(face, subdivisions);
    }
    (
        s.vertices.iter().map(|v| [v.x, v.y, v.z]).collect(),
        s.triangles,
    )
}

/// The distance from `center` along the unit direction `dir` at which
/// `feasible` changes, by bisection on `[0, options.search_max]` as in the
/// module doc, m.
pub fn ray_bisection<S>(
    state: &mut S,
    center: &Vector3<f64>,
    dir: &Vector3<f64>,
    options: &HullOptions,
    feasible: &(impl Fn(&mut S, &[f64; 3]) -> bool + ?Sized),
) -> f64 {
    let (mut lo, mut hi) = (0.0, options.search_max);
    let mut lambda = hi;
    while hi - lo > options.tol {
        let p = center + dir * lambda;
        if feasible(state, &[p.x, p.y, p.z]) {
            lo = lambda;
        } else {
            hi = lambda;
        }
        lambda = (lo + hi) / 2.0;
        if lambda == lo || lambda == hi {
            // No float lies between the ends: a `tol` below their spacing
            // (5e-324, say) ends here, after at most about 2100 tests.
            break;
        }
    }
    lambda
}

/// Volume and surface of the closed triangulated surface `triangles` over
/// `vertices`, m^3 and m^2: the sum of the signed volumes of the tetrahedra
/// (`center`, triangle) and of the triangles' areas.
pub fn volume_and_surface(
    center: &[f64; 3],
    vertices: &[[f64; 3]],
    triangles: &[[usize; 3]],
) -> (f64, f64) {
    let c = Vector3::from(*center);
    let (mut volume, mut surface) = (0.0, 0.0);
    for t in triangles {
        let a = Vector3::from(vertices[t[0]]) - c;
        let b = Vector3::from(vertices[t[1]]) - c;
        let d = Vector3::from(vertices[t[2]]) - c;
        volume += a.cross(&b).dot(&d) / 6.0;
        surface += 0.5 * (a - b).cross(&(a - d)).norm();
    }
    (volume, surface)
}

/// The hull of the poses where `feasible` holds, around `center`: rays in
/// parallel (rayon's current pool), each with a state made by `init` for
/// its thread (buffers of a feasibility test). The answer does not depend
/// on the thread count: every ray is bisected alone.
pub fn workspace_hull_with<S>(
    center: [f64; 3],
    options: &HullOptions,
    init: impl Fn() -> S + Sync + Send,
    feasible: impl Fn(&mut S, &[f64; 3]) -> bool + Sync + Send,
) -> Result<Hull> {
    options.validate()?;
    for (i, v) in center.iter().enumerate() {
        check_finite(&format!("center[{i}]"), *v)?;
    }
    let (unit, triangles) = unit_sphere(options.subdivisions);
    let c = Vector3::from(center);
    let vertices: Vec<[f64; 3]> = unit
        .par_iter()
        .map_init(&init, |state, u| {
            // WireX moves the sphere to the centre and takes the direction
            // from the centre to each moved vertex.
            let dir = ((Vector3::from(*u) + c) - c).normalize();
            let lambda = ray_bisection(state, &c, &dir, options, &feasible);
            let p = c + dir * lambda;
            [p.x, p.y, p.z]
        })
        .collect();
    let center_feasible = feasible(&mut init(), &center);
    let (volume, surface) = volume_and_surface(&center, &vertices, &triangles);
    Ok(Hull {
        center,
        center_feasible,
        vertices,
        triangles,
        volume,
        surface,
    })
}

/// [`workspace_hull_with`] for a feasibility test without state.
pub fn workspace_hull(
    center: [f64; 3],
    options: &HullOptions,
    feasible: impl Fn(&[f64; 3]) -> bool + Sync + Send,
) -> Result<Hull> {
    workspace_hull_with(center, options, || (), |_, p| feasible(p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_counts_and_closure() {
        for s in 0..=4 {
            let (v, t) = unit_sphere(s);
            assert_eq!(v.len(), 4usize.pow(s as u32) * 4 + 2);
            assert_eq!(t.len(), 8 * 4usize.pow(s as u32));
            // Closed and consistently oriented: every directed edge once,
            // its reverse once.
            let mut edges = std::collections::HashMap::new();
            for tri in &t {
                for k in 0..3 {
                    *edges.entry((tri[k], tri[(k + 1) % 3])).or_insert(0) += 1;
                }
            }
            for (&(a, b), &n) in &edges {
                assert_eq!(n, 1);
                assert_eq!(edges.get(&(b, a)), Some(&1));
            }
            for p in &v {
                assert!((Vector3::from(*p).norm() - 1.0).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn octahedron_region_is_exact() {
        // |x| + |y| + |z| <= R about c: every vertex lies on a face of the
        // region, so the hull is the octahedron, volume 4/3 R^3 and surface
        // 4 sqrt(3) R^2, up to the bisection's tolerance.
        let (c, r) = ([0.5, -0.2, 1.0], 1.5);
        let inside =
            |p: &[f64; 3]| (p[0] - c[0]).abs() + (p[1] - c[1]).abs() + (p[2] - c[2]).abs() <= r;
        for s in [0, 2, 3] {
            let options = HullOptions {
                subdivisions: s,
                tol: 1e-9,
                ..HullOptions::default()
            };
            let h = workspace_hull(c, &options, inside).unwrap();
            assert!(h.center_feasible);
            assert!(
                (h.volume - 4.0 / 3.0 * r.powi(3)).abs() < 1e-7,
                "{}",
                h.volume
            );
            assert!(
                (h.surface - 4.0 * 3f64.sqrt() * r * r).abs() < 1e-7,
                "{}",
                h.surface
            );
        }
    }

    #[test]
    fn ball_hull_converges_to_the_ball() {
        // The inscribed polyhedron's volume grows towards 4/3 pi R^3.
        let r = 0.8;
        let inside = |p: &[f64; 3]| p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= r * r;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let mut last = 0.0;
        for s in 1..=5 {
            let options = HullOptions {
                subdivisions: s,
                tol: 1e-10,
                ..HullOptions::default()
            };
            let h = workspace_hull([0.0; 3], &options, inside).unwrap();
            assert!(h.volume > last && h.volume < exact, "{s}: {}", h.volume);
            last = h.volume;
            for v in &h.vertices {
                assert!((Vector3::from(*v).norm() - r).abs() < 1e-9);
            }
        }
        assert!((exact - last) / exact < 2e-3, "{last} vs {exact}");
    }

    #[test]
    fn bisection_follows_wirex() {
        // Everything feasible: the first test at search_max ends it there.
        let opts = HullOptions::default();
        let l = ray_bisection(&mut (), &Vector3::zeros(), &Vector3::x(), &opts, &|_, _| {
            true
        });
        assert_eq!(l, 12.0);
        // Nothing feasible: the bracket shrinks to [0, tol], vertex at its
        // midpoint.
        let l = ray_bisection(&mut (), &Vector3::zeros(), &Vector3::x(), &opts, &|_, _| {
            false
        });
        assert!(l > 0.0 && l <= opts.tol);
    }

    #[test]
    fn a_tolerance_below_the_float_spacing_ends_at_adjacent_floats() {
        // The bracket cannot shrink below the spacing of the floats at the
        // boundary: the bisection stops there instead of looping forever.
        let opts = HullOptions {
            tol: 5e-324,
            ..HullOptions::default()
        };
        let mut tests = 0;
        let l = ray_bisection(
            &mut tests,
            &Vector3::zeros(),
            &Vector3::x(),
            &opts,
            &|n, p| {
                *n += 1;
                p[0] <= 1.0
            },
        );
        assert!((l - 1.0).abs() <= f64::EPSILON, "{l}");
        assert!(tests < 2200, "{tests} tests");
        let l = ray_bisection(&mut (), &Vector3::zeros(), &Vector3::x(), &opts, &|_, _| {
            false
        });
        assert!((0.0..=5e-324).contains(&l), "{l}");
    }

    #[test]
    fn bad_options_are_refused() {
        let inside = |_: &[f64; 3]| true;
        let bad = |o: HullOptions| {
            workspace_hull([0.0; 3], &o, inside)
                .unwrap_err()
                .to_string()
        };
        let d = HullOptions::default();
        assert!(bad(HullOptions {
            subdivisions: 9,
            ..d
        })
        .contains("subdivisions"));
        assert!(bad(HullOptions { tol: 0.0, ..d }).contains("tol"));
        assert!(bad(HullOptions {
            search_max: f64::NAN,
            ..d
        })
        .contains("search_max"));
        let e = workspace_hull([0.0, f64::INFINITY, 0.0], &d, inside).unwrap_err();
        assert!(e.to_string().contains("center[1]"));
    }
}
