//! Tip-over stability measures over the support polygon of the wheels on the road.
//!
//! The wheels touch the road straight below their corners' upper points, at the road's height.
//! Seen from above, the polygon of the supporting wheels (their convex hull, counter-clockwise)
//! has an edge per tip-over axis. What tips the machine over an edge is the net force `f_r` and
//! moment `n_r` on the system's centre of mass `c` from everything but the supports:
//! `f_r = M (g - c̈)` and `n_r = -L̇_G`, from the generated centre of mass, its acceleration
//! `c̈ = J_com qdd + J̇_com qd`, the total mass `M` and the angular momentum about the centre of
//! mass, `L̇_G = A_G qdd + Ȧ_G qd` (gravity has no moment about `c`). Being read from the
//! accelerations, they count every force from outside but gravity as a support: the wheels'
//! loads, and a wrench applied to the platform (a turn's traction, which acts at the road).
//!
//! Per edge, from corner point `p_i` to `p_{i+1}` with unit axis `â`:
//! - force-angle (Papadopoulos and Rey 1996): `l = (E - â âᵀ)(p_{i+1} - c)` is the normal from
//!   the centre of mass to the axis; `f* = (E - â âᵀ) f_r + l̂ × ((â âᵀ) n_r) / |l|` the force
//!   that tips about it; `θ = σ acos(f̂*·l̂)`, negative (`σ = -1`) when `f*` points outside the
//!   axis; the edge's measure is `θ |f_r|`, N rad;
//! - moment-height (after Moosavian and Alipour 2006, as read here): the moment about the axis
//!   of `f_r` and `n_r`, positive while it holds the machine on the ground,
//!   `M_a = -â · ((c - p_i) × f_r + n_r)`, over the system's moment of inertia about the axis,
//!   `I_a = âᵀ I_G â + M |l|²` (`I_G` the locked inertia about `c`): the angular acceleration,
//!   rad/s², with which the machine would be pressed onto (positive) or tipped over (negative)
//!   that edge; a higher centre of mass makes `I_a` larger and the margin smaller;
//! - the zero-moment point on the horizontal plane at the supports' mean height `z0`: where the
//!   moment of `f_r` and `n_r` has no horizontal part, `x = c_x - (n_ry + (c_z - z0) f_rx)/f_rz`,
//!   `y = c_y + (n_rx - (c_z - z0) f_ry)/f_rz`, and its signed distance to the nearest edge
//!   (positive inside the polygon).
//!
//! Every measure is zero when the machine is about to tip over an edge and negative past it.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use core::fmt;

use crate::Kinematics;

/// The measures at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stability<const R: usize> {
    /// The supporting corners around the polygon, counter-clockwise seen from above: the first
    /// `edges` entries; edge `k` runs from corner `polygon[k]` to `polygon[(k + 1) % edges]`.
    pub polygon: [usize; R],
    /// The number of edges (and corners) of the polygon, at least 3.
    pub edges: usize,
    /// Force-angle angle `θ` of each edge, rad.
    pub angle: [f64; R],
    /// Force-angle measure `θ |f_r|` of each edge, N rad.
    pub force_angle: [f64; R],
    /// Moment-height measure `M_a / I_a` of each edge, rad/s².
    pub moment_height: [f64; R],
    /// The zero-moment point `(x, y)` on the supports' plane, m; `None` when nothing presses the
    /// machine onto the road (`f_r` points up or sideways: it is falling freely or lifted).
    pub zmp: Option<[f64; 2]>,
    /// The zero-moment point's signed distance to the nearest edge, m, positive inside.
    pub zmp_margin: Option<f64>,
}

impl<const R: usize> Stability<R> {
    /// The smallest force-angle measure over the edges, N rad.
    pub fn force_angle_min(&self) -> f64 {
        min(&self.force_angle[..self.edges])
    }

    /// The smallest moment-height measure over the edges, rad/s².
    pub fn moment_height_min(&self) -> f64 {
        min(&self.moment_height[..self.edges])
    }

    /// The edge whose force-angle measure is the smallest: its two corners.
    pub fn weakest_edge(&self) -> (usize, usize) {
        let k = (0..self.edges)
            .min_by(|&a, &b| self.force_angle[a].total_cmp(&self.force_angle[b]))
            .unwrap_or(0);
        (self.polygon[k], self.polygon[(k + 1) % self.edges])
    }
}

fn min(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Why the measures are undefined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StabilityError {
    /// Fewer than three supporting wheels, or all of them on one line seen from above: there is
    /// no support polygon.
    NoPolygon {
        /// The supporting wheels.
        supporting: usize,
    },
}

impl fmt::Display for StabilityError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StabilityError::NoPolygon { supporting } => write!(
                f,
                "{supporting} wheels on the road, not spanning a polygon: the stability measures are undefined"
            ),
        }
    }
}

impl std::error::Error for StabilityError {}

