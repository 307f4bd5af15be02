//! Coefficients of the two Runge–Kutta-type methods.
//!
//! * Dormand–Prince 5(4) (Dormand & Prince 1980) with Shampine's continuous extension of
//!   order 4, in the form of Hairer's `dopri5` / `contd5` (Hairer, Nørsett & Wanner, *Solving
//!   ODEs I*, §II.5–6).
//! * Rodas4 (Hairer & Wanner, *Solving ODEs II*, §IV.7, code `rodas`): a 6-stage L-stable,
//!   stiffly accurate Rosenbrock method of order 4(3) with a dense output of order 3, in the
//!   "g-formulation" `(1/(γh) − J) g_i = f(T_i, Y_i) + Σ_j c_ij g_j / h + h γ_i ∂f/∂t`,
//!   `Y_i = y + Σ_j a_ij g_j`.

// The constants are kept digit for digit as published.
#![allow(clippy::excessive_precision)]

// ---- Dormand–Prince 5(4) ----
pub(crate) const DP_C: [f64; 7] = [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0];
pub(crate) const DP_A21: f64 = 0.2;
pub(crate) const DP_A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
pub(crate) const DP_A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
pub(crate) const DP_A5: [f64; 4] = [
    19372.0 / 6561.0,
    -25360.0 / 2187.0,
    64448.0 / 6561.0,
    -212.0 / 729.0,
];
pub(crate) const DP_A6: [f64; 5] = [
    9017.0 / 3168.0,
    -355.0 / 33.0,
    46732.0 / 5247.0,
    49.0 / 176.0,
    -5103.0 / 18656.0,
];
/// The 5th-order weights (row 7 of the tableau, FSAL); `b2 = 0`.
pub(crate) const DP_B: [f64; 6] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
];
/// Error weights `b − b̂` for k1..k7 (`e2 = 0`).
pub(crate) const DP_E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];
/// Dense-output weights `d` of `contd5` for k1..k7 (`d2 = 0`).
pub(crate) const DP_D: [f64; 7] = [
    -12715105075.0 / 11282082432.0,
    0.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

// ---- Rodas4 ----
pub(crate) const RO_GAMMA: f64 = 0.25;
pub(crate) const RO_C: [f64; 6] = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
/// `γ_i = Σ_j γ_ij` for the ∂f/∂t term of stages 1–4 (stages 5, 6 have none).
pub(crate) const RO_D: [f64; 4] = [0.25, -0.1043, 0.1035, -0.3620000000000023e-01];
pub(crate) const RO_A21: f64 = 0.1544000000000000e+01;
pub(crate) const RO_A3: [f64; 2] = [0.9466785280815826e+00, 0.2557011698983284e+00];
pub(crate) const RO_A4: [f64; 3] = [
    0.3314825187068521e+01,
    0.2896124015972201e+01,
    0.9986419139977817e+00,
];
pub(crate) const RO_A5: [f64; 4] = [
    0.1221224509226641e+01,
    0.6019134481288629e+01,
    0.1253708332932087e+02,
    -0.6878860361058950e+00,
];
pub(crate) const RO_C21: f64 = -0.5668800000000000e+01;
pub(crate) const RO_C3: [f64; 2] = [-0.2430093356833875e+01, -0.2063599157091915e+00];
pub(crate) const RO_C4: [f64; 3] = [
    -0.1073529058151375e+00,
    -0.9594562251023355e+01,
    -0.2047028614809616e+02,
];
pub(crate) const RO_C5: [f64; 4] = [
    0.7496443313967647e+01,
    -0.1024680431464352e+02,
    -0.3399990352819905e+02,
    0.1170890893206160e+02,
];
pub(crate) const RO_C6: [f64; 5] = [
    0.8083246795921522e+01,
    -0.7981132988064893e+01,
    -0.3152159432874371e+02,
    0.1631930543123136e+02,
    -0.6058818238834054e+01,
];
/// Dense output: `y(θ) = (1−θ) y0 + θ (y1 + (1−θ)(q3 + θ q4))`, `q3 = Σ D2_j g_j`,
/// `q4 = Σ D3_j g_j`.
pub(crate) const RO_D2: [f64; 5] = [
    0.1012623508344586e+02,
    -0.7487995877610167e+01,
    -0.3480091861555747e+02,
    -0.7992771707568823e+01,
    0.1025137723295662e+01,
];
pub(crate) const RO_D3: [f64; 5] = [
    -0.6762803392801253e+00,
    0.6087714651680015e+01,
    0.1643084320892478e+02,
    0.2476722511418386e+02,
    -0.6594389125716872e+01,
];
