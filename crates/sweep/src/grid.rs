//! The parameter grid: axes (lists, linspaces, geometric spaces) and zip groups combined as a
//! Cartesian product, enumerated lazily.
//!
//! A job id is the position of a point in the grid. Dimensions are ordered: first the single
//! axes in the order of [`model::PARAM_NAMES`], then the `[[grid.zip]]` groups in file order.
//! The **last dimension varies fastest** (row-major, like nested `for` loops written in that
//! order). [`Grid::point`] decodes a job id by mixed-radix arithmetic, so a grid of 10^12
//! points costs no memory: nothing is ever materialised.

use model::{Param, Params};

/// The values of one axis, computed on demand.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Explicit values, in the given order.
    List(Vec<f64>),
    /// `n` evenly spaced values from `a` to `b` inclusive (`b` exact).
    Linspace {
        /// First value.
        a: f64,
        /// Last value.
        b: f64,
        /// Number of values (≥ 1).
        n: u64,
    },
    /// `n` geometrically spaced values from `a` to `b` inclusive (a, b are values, not
    /// exponents, both > 0 — like `numpy.geomspace`).
    Logspace {
        /// First value.
        a: f64,
        /// Last value.
        b: f64,
        /// Number of values (≥ 1).
        n: u64,
    },
}

impl Values {
    /// Number of values.
    pub fn len(&self) -> u64 {
        match self {
            Values::List(v) => v.len() as u64,
            Values::Linspace { n, .. } | Values::Logspace { n, .. } => *n,
        }
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The `i`-th value (`i < len`); endpoints are exact.
    pub fn get(&self, i: u64) -> f64 {
        match self {
            Values::List(v) => v[i as usize],
            Values::Linspace { a, b, n } => {
                if i + 1 == *n && *n > 1 {
                    *b
                } else if *n <= 1 {
                    *a
                } else {
                    let s = i as f64 / (*n - 1) as f64;
                    a + (b - a) * s
                }
            }
            Values::Logspace { a, b, n } => {
                if i + 1 == *n && *n > 1 {
                    *b
                } else if *n <= 1 || i == 0 {
                    *a
                } else {
                    let s = i as f64 / (*n - 1) as f64;
                    (a.ln() + (b.ln() - a.ln()) * s).exp()
                }
            }
        }
    }

    /// First and last value (for display).
    pub fn bounds(&self) -> Option<(f64, f64)> {
        let n = self.len();
        (n > 0).then(|| (self.get(0), self.get(n - 1)))
    }

    /// Iterate over the values.
    pub fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }
}

/// One dimension of the grid: one axis, or a zip group of axes of equal length varying together.
#[derive(Clone, Debug, PartialEq)]
pub struct Dimension {
    /// The parameters of this dimension with their values (all of length `len`).
    pub axes: Vec<(Param, Values)>,
    /// Number of points along this dimension.
    pub len: u64,
}

/// The Cartesian product of the dimensions over a base parameter point.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Base parameters (the `[params]` section over the paper's values).
    pub base: Params,
    /// Dimensions, slowest first.
    pub dims: Vec<Dimension>,
    /// Number of points (jobs).
    pub total: u64,
}

impl Grid {
    /// A grid; `None` if the number of points overflows `u64`.
    pub fn new(base: Params, dims: Vec<Dimension>) -> Option<Self> {
        let mut total: u64 = 1;
        for d in &dims {
            total = total.checked_mul(d.len)?;
        }
        Some(Self { base, dims, total })
    }

    /// The parameters of job `id` (`id < total`): mixed-radix decoding, last dimension fastest.
    pub fn point(&self, id: u64) -> Params {
        let mut p = self.base;
        let mut rest = id;
        for d in self.dims.iter().rev() {
            let i = rest % d.len;
            rest /= d.len;
            for (name, values) in &d.axes {
                p.set_param(*name, values.get(i));
            }
        }
        p
    }

    /// Names of the parameters varied by the grid.
    pub fn varied(&self) -> impl Iterator<Item = Param> + '_ {
        self.dims
            .iter()
            .flat_map(|d| d.axes.iter().map(|(n, _)| *n))
    }
}

/// The job range `[start, end)` of shard `index` of `count` over `total` jobs: contiguous,
/// disjoint, covering `0..total`, sizes differing by at most one.
pub fn shard_range(total: u64, index: u64, count: u64) -> (u64, u64) {
    (
        shard_start(total, index, count),
        shard_start(total, index + 1, count),
    )
}