/// The stability measures at `(q, qd, qdd)` over the corners `supporting` marks (those whose
/// wheels push on the road, such as `Simulator::corner_loads` > 0), with the road heights under
/// the corners.
pub fn stability<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    qdd: &[f64; N],
    road: &[f64; R],
    supporting: &[bool; R],
) -> Result<Stability<R>, StabilityError>
where
    M: Kinematics<N, R, F>,
{
    let terms = Terms::of::<M, F>(p, q, qd);
    let mut points = terms.points;
    for (point, height) in points.iter_mut().zip(road) {
        point[2] = *height;
    }
    let (polygon, edges) = support_polygon(&points, supporting)?;
    let wrench = NetWrench::of::<M, N, R, F>(p, qdd, &terms);
    let mut out = Stability {
        polygon,
        edges,
        angle: [0.0; R],
        force_angle: [0.0; R],
        moment_height: [0.0; R],
        zmp: None,
        zmp_margin: None,
    };
    for k in 0..edges {
        let from = points[polygon[k]];
        let to = points[polygon[(k + 1) % edges]];
        let edge = Edge::new(from, to, &wrench);
        out.angle[k] = edge.force_angle(&wrench);
        out.force_angle[k] = out.angle[k] * norm(wrench.force);
        out.moment_height[k] = edge.moment_height(&wrench);
    }
    let plane = (0..edges).map(|k| points[polygon[k]][2]).sum::<f64>() / edges as f64;
    if let Some(zmp) = wrench.zero_moment_point(plane) {
        out.zmp = Some(zmp);
        out.zmp_margin = Some(
            (0..edges)
                .map(|k| {
                    let (a, b) = (points[polygon[k]], points[polygon[(k + 1) % edges]]);
                    inside_distance(a, b, zmp)
                })
                .fold(f64::INFINITY, f64::min),
        );
    }
    Ok(out)
}

/// Everything but the supports, on the centre of mass.
struct NetWrench {
    centre: [f64; 3],
    force: [f64; 3],
    moment: [f64; 3],
    mass: f64,
    /// The locked inertia about the centre of mass, inertial axes.
    inertia: [[f64; 3]; 3],
}

/// The generated terms the measures are made of, at `(q, qd)`.
struct Terms<const N: usize, const R: usize> {
    com: [f64; 3],
    com_jacobian: [[f64; N]; 3],
    com_bias: [f64; 3],
    momentum_jacobian: [[f64; N]; 3],
    momentum_bias: [f64; 3],
    points: [[f64; 3]; R],
    gravity: [f64; 3],
    /// The platform's angular velocity per Euler rate, `J_b[3..6][3..6]`.
    euler: [[f64; 3]; 3],
}

impl<const N: usize, const R: usize> Terms<N, R> {
    fn of<M, const F: usize>(p: &M::Params, q: &[f64; N], qd: &[f64; N]) -> Self
    where
        M: Kinematics<N, R, F>,
    {
        let mut t = Terms {
            com: [0.0; 3],
            com_jacobian: [[0.0; N]; 3],
            com_bias: [0.0; 3],
            momentum_jacobian: [[0.0; N]; 3],
            momentum_bias: [0.0; 3],
            points: [[0.0; 3]; R],
            gravity: [0.0; 3],
            euler: [[0.0; 3]; 3],
        };
        M::balance_terms(
            p,
            q,
            qd,
            &mut t.com,
            &mut t.com_jacobian,
            &mut t.com_bias,
            &mut t.momentum_jacobian,
            &mut t.momentum_bias,
            &mut t.points,
            &mut t.gravity,
        );
        let mut jb = [[0.0; N]; 6];
        M::platform_jacobian(p, q, &mut jb);
        t.euler = core::array::from_fn(|i| core::array::from_fn(|j| jb[3 + i][3 + j]));
        t
    }
}

impl NetWrench {
    fn of<M, const N: usize, const R: usize, const F: usize>(
        p: &M::Params,
        qdd: &[f64; N],
        terms: &Terms<N, R>,
    ) -> NetWrench
    where
        M: Kinematics<N, R, F>,
    {
        let mass = M::total_mass(p);
        let dot = |row: &[f64; N]| row.iter().zip(qdd).map(|(a, b)| a * b).sum::<f64>();
        let force = core::array::from_fn(|i| {
            mass * (terms.gravity[i] - dot(&terms.com_jacobian[i]) - terms.com_bias[i])
        });
        let moment =
            core::array::from_fn(|i| -(dot(&terms.momentum_jacobian[i]) + terms.momentum_bias[i]));
        NetWrench {
            centre: terms.com,
            force,
            moment,
            mass,
            inertia: locked_inertia(&terms.momentum_jacobian, &terms.euler),
        }
    }

    /// Where the moment of the wrench about a point of the plane `z = plane` is vertical.
    fn zero_moment_point(&self, plane: f64) -> Option<[f64; 2]> {
        let [fx, fy, fz] = self.force;
        let [nx, ny, _] = self.moment;
        let [cx, cy, cz] = self.centre;
        let height = cz - plane;
        // Nothing presses the machine down: no point of the plane carries it.
        if fz >= 0.0 {
            return None;
        }
        Some([cx - (ny + height * fx) / fz, cy + (nx - height * fy) / fz])
    }
}

