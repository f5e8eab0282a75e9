//! Spherical obstacles and their coupling term on the 3-D position DMP.
//!
//! # Why four parts
//!
//! A coupling term alone cannot *guarantee* clearance: Hoffmann et al. 2009's steering term
//! vanishes for an obstacle dead ahead (φ = 0) and is a heuristic gain elsewhere; potential
//! fields have local minima; and velocity-proportional terms cannot hold off the DMP's own
//! spring once the point has slowed down. The issue asks that no streamed setpoint ever lies
//! inside an obstacle, so the avoidance here is
//!
//! 0. **modulation** of the DMP's own acceleration a (after Khansari-Zadeh & Billard 2012's
//!    modulation of first-order systems): its inward normal part a·n < 0 is cancelled by the
//!    factor w(δ) below (fully at the safe sphere, obstacles taken in turn so overlapping ones
//!    do not cancel twice), which adds no equilibrium off the sphere; on the sphere a nearly
//!    radial pull is redirected tangentially by ½ w⁸ |a·n| so it slides around;
//! 1. **steering** (Hoffmann, Pastor, Park & Schaal 2009, "Biologically-inspired dynamical
//!    systems for movement generation: automatic real-time goal adaptation and obstacle
//!    avoidance", ICRA): p = γ R(r, π/2) ẋ φ e^{−βφ} turns the velocity away from the obstacle
//!    about r = (o − x) × ẋ, φ the angle between o − x and ẋ. Two changes for spheres:
//!    the angular profile is e^{−βφ} instead of φ e^{−βφ} (so a head-on approach, φ = 0, is
//!    steered too), and the term is faded in by w(δ) = (1 − δ/ρ)² over the clearance δ to the
//!    safe sphere (radius + margin) within the influence distance ρ (the original acts on point
//!    obstacles at any distance). Head-on, where r = 0, the steering direction is ẋ × e_z (or
//!    ẋ × e_x for vertical motion): deterministic, not noise-driven;
//! 2. **braking** along the outward normal n, a dynamic-potential-like term that acts only
//!    while approaching (u = −ẋ·n > 0): k_b w(δ) u²/(2δ), k_b > 1 times the deceleration that
//!    stops the approach exactly at the safe sphere, capped at u/dt per step. Steering and
//!    braking are ∝ |ẋ| and the modulation ∝ the DMP's acceleration, so all vanish at rest at
//!    the goal and the goal is still reached exactly (no static potential, no offset);
//! 3. a **last-resort projection** after each step: a state inside radius + margin is moved
//!    radially onto that sphere and its inward velocity removed (an inelastic frictionless
//!    contact). It guarantees every generated setpoint is at least `margin_m` outside every
//!    obstacle (up to overlapping obstacles enclosing the point, reported by a negative
//!    clearance) whatever the gains and even when an obstacle is moved onto the arm; the
//!    coupling normally keeps it from acting (the tests count its steps).
//!
//! The sum enters the transformation system as an acceleration a_c added to ẍ
//! ([`CartesianDmp::step_coupled`]), i.e. τ_s v̇ = d1(x_g − x) − d2 v − d1(x_g − x_0)s + d1 f(s)
//! + τ_s² a_c.
//!
//! [`Obstacles`] has a fixed capacity chosen at construction, so adding, moving and stepping
//! allocate nothing.

use std::fmt;

use nalgebra::Vector3;

use crate::dmp::{CartesianDmp, CartesianState, positive};
use crate::error::MotionError;

/// Largest capacity of an [`Obstacles`] set.
pub const MAX_OBSTACLES: usize = 256;

/// A spherical obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Caller-chosen identifier, unique in its set.
    pub id: u32,
    /// Centre (m, the DMP's frame).
    pub centre_m: [f64; 3],
    /// Radius (m, > 0).
    pub radius_m: f64,
}

