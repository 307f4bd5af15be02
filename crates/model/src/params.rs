//! The eleven nondimensional parameters of eq. (3)–(7) and their validation.

/// The parameter names, in the one spelling used in configs, code and Parquet columns.
pub const PARAM_NAMES: [&str; 11] = [
    "kc1", "t1", "vb", "n0", "xi", "sigma0", "sigma1", "sigma2", "mu_s", "mu_k", "vs",
];

/// One of the eleven parameters: the typed form of [`PARAM_NAMES`] (`FromStr` and `Display`
/// use those names).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Param {
    /// `kc1`, delayed-feedback gain K_c1.
    Kc1,
    /// `t1`, feedback delay T_1.
    T1,
    /// `vb`, belt velocity v_b.
    Vb,
    /// `n0`, normal load N_0.
    N0,
    /// `xi`, damping ratio ξ.
    Xi,
    /// `sigma0`, bristle stiffness σ0.
    Sigma0,
    /// `sigma1`, bristle damping σ1.
    Sigma1,
    /// `sigma2`, viscous friction σ2.
    Sigma2,
    /// `mu_s`, static friction coefficient μ_s.
    MuS,
    /// `mu_k`, kinetic friction coefficient μ_k.
    MuK,
    /// `vs`, Stribeck velocity v_s.
    Vs,
}

impl Param {
    /// Every parameter, in the order of [`PARAM_NAMES`].
    pub const ALL: [Param; 11] = [
        Param::Kc1,
        Param::T1,
        Param::Vb,
        Param::N0,
        Param::Xi,
        Param::Sigma0,
        Param::Sigma1,
        Param::Sigma2,
        Param::MuS,
        Param::MuK,
        Param::Vs,
    ];

    /// The name in configs, code and Parquet columns.
    pub fn name(self) -> &'static str {
        PARAM_NAMES[self as usize]
    }

    /// Its allowed range (see the table on [`Params`]).
    pub fn range(self) -> Range {
        match self {
            Param::Kc1 => Range::Finite,
            Param::T1 | Param::Xi | Param::Sigma1 | Param::Sigma2 => Range::NonNegative,
            Param::Vb | Param::N0 | Param::Sigma0 | Param::MuS | Param::MuK | Param::Vs => {
                Range::Positive
            }
        }
    }
}

impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// A name that is none of [`PARAM_NAMES`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown parameter `{0}`: allowed are {list}", list = PARAM_NAMES.map(|n| format!("\"{n}\"")).join(", "))]
pub struct UnknownParam(pub String);

impl std::str::FromStr for Param {
    type Err = UnknownParam;
    fn from_str(s: &str) -> Result<Self, UnknownParam> {
        Param::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownParam(s.to_string()))
    }
}

/// Nondimensional parameters of the controlled LuGre oscillator (eq. 3 and below).
///
/// | field | paper | meaning | allowed |
/// |---|---|---|---|
/// | `kc1` | K_c1 | delayed-feedback gain | \|kc1\| ≤ 1e12 (either sign: the sign is a design choice) |
/// | `t1` | T_1 | feedback delay | in [0, 1e12] (0 switches the feedback off: x(τ−0) − x = 0) |
/// | `vb` | v_b | belt velocity | > 0: the sliding equilibrium has vr = vb, and the linearisation of \|vr\| needs vr ≠ 0 |
/// | `n0` | N_0 | normal load without control | > 0: the block is pressed on the belt |
/// | `xi` | ξ | damping ratio | ≥ 0 |
/// | `sigma0` | σ0 | bristle stiffness | > 0: z' divides by σ0 only through z_s = g/σ0 |
/// | `sigma1` | σ1 | bristle damping | ≥ 0 |
/// | `sigma2` | σ2 | viscous friction | ≥ 0 |
/// | `mu_s` | μ_s | static friction coefficient, g(0) | > 0: g(vr) divides z' and must stay positive |
/// | `mu_k` | μ_k | kinetic friction coefficient, g(∞) | > 0, for the same reason |
/// | `vs` | v_s | Stribeck velocity | > 0: it divides vr in g |
///
/// With μs, μk > 0 the Stribeck curve g stays between them, so g > 0 everywhere.
/// Every value must be finite and at most [`PARAM_MAX`] = 1e12 in magnitude, and a positive
/// one at least [`PARAM_MIN`] = 1e-12 ([`Range`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Delayed-feedback gain K_c1.
    pub kc1: f64,
    /// Feedback delay T_1.
    pub t1: f64,
    /// Belt velocity v_b.
    pub vb: f64,
    /// Normal load N_0.
    pub n0: f64,
    /// Damping ratio ξ.
    pub xi: f64,
    /// Bristle stiffness σ0.
    pub sigma0: f64,
    /// Bristle damping σ1.
    pub sigma1: f64,
    /// Viscous friction σ2.
    pub sigma2: f64,
    /// Static friction coefficient μ_s.
    pub mu_s: f64,
    /// Kinetic friction coefficient μ_k.
    pub mu_k: f64,
    /// Stribeck velocity v_s.
    pub vs: f64,
}