/// `I_G` from the angular momentum's Jacobian: turning the platform with the arms locked at
/// angular velocity `ω = E ė` (its Euler rates `ė`) gives `L_G = I_G ω`, so
/// `I_G = A_G[:, 3..6] E⁻¹`.
fn locked_inertia<const N: usize>(
    momentum: &[[f64; N]; 3],
    euler: &[[f64; 3]; 3],
) -> [[f64; 3]; 3] {
    let a: [[f64; 3]; 3] = core::array::from_fn(|i| core::array::from_fn(|j| momentum[i][3 + j]));
    let inverse = inverse3(euler);
    core::array::from_fn(|i| {
        core::array::from_fn(|j| (0..3).map(|k| a[i][k] * inverse[k][j]).sum())
    })
}

fn inverse3(m: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let cofactor = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let det: f64 = (0..3).map(|j| m[0][j] * cofactor(0, j)).sum();
    core::array::from_fn(|i| core::array::from_fn(|j| cofactor(j, i) / det))
}

/// One tip-over axis and the normal to it from the centre of mass.
struct Edge {
    from: [f64; 3],
    axis: [f64; 3],
    normal: [f64; 3],
}

impl Edge {
    fn new(from: [f64; 3], to: [f64; 3], wrench: &NetWrench) -> Edge {
        let axis = unit(sub(to, from));
        let normal = reject(sub(to, wrench.centre), axis);
        Edge { from, axis, normal }
    }

    fn force_angle(&self, w: &NetWrench) -> f64 {
        let length = norm(self.normal);
        let normal = unit(self.normal);
        let along = dot(w.moment, self.axis);
        let couple = cross(normal, scale(self.axis, along / length));
        let tipping = unit(add(reject(w.force, self.axis), couple));
        // acos(f̂*·l̂), as atan2 to keep its precision near zero, where the margin matters.
        let turned = cross(tipping, normal);
        let angle = norm(turned).atan2(dot(tipping, normal));
        if dot(turned, self.axis) < 0.0 {
            angle
        } else {
            -angle
        }
    }

    fn moment_height(&self, w: &NetWrench) -> f64 {
        let arm = sub(w.centre, self.from);
        let moment = -dot(self.axis, add(cross(arm, w.force), w.moment));
        let spin = dot(self.axis, mat_vec(&w.inertia, self.axis));
        let inertia = spin + w.mass * dot(self.normal, self.normal);
        moment / inertia
    }
}

/// The supporting corners' convex hull seen from above, counter-clockwise (gift wrapping: a
/// handful of points).
fn support_polygon<const R: usize>(
    points: &[[f64; 3]; R],
    supporting: &[bool; R],
) -> Result<([usize; R], usize), StabilityError> {
    let count = supporting.iter().filter(|&&s| s).count();
    let none = StabilityError::NoPolygon { supporting: count };
    let candidates = || (0..R).filter(|&i| supporting[i]);
    // The leftmost point (lowest y among equals) is on the hull.
    let start = candidates()
        .min_by(|&a, &b| {
            (points[a][0], points[a][1])
                .partial_cmp(&(points[b][0], points[b][1]))
                .unwrap_or(core::cmp::Ordering::Equal)
        })
        .ok_or(none)?;
    let mut polygon = [0; R];
    let mut edges = 0;
    let mut current = start;
    loop {
        if edges == R {
            return Err(none);
        }
        polygon[edges] = current;
        edges += 1;
        // The next hull point: every other candidate lies to its left (counter-clockwise).
        let mut next = None::<usize>;
        for c in candidates().filter(|&c| c != current) {
            next = Some(match next {
                None => c,
                Some(n) => {
                    let turn = turn(points[current], points[n], points[c]);
                    let farther = distance2(points[current], points[c])
                        > distance2(points[current], points[n]);
                    if turn < 0.0 || turn == 0.0 && farther {
                        c
                    } else {
                        n
                    }
                }
            });
        }
        match next {
            Some(n) if n != start => current = n,
            _ => break,
        }
    }
    let area: f64 = (0..edges)
        .map(|k| {
            turn(
                [0.0; 3],
                points[polygon[k]],
                points[polygon[(k + 1) % edges]],
            )
        })
        .sum();
    if edges < 3 || area.abs() < 1e-12 {
        return Err(none);
    }
    Ok((polygon, edges))
}

/// `(b - a) × (c - a)` seen from above: positive when `c` is left of `a → b`.
fn turn(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

fn distance2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)
}

/// The distance of `point` from the line `a → b` seen from above, positive on its left.
fn inside_distance(a: [f64; 3], b: [f64; 3], point: [f64; 2]) -> f64 {
    let length = distance2(a, b).sqrt();
    turn(a, b, [point[0], point[1], 0.0]) / length
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| a[i] - b[i])
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| a[i] + b[i])
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    a.map(|x| x * s)
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

fn unit(a: [f64; 3]) -> [f64; 3] {
    scale(a, 1.0 / norm(a))
}

/// `a` without its part along the unit vector `u`.
fn reject(a: [f64; 3], u: [f64; 3]) -> [f64; 3] {
    sub(a, scale(u, dot(a, u)))
}

fn mat_vec(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| dot(m[i], v))
}
