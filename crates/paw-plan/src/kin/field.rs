//! Path planning by potential fields: an attractive goal, repulsive spherical obstacles,
//! fixed-length steps down the negative gradient.

use heapless::Vec;
use num_traits::Float;

/// Most obstacles a field holds.
pub const MAX_OBSTACLES: usize = 32;

/// A circle (2-D) or sphere (3-D) obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle<const D: usize> {
    /// Centre.
    pub center: [f64; D],
    /// Radius.
    pub radius: f64,
}

/// The potentials of the textbook (Choset et al.; Spong): attractive
/// `U = ½ζ|q−g|²` within `d*`, `ζd*|q−g| − ½ζd*²` beyond; repulsive
/// `U = ½η(1/ρ − 1/ρ0)²` for `ρ ≤ ρ0`, ρ the distance to an obstacle's surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Field<const D: usize> {
    /// Goal.
    pub goal: [f64; D],
    /// Attractive gain ζ.
    pub zeta: f64,
    /// Switch distance d* between the quadratic and the conic well.
    pub d_star: f64,
    /// Repulsive gain η.
    pub eta: f64,
    /// Influence distance ρ0.
    pub rho0: f64,
    /// Obstacles.
    pub obstacles: Vec<Obstacle<D>, MAX_OBSTACLES>,
}

/// Step length, goal tolerance and iteration limit of a descent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Descent {
    /// Step length α.
    pub step: f64,
    /// Reached when closer to the goal than this.
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

/// How a descent ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome<const D: usize> {
    /// Within the tolerance of the goal after this many steps.
    Reached(usize),
    /// Stuck in a local minimum (the path stopped making progress) at this point.
    Stuck([f64; D]),
    /// Out of iterations.
    OutOfIterations,
}

fn dist<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    Float::sqrt(a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>())
}

impl<const D: usize> Field<D> {
    /// The potential U at `q`.
    pub fn potential(&self, q: &[f64; D]) -> f64 {
        let d = dist(q, &self.goal);
        let att = if d <= self.d_star {
            0.5 * self.zeta * d * d
        } else {
            self.zeta * self.d_star * d - 0.5 * self.zeta * self.d_star * self.d_star
        };
        let rep: f64 = self
            .obstacles
            .iter()
            .map(|o| {
                let rho = (dist(q, &o.center) - o.radius).max(1e-9);
                if rho <= self.rho0 {
                    0.5 * self.eta * (1.0 / rho - 1.0 / self.rho0).powi(2)
                } else {
                    0.0
                }
            })
            .sum();
        att + rep
    }

    /// The force F = −∇U at `q`.
    pub fn force(&self, q: &[f64; D]) -> [f64; D] {
        self.force_towards(q, &self.goal)
    }

    /// The force at `q` with the attraction towards `goal` instead of the field's own goal
    /// (each control point of an arm is drawn to its own goal position).
    pub fn force_towards(&self, q: &[f64; D], goal: &[f64; D]) -> [f64; D] {
        let d = dist(q, goal);
        let mut f = [0.0; D];
        // Attractive: −ζ(q − g) inside d*, −ζ d* (q − g)/|q − g| outside.
        let k = if d <= self.d_star {
            self.zeta
        } else {
            self.zeta * self.d_star / d.max(1e-300)
        };
        for i in 0..D {
            f[i] = -k * (q[i] - goal[i]);
        }
        for o in &self.obstacles {
            let dc = dist(q, &o.center).max(1e-12);
            let rho = (dc - o.radius).max(1e-9);
            if rho <= self.rho0 {
                // −∇U_rep = η(1/ρ − 1/ρ0)(1/ρ²)∇ρ, ∇ρ = (q − c)/|q − c|.
                let m = self.eta * (1.0 / rho - 1.0 / self.rho0) / (rho * rho);
                for i in 0..D {
                    f[i] += m * (q[i] - o.center[i]) / dc;
                }
            }
        }
        f
    }