impl Obstacle {
    fn validate(&self) -> Result<(), MotionError> {
        if let Some(c) = self.centre_m.iter().find(|c| !c.is_finite()) {
            return Err(MotionError::InvalidParam {
                field: "obstacle centre_m",
                value: *c,
                allowed: "finite",
            });
        }
        positive("obstacle radius_m", self.radius_m)
    }

    fn centre(&self) -> Vector3<f64> {
        Vector3::from(self.centre_m)
    }
}

/// A set of obstacles with a fixed capacity.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacles {
    items: Vec<Obstacle>,
    capacity: usize,
}

fn unknown(id: u32) -> MotionError {
    MotionError::InvalidParam {
        field: "obstacle id",
        value: id as f64,
        allowed: "the id of an obstacle in the set",
    }
}

impl Obstacles {
    /// An empty set for at most `capacity` (≤ [`MAX_OBSTACLES`]) obstacles.
    pub fn with_capacity(capacity: usize) -> Result<Self, MotionError> {
        if capacity > MAX_OBSTACLES {
            return Err(MotionError::InvalidParam {
                field: "obstacle capacity",
                value: capacity as f64,
                allowed: "at most 256",
            });
        }
        Ok(Self {
            items: Vec::with_capacity(capacity),
            capacity,
        })
    }

    /// Capacity given at construction.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The obstacles in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = &Obstacle> {
        self.items.iter()
    }

    /// The obstacle with `id`.
    pub fn get(&self, id: u32) -> Option<&Obstacle> {
        self.items.iter().find(|o| o.id == id)
    }

    /// Adds an obstacle (error on a duplicate id, a full set, a non-finite centre or a
    /// non-positive radius).
    pub fn add(&mut self, obstacle: Obstacle) -> Result<(), MotionError> {
        obstacle.validate()?;
        if self.get(obstacle.id).is_some() {
            return Err(MotionError::InvalidParam {
                field: "obstacle id",
                value: obstacle.id as f64,
                allowed: "an id not yet in the set",
            });
        }
        if self.items.len() >= self.capacity {
            return Err(MotionError::InvalidParam {
                field: "obstacles",
                value: self.capacity as f64,
                allowed: "at most the capacity given at construction",
            });
        }
        self.items.push(obstacle);
        Ok(())
    }

    /// Moves and/or resizes obstacle `id` (mid-motion is fine).
    pub fn update(
        &mut self,
        id: u32,
        centre_m: [f64; 3],
        radius_m: f64,
    ) -> Result<(), MotionError> {
        let new = Obstacle {
            id,
            centre_m,
            radius_m,
        };
        new.validate()?;
        let o = self
            .items
            .iter_mut()
            .find(|o| o.id == id)
            .ok_or(unknown(id))?;
        *o = new;
        Ok(())
    }

    /// Removes obstacle `id` and returns it.
    pub fn remove(&mut self, id: u32) -> Result<Obstacle, MotionError> {
        let i = self
            .items
            .iter()
            .position(|o| o.id == id)
            .ok_or(unknown(id))?;
        Ok(self.items.remove(i))
    }

    /// Removes every obstacle.
    pub fn clear(&mut self) {
        self.items.clear();
    }

    /// Smallest distance from `p_m` to an obstacle's surface (negative inside) and that
    /// obstacle's id; `None` for an empty set.
    pub fn clearance_m(&self, p_m: &[f64; 3]) -> Option<(u32, f64)> {
        let p = Vector3::from(*p_m);
        self.items
            .iter()
            .map(|o| (o.id, (p - o.centre()).norm() - o.radius_m))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// The first obstacle whose sphere grown by `margin_m` contains `goal_m`: such a goal cannot
    /// be reached without entering it (the caller refuses it with [`GoalConflict`]'s message).
    pub fn goal_conflict(&self, goal_m: &[f64; 3], margin_m: f64) -> Option<GoalConflict> {
        let g = Vector3::from(*goal_m);
        if !(g.iter().all(|v| v.is_finite()) && margin_m.is_finite()) {
            // Never report a non-finite goal as reachable.
            return Some(GoalConflict {
                id: self.items.first().map_or(0, |o| o.id),
                goal_m: *goal_m,
                distance_m: f64::NAN,
                radius_m: self.items.first().map_or(0.0, |o| o.radius_m),
                margin_m,
            });
        }
        self.items.iter().find_map(|o| {
            let d = (g - o.centre()).norm();
            (d < o.radius_m + margin_m.max(0.0)).then_some(GoalConflict {
                id: o.id,
                goal_m: *goal_m,
                distance_m: d,
                radius_m: o.radius_m,
                margin_m,
            })
        })
    }
}

