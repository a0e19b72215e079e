//! The two embedded Runge-Kutta pairs the integrator offers (`solver.method`): their
//! Butcher tableaus, written out stage by stage.

use super::{EmbeddedPair, HybridSystem};

#[inline(always)]
fn shifted<const N: usize>(y: &[f64; N], h: f64, f: impl Fn(usize) -> f64) -> [f64; N] {
    let mut ys = *y;
    for (i, v) in ys.iter_mut().enumerate() {
        *v += h * f(i);
    }
    ys
}

/// Dormand-Prince 5(4): 7 stages, FSAL (6 new right-hand sides per step), local
/// extrapolation (the 5th-order solution is propagated).
#[derive(Clone, Copy, Debug)]
pub struct DormandPrince54;

// Dormand-Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order minus 4th-order weights.
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

impl EmbeddedPair for DormandPrince54 {
    const NAME: &'static str = "DP5(4)";
    const ERROR_EXPONENT: f64 = 0.2;
    /// (0.9 / 5)^5 = 1.8896e-4.
    const GROW_LIMIT_NORM: f64 = 1.8e-4;
    /// k3..k6 (k2 has weight 0 in the error).
    type Stages<const N: usize> = [[f64; N]; 4];

    /// Five right-hand sides; the seventh (FSAL) stage is only needed for the error estimate.
    #[inline(always)]
    fn solution<S: HybridSystem<N>, const N: usize>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> ([f64; N], [[f64; N]; 4]) {
        let k2 = sys.rhs(t + C[1] * h, &shifted(y, h, |i| A[1][0] * k1[i]));
        let k3 = sys.rhs(t + C[2] * h, &shifted(y, h, |i| A[2][0] * k1[i] + A[2][1] * k2[i]));
        let k4 = sys.rhs(t + C[3] * h, &shifted(y, h, |i| A[3][0] * k1[i] + A[3][1] * k2[i] + A[3][2] * k3[i]));
        let k5 = sys.rhs(
            t + C[4] * h,
            &shifted(y, h, |i| A[4][0] * k1[i] + A[4][1] * k2[i] + A[4][2] * k3[i] + A[4][3] * k4[i]),
        );
        let k6 = sys.rhs(
            t + C[5] * h,
            &shifted(y, h, |i| A[5][0] * k1[i] + A[5][1] * k2[i] + A[5][2] * k3[i] + A[5][3] * k4[i] + A[5][4] * k5[i]),
        );
        // Row 7 of A holds the 5th-order weights (A[6][1] = 0); stage 7 is evaluated there
        // (the FSAL point).
        let y5 =
            shifted(y, h, |i| A[6][0] * k1[i] + A[6][2] * k3[i] + A[6][3] * k4[i] + A[6][4] * k5[i] + A[6][5] * k6[i]);
        (y5, [k3, k4, k5, k6])
    }

    #[inline(always)]
    fn error<const N: usize>(k1: &[f64; N], stages: &[[f64; N]; 4], k7: &[f64; N], h: f64) -> [f64; N] {
        let [k3, k4, k5, k6] = stages;
        let mut err = [0.0; N];
        for (i, e) in err.iter_mut().enumerate() {
            *e = h * (E[0] * k1[i] + E[2] * k3[i] + E[3] * k4[i] + E[4] * k5[i] + E[5] * k6[i] + E[6] * k7[i]);
        }
        err
    }
}

/// Bogacki-Shampine 3(2): 4 stages, FSAL (3 new right-hand sides per step), local
/// extrapolation (the 3rd-order solution is propagated).
#[derive(Clone, Copy, Debug)]
pub struct BogackiShampine32;

// Bogacki-Shampine 3(2) tableau (c = 0, 1/2, 3/4, 1; row 4 of A = the 3rd-order weights).
const BS_C: [f64; 3] = [1.0 / 2.0, 3.0 / 4.0, 1.0];
const BS_B: [f64; 3] = [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0];
/// 3rd-order minus 2nd-order weights (b* = 7/24, 1/4, 1/3, 1/8).
const BS_E: [f64; 4] = [-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0];

impl EmbeddedPair for BogackiShampine32 {
    const NAME: &'static str = "BS3(2)";
    const ERROR_EXPONENT: f64 = 1.0 / 3.0;
    /// (0.9 / 5)^3 = 5.832e-3.
    const GROW_LIMIT_NORM: f64 = 5.8e-3;
    /// k2, k3.
    type Stages<const N: usize> = [[f64; N]; 2];

    /// Two right-hand sides; the fourth (FSAL) stage is only needed for the error estimate.
    #[inline(always)]
    fn solution<S: HybridSystem<N>, const N: usize>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> ([f64; N], [[f64; N]; 2]) {
        let k2 = sys.rhs(t + BS_C[0] * h, &shifted(y, h, |i| 0.5 * k1[i]));
        let k3 = sys.rhs(t + BS_C[1] * h, &shifted(y, h, |i| 0.75 * k2[i]));
        let y3 = shifted(y, h, |i| BS_B[0] * k1[i] + BS_B[1] * k2[i] + BS_B[2] * k3[i]);
        (y3, [k2, k3])
    }

    #[inline(always)]
    fn error<const N: usize>(k1: &[f64; N], stages: &[[f64; N]; 2], k4: &[f64; N], h: f64) -> [f64; N] {
        let [k2, k3] = stages;
        let mut err = [0.0; N];
        for (i, e) in err.iter_mut().enumerate() {
            *e = h * (BS_E[0] * k1[i] + BS_E[1] * k2[i] + BS_E[2] * k3[i] + BS_E[3] * k4[i]);
        }
        err
    }
}