    /// Descends from `start` with steps of length `step` (q ← q + α·F/|F|), reporting every
    /// point to `visit`. Stops at the goal (within `tolerance`), when the path stops making
    /// progress towards it over a window of steps (a local minimum: it stalls or oscillates),
    /// or after `max_iterations`.
    pub fn descend(
        &self,
        start: [f64; D],
        step: f64,
        tolerance: f64,
        max_iterations: usize,
        visit: impl FnMut(usize, &[f64; D]),
    ) -> Outcome<D> {
        let descent = Descent {
            step,
            tolerance,
            max_iterations,
        };
        run_descent(start, self.goal, descent, |q| self.force(q), visit)
    }
}

impl Field<2> {
    /// Descends in the joint space of a planar 3R arm: each link end is a control point drawn to
    /// its position at `q_goal` and pushed from the obstacles; the joint-space direction is
    /// `τ = Σ J_iᵀ F_i` (J_i the Jacobian of control point i), steps `q ← q + α τ/|τ|` (α in
    /// rad). Ends as [`Field::descend`], with distances measured in joint space.
    pub fn descend_arm(
        &self,
        arm: &crate::kin::planar::PlanarArm<3>,
        (q_start, q_goal): ([f64; 3], [f64; 3]),
        descent: Descent,
        visit: impl FnMut(usize, &[f64; 3]),
    ) -> Outcome<3> {
        let goals = arm.link_ends(&q_goal);
        let links = arm.links();
        let direction = |q: &[f64; 3]| {
            let ends = arm.link_ends(q);
            let mut th = [0.0; 3];
            let mut acc = 0.0;
            for i in 0..3 {
                acc += q[i];
                th[i] = acc;
            }
            let mut tau = [0.0; 3];
            for c in 0..3 {
                let f = self.force_towards(&ends[c], &goals[c]);
                // Column j of control point c's Jacobian (j ≤ c).
                for j in 0..=c {
                    let jx = -(j..=c).map(|k| links[k] * Float::sin(th[k])).sum::<f64>();
                    let jy = (j..=c).map(|k| links[k] * Float::cos(th[k])).sum::<f64>();
                    tau[j] += jx * f[0] + jy * f[1];
                }
            }
            tau
        };
        run_descent(q_start, q_goal, descent, direction, visit)
    }
}

/// The descent both fields share: fixed-length steps along `direction(q)`, ending at the goal,
/// in a local minimum (the direction vanishes, or the best distance to the goal has not improved
/// by half a step within 200 steps — fixed steps rock across a minimum rather than settle), or
/// out of iterations.
fn run_descent<const K: usize>(
    start: [f64; K],
    goal: [f64; K],
    d: Descent,
    mut direction: impl FnMut(&[f64; K]) -> [f64; K],
    mut visit: impl FnMut(usize, &[f64; K]),
) -> Outcome<K> {
    const WINDOW: usize = 200;
    let mut q = start;
    visit(0, &q);
    let mut best = dist(&q, &goal);
    let mut best_at = 0;
    for i in 1..=d.max_iterations {
        if dist(&q, &goal) < d.tolerance {
            return Outcome::Reached(i - 1);
        }
        let f = direction(&q);
        let n = Float::sqrt(f.iter().map(|x| x * x).sum::<f64>());
        if !(n > 1e-12) || !n.is_finite() {
            return Outcome::Stuck(q);
        }
        for k in 0..K {
            q[k] += d.step * f[k] / n;
        }
        visit(i, &q);
        let now = dist(&q, &goal);
        if now < best - d.step / 2.0 {
            best = now;
            best_at = i;
        } else if i - best_at > WINDOW {
            return Outcome::Stuck(q);
        }
    }
    if dist(&q, &goal) < d.tolerance {
        Outcome::Reached(d.max_iterations)
    } else {
        Outcome::OutOfIterations
    }
}