/// Why a goal is refused: it lies within an obstacle's radius plus margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalConflict {
    /// The obstacle.
    pub id: u32,
    /// The goal (m).
    pub goal_m: [f64; 3],
    /// Distance from the goal to the obstacle's centre (m; NaN for a non-finite goal or margin).
    pub distance_m: f64,
    /// The obstacle's radius (m).
    pub radius_m: f64,
    /// The margin required outside the radius (m).
    pub margin_m: f64,
}

impl fmt::Display for GoalConflict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.goal_m;
        write!(
            f,
            "goal ({x:.4}, {y:.4}, {z:.4}) m is {:.4} m from the centre of obstacle {} \
             (radius {:.4} m + margin {:.4} m): unreachable",
            self.distance_m, self.id, self.radius_m, self.margin_m
        )
    }
}

/// Gains of the avoidance (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidanceParams {
    /// Clearance kept outside each radius by the projection and required of a goal (m).
    pub margin_m: f64,
    /// Influence distance ρ beyond radius + margin where the coupling fades to 0 (m).
    pub influence_m: f64,
    /// Steering gain γ (1/s).
    pub steer_gain_1_s: f64,
    /// Angular decay β of the steering profile e^{−βφ} (1/rad).
    pub steer_beta_1_rad: f64,
    /// Braking factor k_b (≥ 1 stops the approach at the safe sphere).
    pub brake_gain: f64,
    /// Cap on the total coupling acceleration (m/s²).
    pub max_accel_m_s2: f64,
}

impl Default for AvoidanceParams {
    /// margin 5 mm, influence 10 cm, γ = 200 /s, β = 20/π (Hoffmann et al. 2009), k_b = 2,
    /// cap 100 m/s²: strong enough that the coupling alone keeps a path off the margin, so the
    /// last-resort projection stays a last resort.
    fn default() -> Self {
        Self {
            margin_m: 0.005,
            influence_m: 0.10,
            steer_gain_1_s: 200.0,
            steer_beta_1_rad: 20.0 / std::f64::consts::PI,
            brake_gain: 2.0,
            max_accel_m_s2: 100.0,
        }
    }
}

impl AvoidanceParams {
    /// Checks every field, naming the first one out of range.
    pub fn validate(&self) -> Result<(), MotionError> {
        let check = |field: &'static str, v: f64, ok: bool, allowed: &'static str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(MotionError::InvalidParam {
                    field,
                    value: v,
                    allowed,
                })
            }
        };
        check(
            "margin_m",
            self.margin_m,
            self.margin_m >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "influence_m",
            self.influence_m,
            self.influence_m > 0.0,
            "finite and > 0",
        )?;
        check(
            "steer_gain_1_s",
            self.steer_gain_1_s,
            self.steer_gain_1_s >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "steer_beta_1_rad",
            self.steer_beta_1_rad,
            self.steer_beta_1_rad >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "brake_gain",
            self.brake_gain,
            self.brake_gain >= 0.0,
            "finite and >= 0",
        )?;
        check(
            "max_accel_m_s2",
            self.max_accel_m_s2,
            self.max_accel_m_s2 > 0.0,
            "finite and > 0",
        )
    }
}

/// Smallest clearance to the safe sphere used in the braking denominator (m).
const MIN_GAP_M: f64 = 1e-4;

