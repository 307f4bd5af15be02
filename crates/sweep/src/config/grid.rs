//! The `[params]` base point and the `[grid]` axes: lists, `linspace`, `logspace` and zip
//! groups, each value checked against the model's parameter ranges.

use super::ConfigError;
use super::checks::{param_check, quoted};
use super::location::Ctx;
use super::raw::{RawGrid, RawParams};
use crate::grid::{Dimension, Values};
use model::{PARAM_NAMES, Param, Params};
use std::ops::Range;
use toml::Spanned;

impl Ctx<'_> {
    /// `[params]` over the paper's values.
    pub(crate) fn params(&self, raw: Option<&Spanned<RawParams>>) -> Result<Params, ConfigError> {
        let mut p = Params::paper();
        if let Some(raw) = raw {
            for (name, v) in raw.get_ref().params() {
                if let Some(v) = v {
                    let x = *v.get_ref();
                    if let Err(allowed) = param_check(name, x) {
                        return Err(self.err(
                            v.span(),
                            &format!("params.{name}"),
                            format!("{x} is out of range: `{name}` must be {allowed}"),
                        ));
                    }
                    p.set_param(name, x);
                }
            }
        }
        Ok(p)
    }

    /// The `[grid]` dimensions: single axes in parameter order, then the zips in file order.
    pub(crate) fn grid(
        &self,
        raw: Option<&Spanned<RawGrid>>,
    ) -> Result<Vec<Dimension>, ConfigError> {
        let Some(raw) = raw else {
            return Ok(Vec::new());
        };
        let g = raw.get_ref();
        let mut dims = Vec::new();
        let mut used: Vec<Param> = Vec::new();
        for (name, v) in g.params() {
            if let Some(v) = v {
                let values = self.axis(v, &format!("grid.{name}"), name)?;
                used.push(name);
                dims.push(Dimension {
                    len: values.len(),
                    axes: vec![(name, values)],
                });
            }
        }
        for (k, z) in g.zip.iter().enumerate() {
            let mut axes = Vec::new();
            let mut len: Option<(u64, Param)> = None;
            for (name, v) in z.get_ref().params() {
                let Some(v) = v else { continue };
                let path = format!("grid.zip[{k}].{name}");
                if used.contains(&name) {
                    return Err(self.err(v.span(), &path, format!("`{name}` is already varied elsewhere in [grid]; each parameter may vary in one place only")));
                }
                let values = self.axis(v, &path, name)?;
                if let Some((n, first)) = len
                    && n != values.len()
                {
                    return Err(self.err(v.span(), &path, format!("zip lists must have equal lengths: `{name}` has {} values but `{first}` has {n}", values.len())));
                }
                len.get_or_insert((values.len(), name));
                used.push(name);
                axes.push((name, values));
            }
            let Some((len, _)) = len else {
                return Err(self.err(
                    z.span(),
                    &format!("grid.zip[{k}]"),
                    format!(
                        "an empty [[grid.zip]] table: give lists for some of {}",
                        quoted(&PARAM_NAMES)
                    ),
                ));
            };
            dims.push(Dimension { axes, len });
        }
        Ok(dims)
    }

    /// An axis: number, list, { linspace = [a, b, n] } or { logspace = [a, b, n] }.
    pub fn axis(
        &self,
        v: &Spanned<toml::Value>,
        path: &str,
        name: Param,
    ) -> Result<Values, ConfigError> {
        let allowed =
            "a number, a list of numbers, { linspace = [a, b, n] } or { logspace = [a, b, n] }";
        let span = v.span();
        let num = |x: &toml::Value| -> Option<f64> {
            match x {
                toml::Value::Integer(i) => Some(*i as f64),
                toml::Value::Float(f) => Some(*f),
                _ => None,
            }
        };
        let in_range = |x: f64| -> Result<f64, ConfigError> {
            match param_check(name, x) {
                Ok(()) => Ok(x),
                Err(allowed) => Err(self.err(
                    span.clone(),
                    path,
                    format!("value {x} is out of range: `{name}` must be {allowed}"),
                )),
            }
        };
        let values = match v.get_ref() {
            x @ (toml::Value::Integer(_) | toml::Value::Float(_)) => {
                Values::List(vec![in_range(num(x).unwrap_or(f64::NAN))?])
            }
            toml::Value::Array(items) => {
                if items.is_empty() {
                    return Err(self.err(span, path, "empty axis: give at least one value"));
                }
                let mut out = Vec::with_capacity(items.len());
                for it in items {
                    let x = num(it).ok_or_else(|| {
                        self.err(
                            span.clone(),
                            path,
                            format!("expected a list of numbers, found {}", it.type_str()),
                        )
                    })?;
                    out.push(in_range(x)?);
                }
                Values::List(out)
            }
            toml::Value::Table(t) => {
                let (key, spec) = match (t.len(), t.iter().next()) {
                    (1, Some((k, s))) if k == "linspace" || k == "logspace" => (k.as_str(), s),
                    _ => return Err(self.err(span, path, format!("expected {allowed}; a table must have exactly one key, `linspace` or `logspace`"))),
                };
                let arr = spec.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
                    self.err(
                        span.clone(),
                        path,
                        format!(
                            "`{key}` takes [a, b, n]: first value, last value, number of values"
                        ),
                    )
                })?;
                let (a, b) = match (num(&arr[0]), num(&arr[1])) {
                    (Some(a), Some(b)) => (a, b),
                    _ => {
                        return Err(self.err(
                            span,
                            path,
                            format!("`{key}` = [a, b, n]: a and b must be numbers"),
                        ));
                    }
                };
                let n = match &arr[2] {
                    toml::Value::Integer(n) if *n >= 1 => *n as u64,
                    _ => return Err(self.err(
                        span,
                        path,
                        format!(
                            "`{key}` = [a, b, n]: n must be an integer >= 1 (the number of values)"
                        ),
                    )),
                };
                let (a, b) = (in_range(a)?, in_range(b)?);
                if key == "linspace" {
                    let values = Values::Linspace { a, b, n };
                    // The allowed set of `t1`, {0} ∪ [1e-12, 1e12], is not an interval: a
                    // linspace from 0 has its value next to 0 checked too (the others lie
                    // between it and the far end).
                    for i in [1, n.saturating_sub(2)] {
                        if i > 0 && i + 1 < n {
                            let x = values.get(i);
                            if let Err(allowed) = param_check(name, x) {
                                return Err(self.err(
                                    span,
                                    path,
                                    format!("value {x} (value {} of the linspace) is out of range: `{name}` must be {allowed}", i + 1),
                                ));
                            }
                        }
                    }
                    values
                } else {
                    if a <= 0.0 || b <= 0.0 {
                        return Err(self.err(span, path, "`logspace` = [a, b, n]: a and b are the first and last VALUES (not exponents) and must be > 0"));
                    }
                    Values::Logspace { a, b, n }
                }
            }
            other => {
                return Err(self.err(
                    span,
                    path,
                    format!("expected {allowed}, found {}", other.type_str()),
                ));
            }
        };
        Ok(values)
    }
}

/// The span of the grid axis (or the zip group) that varies `name`, if any.
pub(crate) fn axis_span(raw: Option<&Spanned<RawGrid>>, name: Param) -> Option<Range<usize>> {
    let g = raw?;
    let axis = g
        .get_ref()
        .params()
        .into_iter()
        .find(|(n, _)| *n == name)?
        .1
        .as_ref()
        .map(|v| v.span());
    axis.or_else(|| {
        g.get_ref()
            .zip
            .iter()
            .find(|z| {
                z.get_ref()
                    .params()
                    .iter()
                    .any(|(n, v)| *n == name && v.is_some())
            })
            .map(|z| z.span())
    })
}
