//! Range checks of config values, each reported at the value's span.

use super::ConfigError;
use super::location::Ctx;
use model::Param;
use toml::Spanned;

/// An allowed range of a float option.
#[derive(Clone, Copy, Debug)]
pub enum Check {
    /// Finite and ≥ 0.
    NonNegative,
    /// Finite and > 0.
    Positive,
    /// `0 < x ≤ max`.
    PositiveUpTo(f64),
    /// `lo ≤ x ≤ hi`.
    Within(f64, f64),
}

impl Check {
    /// Whether `x` is allowed.
    pub fn accepts(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Check::NonNegative => x >= 0.0,
                Check::Positive => x > 0.0,
                Check::PositiveUpTo(max) => x > 0.0 && x <= max,
                Check::Within(lo, hi) => (lo..=hi).contains(&x),
            }
    }

    /// The range in words.
    pub fn describe(self) -> String {
        match self {
            Check::NonNegative => "finite and >= 0".into(),
            Check::Positive => "finite and > 0".into(),
            Check::PositiveUpTo(max) => format!("> 0 and <= {max:e}"),
            Check::Within(lo, hi) => format!("in [{lo:e}, {hi:e}]"),
        }
    }
}

impl Ctx<'_> {
    /// A float option: `default` when absent, else checked against `ok`.
    pub fn float(
        &self,
        v: &Option<Spanned<f64>>,
        path: &str,
        default: f64,
        ok: Check,
    ) -> Result<f64, ConfigError> {
        match v {
            None => Ok(default),
            Some(s) => {
                let x = *s.get_ref();
                if ok.accepts(x) {
                    Ok(x)
                } else {
                    Err(self.err(
                        s.span(),
                        path,
                        format!("{x} is not allowed: must be {}", ok.describe()),
                    ))
                }
            }
        }
    }

    /// An integer option in `[min, max]`: `default` when absent.
    pub fn int(
        &self,
        v: &Option<Spanned<i64>>,
        path: &str,
        default: u64,
        min: i64,
        max: i64,
    ) -> Result<u64, ConfigError> {
        match v {
            None => Ok(default),
            Some(s) => {
                let x = *s.get_ref();
                if (min..=max).contains(&x) {
                    Ok(x as u64)
                } else {
                    Err(self.err(
                        s.span(),
                        path,
                        format!("{x} is not allowed: must be an integer in [{min}, {max}]"),
                    ))
                }
            }
        }
    }
}

/// Whether `x` is allowed for parameter `p` in a config (the model's range, [`Param::range`],
/// and for `t1` either 0, no delay, or at least [`model::PARAM_MIN`]: below that the delay's
/// roots lie near `Re s ≈ ln|kc1 t1| / t1`, beyond what the spectral solve resolves, while the
/// rightmost root is the t1 = 0 one to rounding); `Err(allowed range in words)` if not.
pub fn param_check(p: Param, x: f64) -> Result<(), &'static str> {
    let r = p.range();
    if p == Param::T1 && x > 0.0 && x < model::PARAM_MIN {
        Err(T1_ALLOWED)
    } else if r.contains(x) {
        Ok(())
    } else if p == Param::T1 {
        Err(T1_ALLOWED)
    } else {
        Err(r.describe())
    }
}

/// The allowed values of `t1` in a config, in words.
pub const T1_ALLOWED: &str = "0 (no delay) or in [1e-12, 1e12]";

/// `"a", "b", "c"`.
pub fn quoted<S: AsRef<str>>(items: &[S]) -> String {
    items
        .iter()
        .map(|s| format!("\"{}\"", s.as_ref()))
        .collect::<Vec<_>>()
        .join(", ")
}