/// The coupling acceleration (m/s²) of every obstacle on a point at `x_m` moving at `v_m_s`
/// whose DMP acceleration without coupling is `a_nominal_m_s2`, for a step of `dt_s`
/// (modulation, steering and braking, see the module doc; capped at `max_accel_m_s2`).
/// Allocation-free; 0 outside every influence zone and at rest at the goal.
pub fn coupling_m_s2(
    obstacles: &Obstacles,
    params: &AvoidanceParams,
    x_m: &[f64; 3],
    v_m_s: &[f64; 3],
    a_nominal_m_s2: &[f64; 3],
    dt_s: f64,
) -> [f64; 3] {
    let (x, v, a_nom) = (
        Vector3::from(*x_m),
        Vector3::from(*v_m_s),
        Vector3::from(*a_nominal_m_s2),
    );
    if !(x
        .iter()
        .chain(v.iter())
        .chain(a_nom.iter())
        .all(|c| c.is_finite()))
    {
        return [0.0; 3];
    }
    let speed = v.norm();
    let vh = if speed > 1e-9 {
        v / speed
    } else {
        Vector3::zeros()
    };
    let rho = params.influence_m;
    let mut a = Vector3::zeros();
    let mut a_mod = a_nom;
    for o in obstacles.iter() {
        let y = x - o.centre();
        let d = y.norm();
        if d < 1e-12 {
            continue;
        }
        let gap = d - (o.radius_m + params.margin_m);
        if gap >= rho {
            continue;
        }
        let w = (1.0 - gap.max(0.0) / rho).powi(2);
        let n = y / d;
        // Modulation (as Khansari-Zadeh & Billard 2012 do for first-order systems): the inward
        // part of the DMP's own acceleration is cancelled by the factor w, fully at the safe
        // sphere, which creates no equilibrium off the sphere. On the sphere only a pull
        // straight through the centre would rest, so a nearly radial pull is redirected
        // tangentially there (w⁸: negligible away from the surface, e.g. near a goal).
        // Obstacles are taken in turn on the already modulated acceleration, so overlapping
        // ones do not cancel the same pull twice.
        let a_in = a_mod.dot(&n);
        if a_in < 0.0 {
            let t = a_mod - n * a_in;
            let radial = (1.0 - t.norm() / (0.2 * -a_in)).max(0.0);
            let dir = if t.norm() > 1e-12 {
                t.normalize()
            } else {
                fallback_tangent(&n)
            };
            a_mod += (n * w + dir * (0.5 * radial * w.powi(8))) * -a_in;
        }
        if speed <= 1e-9 {
            continue;
        }
        // Steering: φ is the angle between the direction to the obstacle (−n) and ẋ.
        let cos_phi = (-n.dot(&vh)).clamp(-1.0, 1.0);
        if cos_phi > 0.0 {
            let phi = cos_phi.acos();
            // R(r, π/2) ẋ with r = (o − x) × ẋ is |ẋ| times the unit part of y ⟂ ẋ.
            let mut perp = y - vh * y.dot(&vh);
            if perp.norm() < 1e-6 * d {
                perp = fallback_tangent(&vh);
            }
            let mag = params.steer_gain_1_s * speed * w * (-params.steer_beta_1_rad * phi).exp();
            a += perp.normalize() * mag;
        }
        // Braking while approaching.
        let u = -v.dot(&n);
        if u > 0.0 {
            let brake = params.brake_gain * w * u * u / (2.0 * gap.max(MIN_GAP_M));
            a += n * brake.min(u / dt_s.max(1e-9));
        }
    }
    a += a_mod - a_nom;
    let m = a.norm();
    if m > params.max_accel_m_s2 {
        a *= params.max_accel_m_s2 / m;
    }
    if a.iter().all(|c| c.is_finite()) {
        a.into()
    } else {
        [0.0; 3]
    }
}

/// A unit vector perpendicular to the unit vector `u`: u × e_z, or u × e_x when u is nearly
/// vertical (deterministic, so a head-on approach is always steered the same way).
fn fallback_tangent(u: &Vector3<f64>) -> Vector3<f64> {
    let p = u.cross(&Vector3::z());
    if p.norm() >= 0.1 {
        p.normalize()
    } else {
        u.cross(&Vector3::x()).normalize()
    }
}

