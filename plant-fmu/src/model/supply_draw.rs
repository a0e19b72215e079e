//! Air drawn from the supply: the mass that has left the supply through the supply paths
//! of both valves since the start (net: a chamber above supply pressure that blows back
//! through its supply path returns mass and lowers the total).
//!
//! The integrated valve masses M1, M2 (continuous states of the plant) already hold the
//! net mass that entered each chamber through its valve, whichever path was open. A
//! valve's position only changes at a valve breakpoint, where the integrator stands
//! exactly on the switch instant, so the supply's share is exact without a state of its
//! own: while valve i is at supply its chamber's inflow all comes from the supply, so
//! the draw is the sum, over the intervals a valve spent at supply, of the growth of its
//! M_i. This bookkeeping reads the state only at valve switches; it adds no state to the
//! integrator and so leaves every trajectory bitwise as it was.

use serde::{Deserialize, Serialize};

/// Bookkeeping of the supply draw (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SupplyDraw {
    /// Draw of the supply intervals already closed, kg.
    closed: f64,
    /// M_i at the start of the current supply interval of valve i, kg.
    mark: [f64; 2],
}

impl SupplyDraw {
    /// Both valves at supply, integrated valve masses zero (the plant's initial state).
    pub fn new() -> Self {
        SupplyDraw::default()
    }

    /// The effective valve positions changed from `before` to `after` (true = exhaust) at
    /// a state whose integrated valve masses are `m`.
    pub fn on_switch(&mut self, before: [bool; 2], after: [bool; 2], m: [f64; 2]) {
        for i in 0..2 {
            match (before[i], after[i]) {
                (false, true) => self.closed += m[i] - self.mark[i],
                (true, false) => self.mark[i] = m[i],
                _ => {}
            }
        }
    }

    /// Net mass drawn from the supply so far, kg, with valve positions `effective`
    /// (true = exhaust) and integrated valve masses `m` now.
    pub fn total(&self, effective: [bool; 2], m: [f64; 2]) -> f64 {
        let mut total = self.closed;
        for i in 0..2 {
            if !effective[i] {
                total += m[i] - self.mark[i];
            }
        }
        total
    }
}

/// Mass flow out of the supply, kg/s: the net inflow of every chamber whose valve is at
/// supply (`effective[i]` false), negative while chambers blow back.
pub fn supply_mass_flow(effective: [bool; 2], mdot: [f64; 2]) -> f64 {
    let mut flow = 0.0;
    for i in 0..2 {
        if !effective[i] {
            flow += mdot[i];
        }
    }
    flow
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_only_the_supply_intervals() {
        let mut d = SupplyDraw::new();
        // valve 2 goes to exhaust when M2 = 0.1 (0.1 drawn so far through it)
        d.on_switch([false, false], [false, true], [0.3, 0.1]);
        assert!((d.total([false, true], [0.5, -0.4]) - (0.5 + 0.1)).abs() < 1e-15);
        // back to supply at M2 = -0.4 (exhausted 0.5); then it refills by 0.2
        d.on_switch([false, true], [false, false], [0.5, -0.4]);
        assert!((d.total([false, false], [0.5, -0.2]) - (0.5 + 0.1 + 0.2)).abs() < 1e-15);
        assert_eq!(supply_mass_flow([false, true], [2.0, -3.0]), 2.0);
        assert_eq!(supply_mass_flow([true, true], [2.0, -3.0]), 0.0);
    }
}