/// A parameter outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value} is out of range: must be {allowed}")]
pub struct ParamError {
    /// The parameter's name (see [`PARAM_NAMES`]).
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// The allowed range, in words (e.g. "finite and > 0").
    pub allowed: &'static str,
}

/// An allowed range of one parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Range {
    /// Finite with `|v| ≤` [`PARAM_MAX`].
    Finite,
    /// In `[0, PARAM_MAX]`.
    NonNegative,
    /// In `[PARAM_MIN, PARAM_MAX]`.
    Positive,
}

/// The largest magnitude of any parameter. Far beyond physical values (the sweep ranges reach
/// σ0 = 1e5), it keeps the products in the model (σ0 |vr| / g_S, n0 σ1 ∂z'/∂u, the spectral
/// generator's entries) many orders of magnitude inside double precision: at σ1 = 1e300 the
/// rightmost root overflowed and the eigenvalue solve returned a wrong root as `ok`.
pub const PARAM_MAX: f64 = 1e12;

/// The smallest value of a positive parameter (vb, n0, σ0, μs, μk, vs): at vs = 1e-300 the
/// Stribeck slope `−2 (v/vs²) e^{−(v/vs)²}` is `∞ · 0`.
pub const PARAM_MIN: f64 = 1e-12;

impl Range {
    /// The range in words, as error messages print it.
    pub fn describe(self) -> &'static str {
        match self {
            Range::Finite => "finite with |value| <= 1e12",
            Range::NonNegative => "in [0, 1e12]",
            Range::Positive => "in [1e-12, 1e12]",
        }
    }

    /// Whether `v` lies in the range.
    pub fn contains(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Finite => v.abs() <= PARAM_MAX,
                Range::NonNegative => (0.0..=PARAM_MAX).contains(&v),
                Range::Positive => (PARAM_MIN..=PARAM_MAX).contains(&v),
            }
    }
}

impl Params {
    /// The values of the paper's Figs. 3–6: μs 0.3, μk 0.1, vs 0.1, ξ 0.05, n0 1, σ0 100,
    /// σ1 10, σ2 0; with t1 = 0.75, vb = 0.18 (Fig. 6) and no control (kc1 = 0).
    pub fn paper() -> Self {
        Self {
            kc1: 0.0,
            t1: 0.75,
            vb: 0.18,
            n0: 1.0,
            xi: 0.05,
            sigma0: 100.0,
            sigma1: 10.0,
            sigma2: 0.0,
            mu_s: 0.3,
            mu_k: 0.1,
            vs: 0.1,
        }
    }

    /// The allowed range of each parameter (see the table on [`Params`]).
    pub fn range_of(name: &str) -> Option<Range> {
        name.parse::<Param>().ok().map(Param::range)
    }

    /// The value of parameter `p`.
    pub fn param(&self, p: Param) -> f64 {
        match p {
            Param::Kc1 => self.kc1,
            Param::T1 => self.t1,
            Param::Vb => self.vb,
            Param::N0 => self.n0,
            Param::Xi => self.xi,
            Param::Sigma0 => self.sigma0,
            Param::Sigma1 => self.sigma1,
            Param::Sigma2 => self.sigma2,
            Param::MuS => self.mu_s,
            Param::MuK => self.mu_k,
            Param::Vs => self.vs,
        }
    }

    /// Set parameter `p`.
    pub fn set_param(&mut self, p: Param, value: f64) {
        let slot = match p {
            Param::Kc1 => &mut self.kc1,
            Param::T1 => &mut self.t1,
            Param::Vb => &mut self.vb,
            Param::N0 => &mut self.n0,
            Param::Xi => &mut self.xi,
            Param::Sigma0 => &mut self.sigma0,
            Param::Sigma1 => &mut self.sigma1,
            Param::Sigma2 => &mut self.sigma2,
            Param::MuS => &mut self.mu_s,
            Param::MuK => &mut self.mu_k,
            Param::Vs => &mut self.vs,
        };
        *slot = value;
    }