/// One avoided step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AvoidedStep {
    /// The DMP's state after the step (and the projection).
    pub state: CartesianState<3>,
    /// The coupling applied over the step (m/s²).
    pub coupling_m_s2: [f64; 3],
    /// Whether the last-resort projection moved the state.
    pub projected: bool,
    /// Smallest distance from the new position to an obstacle surface (m; +∞ without
    /// obstacles). Negative only when overlapping obstacles enclose the point: do not stream it.
    pub clearance_m: f64,
    /// The nearest obstacle.
    pub nearest: Option<u32>,
}

/// Passes of the projection over all obstacles (overlapping obstacles may push back and forth).
const PROJECTION_PASSES: usize = 4;

/// Steps `dmp` by `dt_s` with the obstacles' coupling term and the last-resort projection
/// (allocation-free).
pub fn step_avoiding(
    dmp: &mut CartesianDmp<3>,
    obstacles: &Obstacles,
    params: &AvoidanceParams,
    dt_s: f64,
) -> Result<AvoidedStep, MotionError> {
    params.validate()?;
    let st = dmp.state();
    // The DMP's own acceleration: the reported one minus the last step's coupling.
    let a_nom: [f64; 3] =
        std::array::from_fn(|i| st.acceleration[i] - dmp.axes()[i].coupling_m_s2());
    let c = coupling_m_s2(
        obstacles,
        params,
        &st.position.into(),
        &st.velocity.into(),
        &a_nom,
        dt_s,
    );
    let st = dmp.step_coupled(dt_s, &c)?;
    let (mut x, mut v) = (st.position, st.velocity);
    let mut projected = false;
    for _ in 0..PROJECTION_PASSES {
        let mut moved = false;
        for o in obstacles.iter() {
            let safe = o.radius_m + params.margin_m;
            let y = x - o.centre();
            let d = y.norm();
            if d >= safe {
                continue;
            }
            // Outward normal; at the very centre, against the velocity (or up).
            let n = if d > 1e-12 {
                y / d
            } else if v.norm() > 1e-12 {
                -v.normalize()
            } else {
                Vector3::z()
            };
            x = o.centre() + n * safe;
            let vn = v.dot(&n);
            if vn < 0.0 {
                v -= n * vn;
            }
            moved = true;
        }
        projected |= moved;
        if !moved {
            break;
        }
    }
    if projected {
        dmp.set_state(&x, &v);
    }
    let nearest = obstacles.clearance_m(&x.into());
    Ok(AvoidedStep {
        state: if projected { dmp.state() } else { st },
        coupling_m_s2: c,
        projected,
        clearance_m: nearest.map_or(f64::INFINITY, |(_, c)| c),
        nearest: nearest.map(|(id, _)| id),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dmp::{DmpParams, fit_weights, forcing_targets};
    use lfd_prng::SplitMix64;
    use nalgebra::SVector;

    const START: [f64; 3] = [0.60, 0.45, 0.10];
    const GOAL: [f64; 3] = [0.75, 0.15, 0.20];

    fn min_jerk(u: f64) -> f64 {
        let t = u.clamp(0.0, 1.0);
        t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
    }

    /// A DMP learned (eq. 6 + least squares) from one 1 s demonstration: a minimum-jerk line
    /// from START to GOAL, bent sideways by `bend_m`·sin(π·mj(u)) when `bend_m` ≠ 0.
    fn learned(bend_m: f64) -> CartesianDmp<3> {
        let p = DmpParams {
            n_basis: 20,
            ..DmpParams::default()
        };
        let (a, b) = (Vector3::from(START), Vector3::from(GOAL));
        let side = (b - a).cross(&Vector3::z()).normalize();
        let pts: Vec<Vector3<f64>> = (0..=100)
            .map(|k| {
                let m = min_jerk(k as f64 / 100.0);
                a + (b - a) * m + side * bend_m * (std::f64::consts::PI * m).sin()
            })
            .collect();
        let w: [Vec<f64>; 3] = std::array::from_fn(|j| {
            let x: Vec<f64> = pts.iter().map(|p| p[j]).collect();
            let t = forcing_targets(&p, &x, 0.01).unwrap();
            fit_weights(&p, &t.s, &t.f).unwrap()
        });
        let mut d = CartesianDmp::<3>::new(p, &w).unwrap();
        d.reset(&SVector::from(START), &SVector::from(GOAL))
            .unwrap();
        d
    }

    fn nominal(dmp: &CartesianDmp<3>) -> Vec<[f64; 3]> {
        let mut d = dmp.clone();
        (0..1000)
            .map(|_| d.step(1e-3).unwrap().position.into())
            .collect()
    }

    struct Run {
        /// min over steps and obstacles of (distance to centre − radius).
        min_clearance_m: f64,
        goal_error_m: f64,
        projected_steps: usize,
        /// max |Δẋ| per 1 ms step.
        max_dv_m_s: f64,
        max_coupling_m_s2: f64,
    }

    fn run(
        dmp: &mut CartesianDmp<3>,
        obstacles: &mut Obstacles,
        duration_s: f64,
        mut at_step: impl FnMut(usize, &mut CartesianDmp<3>, &mut Obstacles),
    ) -> Run {
        let params = AvoidanceParams::default();
        let mut r = Run {
            min_clearance_m: f64::INFINITY,
            goal_error_m: 0.0,
            projected_steps: 0,
            max_dv_m_s: 0.0,
            max_coupling_m_s2: 0.0,
        };
        let mut v_prev = dmp.state().velocity;
        for k in 0..(duration_s / 1e-3).round() as usize {
            at_step(k, dmp, obstacles);
            let st = step_avoiding(dmp, obstacles, &params, 1e-3).unwrap();
            r.min_clearance_m = r.min_clearance_m.min(st.clearance_m);
            r.projected_steps += st.projected as usize;
            r.max_dv_m_s = r.max_dv_m_s.max((st.state.velocity - v_prev).norm());
            r.max_coupling_m_s2 = r
                .max_coupling_m_s2
                .max(Vector3::from(st.coupling_m_s2).norm());
            v_prev = st.state.velocity;
        }
        r.goal_error_m = (dmp.state().position - dmp.goal()).norm();
        r
    }

    #[test]
    fn random_obstacles_on_the_path_are_avoided_and_the_goal_reached() {
        let mut rng = SplitMix64::new(31);
        let margin = AvoidanceParams::default().margin_m;
        for (name, bend) in [("straight", 0.0), ("curved", 0.08)] {
            let base = learned(bend);
            let path = nominal(&base);
            let (mut worst_excess, mut worst_goal, mut projected, mut trials) =
                (f64::INFINITY, 0.0f64, 0, 0);
            let (mut dv, mut acc) = (0.0f64, 0.0f64);
            while trials < 40 {
                let mut obs = Obstacles::with_capacity(3).unwrap();
                for id in 0..1 + (rng.next_u64() % 3) as u32 {
                    let k = 100 + (rng.next_u64() % 800) as usize;
                    let r = rng.uniform(0.02, 0.08);
                    let o = Obstacle {
                        id,
                        centre_m: path[k],
                        radius_m: r,
                    };
                    // Start and goal must stay outside (else the goal is refused, tested below).
                    let clear = |p: [f64; 3]| {
                        (Vector3::from(p) - Vector3::from(o.centre_m)).norm() > r + margin + 0.01
                    };
                    if clear(START) && clear(GOAL) {
                        obs.add(o).unwrap();
                    }
                }
                if obs.is_empty() {
                    continue;
                }
                trials += 1;
                let mut d = base.clone();
                let res = run(&mut d, &mut obs, 3.0, |_, _, _| {});
                // Clearance relative to each obstacle's own radius.
                worst_excess = worst_excess.min(res.min_clearance_m);
                worst_goal = worst_goal.max(res.goal_error_m);
                projected += res.projected_steps;
                dv = dv.max(res.max_dv_m_s);
                acc = acc.max(res.max_coupling_m_s2);
            }
            println!(
                "{name}: 40 random sets of 1-3 obstacles (r 2-8 cm) on the path: min clearance \
                 beyond the radius {:.2} mm, worst goal error {:.2e} m, projected steps {projected} \
                 of 120000, max |Δẋ| per step {:.1} mm/s, max coupling {acc:.1} m/s²",
                worst_excess * 1e3,
                worst_goal,
                dv * 1e3
            );
            assert!(worst_excess >= 0.0 && worst_goal <= 1e-3);
        }
    }

    #[test]
    fn five_cm_obstacle_on_the_demonstrated_path() {
        for (name, bend) in [("straight", 0.0), ("curved", 0.08)] {
            let base = learned(bend);
            let path = nominal(&base);
            // Where the demonstrated path is fastest, dead ahead.
            let mut obs = Obstacles::with_capacity(1).unwrap();
            obs.add(Obstacle {
                id: 7,
                centre_m: path[500],
                radius_m: 0.05,
            })
            .unwrap();
            let mut d = base.clone();
            let res = run(&mut d, &mut obs, 3.0, |_, _, _| {});
            println!(
                "{name}: r = 5 cm at the path's midpoint: min distance to centre {:.2} mm, goal \
                 error {:.2e} m, projected steps {}",
                (res.min_clearance_m + 0.05) * 1e3,
                res.goal_error_m,
                res.projected_steps
            );
            assert!(res.min_clearance_m + 0.05 >= 0.05 && res.goal_error_m <= 1e-3);
        }
    }

    #[test]
    fn obstacle_moved_and_resized_mid_motion() {
        let base = learned(0.0);
        let path = nominal(&base);
        let mut obs = Obstacles::with_capacity(2).unwrap();
        obs.add(Obstacle {
            id: 1,
            centre_m: [0.2, 0.2, 0.9],
            radius_m: 0.03,
        })
        .unwrap();
        let mut d = base.clone();
        let mut jump_clear = f64::NAN;
        let res = run(&mut d, &mut obs, 3.0, |k, d, obs| {
            if k == 200 {
                // Onto the path ahead, larger.
                obs.update(1, path[600], 0.06).unwrap();
            }
            if k == 400 {
                // Onto the current setpoint: the projection must push it out at once.
                let here: [f64; 3] = d.state().position.into();
                let c = [here[0] + 0.01, here[1], here[2]];
                obs.add(Obstacle {
                    id: 2,
                    centre_m: c,
                    radius_m: 0.03,
                })
                .unwrap();
                let params = AvoidanceParams::default();
                let st = step_avoiding(d, obs, &params, 1e-3).unwrap();
                jump_clear = st.clearance_m;
                assert!(st.projected);
            }
        });
        println!(
            "moved mid-motion: min clearance {:.2} mm, clearance right after an obstacle appeared \
             on the setpoint {:.2} mm, goal error {:.2e} m, projected steps {}",
            res.min_clearance_m * 1e3,
            jump_clear * 1e3,
            res.goal_error_m,
            res.projected_steps
        );
        assert!(res.min_clearance_m >= 0.0 && jump_clear >= 0.005 - 1e-12);
        assert!(res.goal_error_m <= 1e-3);
    }

    #[test]
    fn doubled_tau_and_new_goal_with_an_obstacle() {
        let mut d = learned(0.05);
        d.set_tau_s(2.0).unwrap();
        let goal = [0.70, 0.05, 0.25];
        d.set_goal(&SVector::from(goal)).unwrap();
        let path = nominal(&d);
        let mut obs = Obstacles::with_capacity(1).unwrap();
        obs.add(Obstacle {
            id: 3,
            centre_m: path[600],
            radius_m: 0.05,
        })
        .unwrap();
        assert!(obs.goal_conflict(&goal, 0.005).is_none());
        let res = run(&mut d, &mut obs, 6.0, |_, _, _| {});
        println!(
            "tau x2, new goal, r = 5 cm on the way: min clearance {:.2} mm, goal error {:.2e} m",
            res.min_clearance_m * 1e3,
            res.goal_error_m
        );
        assert!(res.min_clearance_m >= 0.0 && res.goal_error_m <= 1e-3);
    }

    #[test]
    fn goal_inside_an_obstacle_is_reported() {
        let mut obs = Obstacles::with_capacity(2).unwrap();
        obs.add(Obstacle {
            id: 4,
            centre_m: [0.7, 0.2, 0.2],
            radius_m: 0.05,
        })
        .unwrap();
        let c = obs.goal_conflict(&[0.72, 0.2, 0.2], 0.005).unwrap();
        assert_eq!(c.id, 4);
        let msg = c.to_string();
        println!("refusal: {msg}");
        assert!(
            msg.contains("obstacle 4") && msg.contains("unreachable"),
            "{msg}"
        );
        // Within the margin only: still refused; beyond it: fine.
        assert!(obs.goal_conflict(&[0.753, 0.2, 0.2], 0.005).is_some());
        assert!(obs.goal_conflict(&[0.756, 0.2, 0.2], 0.005).is_none());
        assert!(obs.goal_conflict(&[f64::NAN, 0.2, 0.2], 0.005).is_some());
    }

    #[test]
    fn set_management_errors() {
        let mut obs = Obstacles::with_capacity(1).unwrap();
        let o = Obstacle {
            id: 1,
            centre_m: [0.0; 3],
            radius_m: 0.1,
        };
        obs.add(o).unwrap();
        assert!(obs.add(o).unwrap_err().to_string().contains("not yet"));
        assert!(
            obs.add(Obstacle { id: 2, ..o })
                .unwrap_err()
                .to_string()
                .contains("capacity")
        );
        assert!(
            obs.update(9, [0.0; 3], 0.1)
                .unwrap_err()
                .to_string()
                .contains("obstacle id")
        );
        assert!(
            obs.update(1, [0.0; 3], 0.0)
                .unwrap_err()
                .to_string()
                .contains("radius_m")
        );
        assert!(
            obs.update(1, [f64::NAN, 0.0, 0.0], 0.1)
                .unwrap_err()
                .to_string()
                .contains("centre_m")
        );
        assert!(
            obs.update(1, [0.0; 3], -1.0).is_err()
                && obs.update(1, [0.0; 3], f64::INFINITY).is_err()
        );
        obs.update(1, [1.0, 0.0, 0.0], 0.2).unwrap();
        assert_eq!(obs.get(1).unwrap().radius_m, 0.2);
        assert_eq!(obs.clearance_m(&[0.0; 3]), Some((1, 0.8)));
        assert_eq!(obs.remove(1).unwrap().id, 1);
        assert!(obs.remove(1).is_err() && obs.is_empty());
        assert!(Obstacles::with_capacity(MAX_OBSTACLES + 1).is_err());
        // Pushing within the capacity never reallocates (the step path allocates nothing).
        let mut big = Obstacles::with_capacity(8).unwrap();
        let before = big.items.as_ptr();
        for id in 0..8 {
            big.add(Obstacle { id, ..o }).unwrap();
        }
        assert_eq!(before, big.items.as_ptr());
        let bad = AvoidanceParams {
            influence_m: 0.0,
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("influence_m")
        );
        // No obstacles: the coupled step is the plain step.
        let mut a = learned(0.0);
        let mut b = a.clone();
        let empty = Obstacles::with_capacity(0).unwrap();
        for _ in 0..500 {
            let s = step_avoiding(&mut a, &empty, &AvoidanceParams::default(), 1e-3).unwrap();
            assert_eq!(s.state, b.step(1e-3).unwrap());
            assert_eq!(s.clearance_m, f64::INFINITY);
        }
        assert!(a.step_coupled(1e-3, &[f64::NAN, 0.0, 0.0]).is_err());
    }
}