/// The first job of shard `index` of `count` over `total` jobs, `⌊total · index / count⌋`
/// (`total` for `index = count`).
pub fn shard_start(total: u64, index: u64, count: u64) -> u64 {
    ((total as u128 * index as u128) / count.max(1) as u128) as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn dim(name: Param, v: Values) -> Dimension {
        let len = v.len();
        Dimension {
            axes: vec![(name, v)],
            len,
        }
    }

    #[test]
    fn linspace_and_logspace_hit_their_endpoints() {
        let l = Values::Linspace {
            a: 0.1,
            b: 0.7,
            n: 7,
        };
        assert_eq!(l.get(0), 0.1);
        assert_eq!(l.get(6), 0.7);
        assert!((l.get(3) - 0.4).abs() < 1e-15);
        let g = Values::Logspace {
            a: 1e-3,
            b: 1e1,
            n: 5,
        };
        assert_eq!(g.get(0), 1e-3);
        assert_eq!(g.get(4), 1e1);
        assert!((g.get(2) / 1e-1 - 1.0).abs() < 1e-12);
        let one = Values::Linspace {
            a: 2.0,
            b: 3.0,
            n: 1,
        };
        assert_eq!(one.get(0), 2.0);
    }

    #[test]
    fn last_dimension_varies_fastest() {
        let g = Grid::new(
            Params::paper(),
            vec![
                dim(Param::Kc1, Values::List(vec![1.0, 2.0])),
                dim(Param::T1, Values::List(vec![0.5, 0.6, 0.7])),
            ],
        )
        .unwrap();
        assert_eq!(g.total, 6);
        let pts: Vec<(f64, f64)> = (0..6).map(|i| (g.point(i).kc1, g.point(i).t1)).collect();
        assert_eq!(
            pts,
            vec![
                (1.0, 0.5),
                (1.0, 0.6),
                (1.0, 0.7),
                (2.0, 0.5),
                (2.0, 0.6),
                (2.0, 0.7)
            ]
        );
    }

    #[test]
    fn zip_axes_move_together() {
        let z = Dimension {
            axes: vec![
                (Param::Vb, Values::List(vec![0.1, 0.2])),
                (Param::N0, Values::List(vec![1.0, 2.0])),
            ],
            len: 2,
        };
        let g = Grid::new(Params::paper(), vec![z]).unwrap();
        assert_eq!((g.point(1).vb, g.point(1).n0), (0.2, 2.0));
        assert_eq!(g.point(0).kc1, Params::paper().kc1);
    }

    #[test]
    fn overflowing_grids_are_refused() {
        let big = || {
            dim(
                Param::Kc1,
                Values::Linspace {
                    a: 0.0,
                    b: 1.0,
                    n: u64::MAX / 2,
                },
            )
        };
        assert!(Grid::new(Params::paper(), vec![big(), big()]).is_none());
    }

    proptest! {
        /// Decoding is a bijection onto the index tuples: re-encoding gives the id back.
        #[test]
        fn decoding_round_trips(lens in proptest::collection::vec(1u64..6, 1..5), seed in 0u64..10_000) {
            let names = [Param::Kc1, Param::T1, Param::Vb, Param::N0, Param::Xi];
            let dims: Vec<_> = lens.iter().enumerate().map(|(k, &n)| {
                dim(names[k], Values::List((0..n).map(|i| i as f64).collect()))
            }).collect();
            let g = Grid::new(Params::paper(), dims).unwrap();
            let id = seed % g.total;
            let p = g.point(id);
            let mut back = 0u64;
            for (k, &n) in lens.iter().enumerate() {
                back = back * n + p.param(names[k]) as u64;
            }
            prop_assert_eq!(back, id);
        }

        /// Shards are contiguous, disjoint and cover everything.
        #[test]
        fn shards_partition_the_jobs(total in 0u64..10_000, count in 1u64..50) {
            let mut next = 0;
            for i in 0..count {
                let (a, b) = shard_range(total, i, count);
                prop_assert_eq!(a, next);
                prop_assert!(b >= a && b - a <= total / count + 1);
                next = b;
            }
            prop_assert_eq!(next, total);
        }
    }
}