    /// Value of a parameter by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        name.parse().ok().map(|p| self.param(p))
    }

    /// Set a parameter by name; `false` if there is no such parameter (nothing changes).
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        match name.parse() {
            Ok(p) => {
                self.set_param(p, value);
                true
            }
            Err(_) => false,
        }
    }

    /// The values in the order of [`PARAM_NAMES`].
    pub fn values(&self) -> [f64; 11] {
        Param::ALL.map(|p| self.param(p))
    }

    /// Check every parameter against its range; the first violation (in the order of
    /// [`PARAM_NAMES`]) is returned.
    pub fn validate(&self) -> Result<(), ParamError> {
        for p in Param::ALL {
            let (range, value) = (p.range(), self.param(p));
            if !range.contains(value) {
                return Err(ParamError {
                    name: p.name(),
                    value,
                    allowed: range.describe(),
                });
            }
        }
        Ok(())
    }
}

impl Default for Params {
    fn default() -> Self {
        Self::paper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `check(field, bad value)`: validation fails and names exactly that field.
    fn check(name: &str, value: f64, allowed: &str) {
        let mut p = Params::paper();
        assert!(p.set(name, value));
        let e = p.validate().expect_err(name);
        assert_eq!(e.name, name);
        assert!(e.value.to_bits() == value.to_bits() || (e.value.is_nan() && value.is_nan()));
        assert_eq!(e.allowed, allowed);
        let msg = e.to_string();
        assert!(msg.contains(name) && msg.contains(allowed), "{msg}");
    }

    #[test]
    fn paper_values_are_valid() {
        assert_eq!(Params::paper().validate(), Ok(()));
    }

    #[test]
    fn every_parameter_must_be_finite() {
        for name in PARAM_NAMES {
            let allowed = Params::range_of(name).unwrap().describe();
            check(name, f64::NAN, allowed);
            check(name, f64::INFINITY, allowed);
            check(name, f64::NEG_INFINITY, allowed);
        }
    }

    #[test]
    fn positive_parameters_reject_zero_negative_and_tiny_values() {
        for name in ["vb", "n0", "sigma0", "mu_s", "mu_k", "vs"] {
            check(name, 0.0, "in [1e-12, 1e12]");
            check(name, -0.5, "in [1e-12, 1e12]");
            check(name, 0.99e-12, "in [1e-12, 1e12]");
            check(name, 1.01e12, "in [1e-12, 1e12]");
            for ok in [1e-12, 1e12] {
                let mut p = Params::paper();
                p.set(name, ok);
                assert_eq!(p.validate(), Ok(()), "{name} = {ok} is allowed");
            }
        }
    }

    #[test]
    fn non_negative_parameters_reject_negative_and_accept_zero() {
        for name in ["t1", "xi", "sigma1", "sigma2"] {
            check(name, -1e-3, "in [0, 1e12]");
            check(name, 1.01e12, "in [0, 1e12]");
            for ok in [0.0, 1e-300, 1e12] {
                let mut p = Params::paper();
                p.set(name, ok);
                assert_eq!(p.validate(), Ok(()), "{name} = {ok} is allowed");
            }
        }
    }

    #[test]
    fn the_gain_is_bounded_in_magnitude() {
        check("kc1", 1.01e12, "finite with |value| <= 1e12");
        check("kc1", -1.01e12, "finite with |value| <= 1e12");
    }

    #[test]
    fn gain_may_take_either_sign() {
        let mut p = Params::paper();
        p.kc1 = -3.0;
        assert_eq!(p.validate(), Ok(()));
    }

    #[test]
    fn names_round_trip() {
        let mut p = Params::paper();
        for (i, name) in PARAM_NAMES.iter().enumerate() {
            assert!(p.set(name, i as f64 + 0.5));
        }
        assert_eq!(
            p.values().to_vec(),
            (0..11).map(|i| i as f64 + 0.5).collect::<Vec<_>>()
        );
        assert!(!p.set("nope", 1.0));
        assert_eq!(p.get("nope"), None);
    }

    #[test]
    fn the_enum_spells_the_names() {
        for (k, p) in Param::ALL.into_iter().enumerate() {
            assert_eq!(p.name(), PARAM_NAMES[k]);
            assert_eq!(p.to_string().parse::<Param>(), Ok(p));
            assert_eq!(Params::range_of(p.name()), Some(p.range()));
        }
        let e = "kc2".parse::<Param>().unwrap_err().to_string();
        assert!(e.contains("`kc2`") && e.contains("\"mu_s\""), "{e}");
    }
}
