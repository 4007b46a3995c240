//! Synchronised jerk-limited profiles for a number of degrees of freedom known only at run
//! time (paw-plan's [`SCurves`] takes it as a constant): what `paw plan scurve` plans.

use paw_plan::{JerkLimits, PlanError, SCurve, SCurves, State};

/// The most degrees of freedom [`synchronised`] plans together.
pub const MAX_DOF: usize = 8;

/// How degrees of freedom are synchronised (Ruckig's `Synchronization`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sync {
    /// All end together, each on its own profile shape.
    #[default]
    Time,
    /// All follow one normalised profile, so a straight line stays straight
    /// ([`SCurves::between_phase`]); time synchronisation where the states do not lie along
    /// the line.
    Phase,
}

/// The time-optimal profiles from `start` to `target` within `limits` (one each per degree of
/// freedom, 1 … [`MAX_DOF`] of them), all ending together, and whether they are phase
/// synchronised (asked for with [`Sync::Phase`], and the states along the line).
pub fn synchronised(
    start: &[State<f64>],
    target: &[State<f64>],
    limits: &[JerkLimits<f64>],
    sync: Sync,
) -> Result<(Vec<SCurve<f64>>, bool), PlanError> {
    let n = start.len();
    if n == 0 || target.len() != n || limits.len() != n {
        return Err(PlanError::NotPositive {
            what: "degrees of freedom with a start, a target and limits each",
            value: n.min(target.len()).min(limits.len()) as f64,
        });
    }
    if n > MAX_DOF {
        return Err(PlanError::OutsideLimits {
            what: "degrees of freedom",
            value: n as f64,
            limit: MAX_DOF as f64,
        });
    }
    match n {
        1 => solve::<1>(start, target, limits, sync),
        2 => solve::<2>(start, target, limits, sync),
        3 => solve::<3>(start, target, limits, sync),
        4 => solve::<4>(start, target, limits, sync),
        5 => solve::<5>(start, target, limits, sync),
        6 => solve::<6>(start, target, limits, sync),
        7 => solve::<7>(start, target, limits, sync),
        _ => solve::<8>(start, target, limits, sync),
    }
}

fn solve<const N: usize>(
    start: &[State<f64>],
    target: &[State<f64>],
    limits: &[JerkLimits<f64>],
    sync: Sync,
) -> Result<(Vec<SCurve<f64>>, bool), PlanError> {
    let arr = |v: &[State<f64>]| -> [State<f64>; N] { core::array::from_fn(|k| v[k]) };
    let limits: [JerkLimits<f64>; N] = core::array::from_fn(|k| limits[k]);
    let s = match sync {
        Sync::Time => SCurves::between(arr(start), arr(target), limits)?,
        Sync::Phase => SCurves::between_phase(arr(start), arr(target), limits)?,
    };
    let dofs = (0..N).filter_map(|k| s.dof(k).copied()).collect();
    Ok((dofs, s.phase_synchronised()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use paw_plan::Trajectory;

    fn at(q: f64) -> State<f64> {
        State {
            q,
            qd: 0.0,
            qdd: 0.0,
            jerk: 0.0,
        }
    }

    #[test]
    fn every_count_of_degrees_of_freedom_ends_together_on_its_targets() {
        let l = JerkLimits::new(2.0, 4.0, 20.0).unwrap();
        for n in 1..=MAX_DOF {
            let start: Vec<_> = (0..n).map(|k| at(k as f64)).collect();
            let target: Vec<_> = (0..n).map(|k| at(-2.0 * k as f64 + 1.0)).collect();
            let (p, phase) = synchronised(&start, &target, &vec![l; n], Sync::Phase).unwrap();
            // From rest to rest the states lie along the line: phase synchronised.
            assert!(phase, "{n} dof");
            assert_eq!(p.len(), n);
            let end = p[0].end_time();
            for (k, s) in p.iter().enumerate() {
                assert!((s.end_time() - end).abs() < 1e-9, "dof {k} of {n}");
                assert!((s.at(end).q - target[k].q).abs() < 1e-9, "dof {k} of {n}");
            }
        }
        let nine = vec![at(0.0); MAX_DOF + 1];
        assert!(synchronised(&nine, &nine, &vec![l; MAX_DOF + 1], Sync::Time).is_err());
        assert!(synchronised(&[], &[], &[], Sync::Time).is_err());
    }
}
