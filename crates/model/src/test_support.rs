//! Shared proptest strategies for the model's tests.

use crate::Params;
use proptest::prelude::*;

/// Random valid parameters over the ranges the property tests cover: gains of either sign,
/// delays up to 4, belt velocities from 0.005, stiff bristles up to σ0 = 1e4.
pub(crate) fn params_strategy() -> impl Strategy<Value = Params> {
    (
        (
            -5.0..12.0f64,
            0.0..4.0f64,
            0.005..1.0f64,
            0.2..3.0f64,
            0.0..0.3f64,
        ),
        (
            1.0..1e4f64,
            0.0..20.0f64,
            0.0..0.2f64,
            0.05..0.6f64,
            0.02..0.3f64,
            0.02..0.5f64,
        ),
    )
        .prop_map(
            |((kc1, t1, vb, n0, xi), (sigma0, sigma1, sigma2, mu_s, mu_k, vs))| Params {
                kc1,
                t1,
                vb,
                n0,
                xi,
                sigma0,
                sigma1,
                sigma2,
                mu_s,
                mu_k,
                vs,
            },
        )
}
